"""A small language of conditions on per-atom arrays: the ``select`` and ``hide`` expressions.

The text is split into tokens by one regular expression, parsed by the recursive descent of
:class:`_Parser` into a tree of :class:`Node`, and the tree is evaluated on NumPy arrays by
:func:`evaluate`, each operator one vectorized step over all atoms. Python's ``eval`` is
never used (a scene file is not code): nothing but the operators below can run.

The grammar, loosest first (a VMD, MDAnalysis or OVITO user's spellings are all taken)::

    condition  := conjunct  (("or" | "||") conjunct)*
    conjunct   := negation  (("and" | "&&") negation)*
    negation   := ("not" | "!") negation  |  test
    test       := NAME value+                                  VMD: resname HOH WAT, name CA
               |  sum (COMPARE sum)*                           x > 10, 0 < z < 5 (chained)
               |  sum ["not"] "in" "(" sum ("," sum)* ")"      resname in (HOH, WAT)
    value      := NUMBER | STRING | NAME | WORD | NUMBER ("to" | ":") NUMBER   resid 1 to 9
    sum        := product (("+" | "-") product)*
    product    := unary (("*" | "/" | "%") unary)*
    unary      := ("-" | "+") unary  |  power
    power      := primary [("^" | "**") unary]
    primary    := NUMBER | STRING | NAME | FUNCTION "(" sum ("," sum)* ")" | "(" condition ")"
    COMPARE    := "==" | "=" | "!=" | "<" | "<=" | ">" | ">="

``and``, ``or``, ``not``, ``in`` and ``to`` are keywords in any case. A NUMBER is ``10``,
``2.5`` or ``1e-3`` (a minus is the operator: VMD's form takes no negative value, write
``resid == -1``); a STRING is quoted, ``"HOH"`` or ``'CA'``; a NAME is a letter or ``_``
then letters, digits, ``_`` and ``'`` (``O5'``), with one dotted part (``Position.Z``); a
WORD is any other run of letters and digits (``1HB``). Names are looked up by the caller
(:mod:`holorender.sources.atoms.selection`); a name that is not found is taken as text
where text is compared (``resname == HOH``: quote it, ``"x"``, where it is also a name),
and is an unknown name anywhere else.
"""

from __future__ import annotations

import re
from functools import lru_cache
from typing import Callable, NamedTuple

import numpy as np

from ...core.config import Invalid

KEYWORDS = ("and", "or", "not", "in", "to")
COMPARE = ("==", "=", "!=", "<", "<=", ">", ">=")
FUNCTIONS = {"abs": np.abs, "sqrt": np.sqrt, "exp": np.exp, "log": np.log,
             "log10": np.log10, "sin": np.sin, "cos": np.cos, "tan": np.tan,
             "floor": np.floor, "ceil": np.ceil, "min": np.minimum, "max": np.maximum}
_TOKEN = re.compile(r"""\s*(?:
    (?P<number>(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?(?![\w']))
  | (?P<string>"[^"]*"|'[^']*')
  | (?P<name>[A-Za-z_][\w']*(?:\.[A-Za-z_]\w*)?)
  | (?P<word>\w[\w']*)
  | (?P<op>\*\*|==|!=|<=|>=|&&|\|\||[-+*/%^<>=!(),:])
  | (?P<bad>\S))""", re.X)


class ExpressionSyntaxError(Invalid):
    """Text that is not an expression; the message is one line naming the column."""


class ExpressionError(ValueError):
    """An expression that cannot be evaluated on these atoms (an unknown name, text where a
    number is needed); ``unknown``: the unknown name, if that is what is wrong."""

    def __init__(self, message: str, unknown: str | None = None):
        super().__init__(message)
        self.unknown = unknown


class Token(NamedTuple):
    kind: str    # number, string, name, keyword, word, op, end
    text: str
    start: int   # where it begins in the expression (0-based)


class Node(NamedTuple):
    """One step of a parsed expression: ``kind`` (``number``, ``string``, ``name``,
    ``function``, ``negative``, ``arithmetic``, ``compare``, ``in``, ``keyword``, ``not``,
    ``and``, ``or``), what it holds, and where it stands in the text (``start``, ``end``)."""
    kind: str
    start: int
    end: int
    items: tuple = ()


class Value(NamedTuple):
    """What a node evaluates to: ``kind`` ``number`` (a float or an ``(N,)`` array),
    ``text`` (a str or an ``(N,)`` str array), ``condition`` (an ``(N,)`` bool array) or
    ``bare`` (a name not found: text where text is compared); ``what``: its text in the
    expression; ``column``: the atoms' name it reads, if it is one."""
    kind: str
    data: object
    what: str
    column: str | None = None


def _tokens(text: str) -> list[Token]:
    tokens = []
    for match in _TOKEN.finditer(text):  # (every character but spaces is some token)
        kind = match.lastgroup
        start, word = match.start(kind), match[kind]
        if kind == "bad":
            raise _syntax(text, start, f"unexpected character {word!r}")
        if kind == "name" and word.lower() in KEYWORDS:
            kind, word = "keyword", word.lower()
        tokens.append(Token(kind, word, start))
    tokens.append(Token("end", "", len(text.rstrip())))
    return tokens


def _syntax(text: str, at: int, message: str) -> ExpressionSyntaxError:
    return ExpressionSyntaxError(f"column {at + 1} of {text!r}: {message}")


def _said(token: Token) -> str:
    return "the end" if token.kind == "end" else repr(token.text)


class _Parser:
    """Recursive descent over the tokens, one method a rule of the grammar."""

    def __init__(self, text: str):
        self.text, self.tokens, self.i = text, _tokens(text), 0

    def peek(self, ahead: int = 0) -> Token:
        return self.tokens[min(self.i + ahead, len(self.tokens) - 1)]

    def take(self) -> Token:
        token = self.peek()
        self.i += 1
        return token

    def at(self, *texts: str, ahead: int = 0) -> bool:
        token = self.peek(ahead)
        return token.kind in ("op", "keyword") and token.text in texts

    def expect(self, text: str, after: str) -> Token:
        if not self.at(text):
            self.fail(f"expected {text!r} {after}, found {_said(self.peek())}")
        return self.take()

    def fail(self, message: str, token: Token | None = None):
        raise _syntax(self.text, (token or self.peek()).start, message)

    def end_of(self, node_start: int) -> int:
        last = self.tokens[self.i - 1]
        return last.start + len(last.text) if self.i > 0 else node_start

    def node(self, kind: str, start: int, *items) -> Node:
        return Node(kind, start, self.end_of(start), items)

    # the rules, loosest first
    def whole(self) -> Node:
        if self.peek().kind == "end":
            self.fail("the expression is empty")
        node = self.condition()
        if self.peek().kind != "end":
            self.fail(f"expected and, or or the end, found {_said(self.peek())}")
        return node

    def chain(self, operators: tuple, kind: str, operand) -> Node:
        """``operand (OPERATOR operand)*``: grouped from the left into ``arithmetic`` nodes,
        each keeping its operator; one ``and`` (``or``) node of all the operands otherwise,
        so that a long list of alternatives is evaluated in one loop, not a recursion."""
        node = operand()
        operands = [node]
        while self.at(*operators):
            operator = self.take().text
            operands.append(operand())
            if kind == "arithmetic":
                node = self.node(kind, node.start, operator, node, operands[-1])
        if kind != "arithmetic" and len(operands) > 1:
            node = self.node(kind, node.start, *operands)
        return node

    def condition(self) -> Node:
        return self.chain(("or", "||"), "or", self.conjunct)

    def conjunct(self) -> Node:
        return self.chain(("and", "&&"), "and", self.negation)

    def negation(self) -> Node:
        if self.at("not", "!") and not self.at("in", ahead=1):
            start = self.take().start
            return self.node("not", start, self.negation())
        return self.test()

    def test(self) -> Node:
        first, second = self.peek(), self.peek(1)
        if first.kind == "name" and second.kind in ("number", "string", "name", "word"):
            return self.keyword()
        left = self.sum()
        if self.at(*COMPARE):
            operands, operators = [left], []
            while self.at(*COMPARE):
                operators.append(self.take().text)
                operands.append(self.sum())
            return self.node("compare", left.start, tuple(operators), tuple(operands))
        negated = self.at("not") and self.at("in", ahead=1)
        if negated or self.at("in"):
            if negated:
                self.take()
            self.take()
            self.expect("(", "after in")
            values = self.listed("to close the list of in")
            return self.node("in", left.start, left, values, negated)
        return left

    def listed(self, closing: str) -> tuple:
        """``sum ("," sum)* ")"``: the items of a list of ``in`` or a function's arguments,
        after its ``(``; ``closing`` says what the ``)`` closes, where it is missing."""
        items = [self.sum()]
        while self.at(","):
            self.take()
            items.append(self.sum())
        self.expect(")", closing)
        return tuple(items)

    def keyword(self) -> Node:
        """``NAME value+``: the name equal to any of the values, or within a range."""
        name = self.take()
        values = []
        while self.peek().kind in ("number", "string", "name", "word"):
            token = self.take()
            if self.at("to", ":"):
                self.take()
                high = self.peek()
                if token.kind != "number" or high.kind != "number":
                    self.fail("a range (10 to 20) is of two numbers", token)
                self.take()
                values.append(("range", float(token.text), float(high.text)))
            else:
                values.append(("value", float(token.text) if token.kind == "number" else
                               token.text[1:-1] if token.kind == "string" else token.text))
        key = Node("name", name.start, name.start + len(name.text), (name.text,))
        return self.node("keyword", name.start, key, tuple(values))

    def sum(self) -> Node:
        return self.chain(("+", "-"), "arithmetic", self.product)

    def product(self) -> Node:
        return self.chain(("*", "/", "%"), "arithmetic", self.unary)

    def unary(self) -> Node:
        if self.at("-", "+"):
            token = self.take()
            inner = self.unary()
            return self.node("negative", token.start, inner) if token.text == "-" else inner
        return self.power()

    def power(self) -> Node:
        base = self.primary()
        if self.at("^", "**"):
            self.take()
            return self.node("arithmetic", base.start, "^", base, self.unary())
        return base

    def primary(self) -> Node:
        token = self.peek()
        if token.kind == "number":
            self.take()
            return self.node("number", token.start, float(token.text))
        if token.kind == "string":
            self.take()
            return self.node("string", token.start, token.text[1:-1])
        if token.kind == "name":
            self.take()
            if not self.at("("):
                return self.node("name", token.start, token.text)
            if token.text not in FUNCTIONS:
                self.fail(f"unknown function {token.text!r} (known: "
                          f"{', '.join(FUNCTIONS)})", token)
            self.take()
            arguments = self.listed(f"to close {token.text}(")
            return self.node("function", token.start, token.text, arguments)
        if token.kind == "word":
            self.fail(f"{token.text!r} is not a number or a name (quote it: "
                      f"\"{token.text}\")")
        if self.at("("):
            self.take()
            inner = self.condition()
            self.expect(")", "to close (")
            # its place in the text with its parentheses, as a node made of it says it
            return inner._replace(start=token.start, end=self.end_of(token.start))
        self.fail(f"expected a number, a name or '(', found {_said(token)}")


@lru_cache(maxsize=256)
def parse(text: str) -> Node:
    """The tree of the expression ``text``; :class:`ExpressionSyntaxError` (one line: the
    column and what was expected) if it is not one."""
    try:
        return _Parser(text).whole()
    except RecursionError:  # (Python's stack, a few hundred parentheses or signs deep)
        raise _syntax(text, 0, "nested too deeply") from None


# --------------------------------------------------------------------------- evaluation
def evaluate(text: str, lookup: Callable[[str], Value | None], count: int) -> np.ndarray:
    """The ``(count,)`` bool mask of the condition ``text`` over atoms whose names
    ``lookup(name)`` gives (a :class:`Value`, None: not a name of theirs).
    :class:`ExpressionError` where it cannot be evaluated."""
    node = parse(text)
    try:
        mask = _condition(_Evaluation(text, lookup).value(node))
    except RecursionError:  # (a thousand terms of arithmetic, each a node in the one before)
        raise ExpressionError("it is nested too deeply") from None
    return np.broadcast_to(mask, (count,)).copy()


def _unknown(value: Value) -> ExpressionError:
    return ExpressionError(f"unknown name {value.what!r}", unknown=value.what)


def _condition(value: Value) -> np.ndarray:
    """The mask of ``value``, which must be a condition."""
    if value.kind == "condition":
        return value.data
    if value.kind == "bare":
        raise _unknown(value)
    hint = f"{value.what} > 0" if value.kind == "number" else f'{value.what} == "..."'
    raise ExpressionError(f"{value.what!r} is {_kind_said(value)}, not a condition "
                          f"(compare it: {hint})")


def _kind_said(value: Value) -> str:
    return {"number": "a number", "text": "text", "condition": "a condition",
            "bare": "an unknown name"}[value.kind]


def _number_text(number: float) -> str:
    """The text that writes ``number`` as a file would: ``2`` for 2.0 (a LAMMPS type)."""
    return str(int(number)) if float(number).is_integer() else repr(float(number))


def _element_case(text: str) -> str:
    return text[:1].upper() + text[1:].lower()


class _Evaluation:
    def __init__(self, text: str, lookup):
        self.text, self.lookup = text, lookup

    def what(self, node: Node) -> str:
        return self.text[node.start:node.end]

    def value(self, node: Node) -> Value:
        return getattr(self, "_" + node.kind)(node)

    # leaves
    def _number(self, node):
        return Value("number", node.items[0], self.what(node))

    def _string(self, node):
        return Value("text", node.items[0], self.what(node))

    def _name(self, node):
        found = self.lookup(node.items[0])
        return found._replace(what=self.what(node)) if found is not None else \
            Value("bare", node.items[0], node.items[0])

    # arithmetic
    def number(self, node: Node) -> Value:
        value = self.value(node)
        if value.kind == "bare":
            raise _unknown(value)
        if value.kind != "number":
            raise ExpressionError(f"{value.what!r} is {_kind_said(value)}: arithmetic and "
                                  "functions need numbers")
        return value

    def _negative(self, node):
        return Value("number", -self.number(node.items[0]).data, self.what(node))

    def _arithmetic(self, node):
        operator, left, right = node.items
        a, b = self.number(left).data, self.number(right).data
        with np.errstate(all="ignore"):  # x / 0, 0 ** -1: inf or nan, which compare False
            out = {"+": np.add, "-": np.subtract, "*": np.multiply, "/": np.true_divide,
                   "%": np.mod, "^": np.power}[operator](np.asarray(a, np.float64), b)
        return Value("number", out, self.what(node))

    def _function(self, node):
        name, arguments = node.items
        values = [np.asarray(self.number(a).data, np.float64) for a in arguments]
        function, many = FUNCTIONS[name], name in ("min", "max")
        if (len(values) < 2) if many else (len(values) != 1):
            raise ExpressionError(f"{self.what(node)!r}: {name} takes "
                                  f"{'two or more arguments' if many else 'one argument'}")
        with np.errstate(all="ignore"):  # sqrt(-1), log(0): nan or -inf, which compare False
            out = values[0]
            for v in values[1:]:
                out = function(out, v)
            if not many:
                out = function(out)
        return Value("number", out, self.what(node))

    # comparisons
    def _compare(self, node):
        operators, operands = node.items
        values = [self.value(o) for o in operands]
        mask = None
        for operator, a, b in zip(operators, values, values[1:]):
            step = self.compared(operator, a, b)
            mask = step if mask is None else mask & step
        return Value("condition", mask, self.what(node))

    def compared(self, operator: str, a: Value, b: Value) -> np.ndarray:
        a, b = self.literal(a, b), self.literal(b, a)
        for v in (a, b):
            if v.kind == "bare":
                raise _unknown(v)
            if v.kind == "condition":
                raise ExpressionError(f"{v.what!r} is a condition; it cannot be compared "
                                      "(combine conditions with and, or, not)")
        if a.kind != b.kind:  # text and a number
            text, number = (a, b) if a.kind == "text" else (b, a)
            if operator in ("==", "=", "!=") and np.ndim(number.data) == 0:
                # a LAMMPS type "2" is == 2
                number = Value("text", _number_text(number.data), number.what)
            else:
                text = Value("number", self.as_numbers(text), text.what)
            a, b = (text, number) if a.kind == "text" else (number, text)
        if a.kind == "text" and operator not in ("==", "=", "!="):
            raise ExpressionError(f"{a.what!r} and {b.what!r} are text: text is compared "
                                  "with ==, != and in")
        compare = {"==": np.equal, "=": np.equal, "!=": np.not_equal, "<": np.less,
                   "<=": np.less_equal, ">": np.greater, ">=": np.greater_equal}[operator]
        return np.asarray(compare(a.data, b.data))

    def literal(self, value: Value, other: Value) -> Value:
        """``value`` as it is compared with ``other``: a name not found is text beside
        text; text beside the atoms' elements is written as elements are (``FE``: Fe)."""
        if value.kind == "bare" and other.kind == "text":
            value = Value("text", value.data, value.what)
        if value.kind == "text" and np.ndim(value.data) == 0 and other.column == "element":
            value = value._replace(data=_element_case(value.data))
        return value

    def as_numbers(self, value: Value) -> np.ndarray:
        """A text column as numbers (a LAMMPS type compared with < or >)."""
        try:
            return np.asarray(value.data).astype(np.float64)
        except ValueError:
            raise ExpressionError(f"{value.what!r} is text that is not all numbers: compare "
                                  "it with == or in") from None

    def _in(self, node):
        left, items, negated = node.items
        key = self.matched(self.value(left), self.what(node))
        values = [self.literal(self.value(item), key) for item in items]
        for v in values:
            if v.kind == "bare":
                raise _unknown(v)
            if v.kind == "condition" or np.ndim(v.data) != 0:
                raise ExpressionError(f"{v.what!r}: in (...) takes numbers and text, not "
                                      "the atoms' values")
        mask = self.member(key, [v.data for v in values], [v.kind for v in values])
        return Value("condition", ~mask if negated else mask, self.what(node))

    def matched(self, key: Value, what: str) -> Value:
        """``key``, the values that ``in`` or ``NAME value+`` match: numbers or text."""
        if key.kind == "bare":
            raise _unknown(key)
        if key.kind == "condition":
            raise ExpressionError(f"{what!r}: {key.what} is a condition, not values to "
                                  f"match (write {key.what} and ...)")
        return key

    def member(self, key: Value, items: list, kinds: list[str]) -> np.ndarray:
        """Whether ``key``'s values are among ``items`` (numbers and text)."""
        if key.kind == "text":
            items = [_number_text(v) if k == "number" else v for v, k in zip(items, kinds)]
            if key.column == "element":
                items = [_element_case(v) for v in items]
            return np.isin(key.data, items)
        for v, k in zip(items, kinds):
            if k == "text":
                try:
                    float(v)
                except ValueError:
                    raise ExpressionError(f"{key.what!r} is a number; {v!r} is text") \
                        from None
        return np.isin(key.data, np.asarray(items, np.float64))

    def _keyword(self, node):
        name, values = node.items
        key = self.matched(self.value(name), self.what(node))
        singles = [item[1] for item in values if item[0] == "value"]
        ranges = [item[1:] for item in values if item[0] == "range"]
        kinds = ["number" if isinstance(v, float) else "text" for v in singles]
        mask = self.member(key, singles, kinds) if singles else \
            np.zeros(np.shape(key.data), bool)
        if ranges:
            numbers = key.data if key.kind == "number" else self.as_numbers(key)
            for low, high in ranges:
                mask = mask | ((numbers >= low) & (numbers <= high))
        return Value("condition", mask, self.what(node))

    # logic
    def _not(self, node):
        return Value("condition", ~_condition(self.value(node.items[0])), self.what(node))

    def _and(self, node):
        return Value("condition", self.joined(node, np.logical_and), self.what(node))

    def _or(self, node):
        return Value("condition", self.joined(node, np.logical_or), self.what(node))

    def joined(self, node, join) -> np.ndarray:
        """The masks of ``node``'s conditions, joined one after another by ``join``."""
        mask = _condition(self.value(node.items[0]))
        for item in node.items[1:]:
            mask = join(mask, _condition(self.value(item)))
        return mask

