"""A Griffe extension that turns the package's reST-flavoured docstrings into the Markdown
mkdocstrings renders, for the manual's API reference (``mkdocs.yml`` loads it).

- roles (``:class:`~holorender.core.spheres.SphereSet```, ``:func:`render```, ``:mod:`.core```)
  become links to the object's entry in the reference, its name in code; a name that
  resolves to nothing in the package is a warning, so ``mkdocs build --strict`` fails on a
  docstring that names a renamed or removed object. An object the reference does not show
  (a private helper, a module left out) is its name in code, unlinked. Names outside the
  package (``numpy.ndarray``, ``OSError``) are code;
- simple tables (``===  ===`` borders; a row with a blank cell before its last continues
  the row above) become Markdown tables;
- a paragraph's closing ``::`` becomes ``:`` (its indented block is already code);
- a settings dataclass's field made by ``setting(default, check, help, ...)``
  (:mod:`holorender.core.config`) shows its default, not the call, in the signature.
"""

from __future__ import annotations

import logging
import re

import griffe

_log = logging.getLogger("mkdocs.plugins.holorender.rest_docstrings")

PACKAGE = "holorender"
ROLE = re.compile(r":(?:py:)?(class|func|meth|mod|data|attr|exc|obj):`([^`]+)`")
BORDER = re.compile(r"^( *)=+( +=+)+ *$")
# the short names the package imports its libraries as
ABBREVIATIONS = {"np", "mi", "dr"}
OUTSIDE = object()  # a name that resolves outside the package


class RestDocstrings(griffe.Extension):
    """Rewrites every docstring of the package once it is loaded."""

    def on_package(self, *, pkg: griffe.Module, **kwargs) -> None:
        if pkg.name != PACKAGE:
            return
        index = Paths(pkg)
        for obj in _walk(pkg):
            if obj.docstring is not None:
                obj.docstring.value = to_markdown(obj.docstring.value, obj, index)
            if obj.is_class:
                _setting_defaults(obj)


def _setting_defaults(cls) -> None:
    defaults = {}
    for name, member in cls.members.items():
        value = None if member.is_alias else getattr(member, "value", None)
        if isinstance(value, griffe.ExprCall) and str(value.function) == "setting" and value.arguments:
            member.value = defaults[name] = value.arguments[0]
    init = cls.members.get("__init__")
    if defaults and init is not None and not init.is_alias:
        for parameter in init.parameters:
            if parameter.name in defaults:
                parameter.default = defaults[parameter.name]


def _walk(obj):
    yield obj
    for member in obj.members.values():
        if not member.is_alias:
            yield from _walk(member)


class Paths(set):
    """Every object's path, and the paths under which a module shows the names it imports
    from the package (``holorender.sources.atoms.Atoms``), with what they are imports of."""

    def __init__(self, pkg):
        super().__init__()
        self.aliases = {}
        for obj in _walk(pkg):
            self.add(obj.path)
            if obj.is_module:
                for member in obj.members.values():
                    if member.is_alias and member.target_path.startswith(PACKAGE + "."):
                        self.add(member.path)
                        self.aliases[member.path] = member.target_path


def to_markdown(text: str, obj, index: Paths) -> str:
    text = _tables(text)
    text = ROLE.sub(lambda m: _role(m, obj, index), text)
    return re.sub(r"(\S) ?::\n(\n+ )", r"\1:\n\2", text)


# --------------------------------------------------------------------------- roles
def _role(match, obj, index) -> str:
    kind, target = match.group(1), re.sub(r"\s+", "", match.group(2))
    short = target.startswith("~")
    target = target.lstrip("~")
    shown = target.rsplit(".", 1)[-1] if short else target.lstrip(".")
    if kind in ("func", "meth"):
        shown += "()"
    path = resolve(target, obj, index)
    if path is None or path is OUTSIDE:
        if path is None and not _outside(target) and not _at_run_time(target, obj):
            _log.warning("%s: the docstring's :%s:`%s` names nothing in %s",
                         obj.path, kind, match.group(2), PACKAGE)
        return f"`{shown}`"
    return f'<autoref identifier="{path}" optional><code>{shown}</code></autoref>'


def _at_run_time(target: str, obj) -> bool:
    """Whether the module of ``obj`` (or the package) has ``target`` once imported: a name a
    module's ``__getattr__`` makes (``VDW_PER_COVALENT``), which Griffe cannot see."""
    import importlib
    module = obj if obj.is_module else obj.module
    for base in (module.path, PACKAGE):
        try:
            value = importlib.import_module(base)
            for part in target.lstrip(".").split("."):
                value = getattr(value, part)
            return True
        except (ImportError, AttributeError):
            continue
    return False


def _outside(name: str) -> bool:
    """Whether ``name`` is a builtin's or another importable package's."""
    import builtins
    import importlib.util
    head = name.split(".")[0]
    if head == PACKAGE or not head:
        return False
    return hasattr(builtins, head) or head in ABBREVIATIONS or importlib.util.find_spec(head) is not None


def resolve(target: str, obj, index: Paths) -> str | None:
    """The full path in the package of the object a docstring of ``obj`` names ``target``
    (as Sphinx's Python domain looks it up: absolute, then from the object's scope out, a
    leading dot a suffix of any path), or None."""
    if target in index:
        return target
    parts = target.split(".")
    for cut in range(len(parts) - 1, 0, -1):
        head = ".".join(parts[:cut])
        if head in index.aliases:
            path = ".".join([index.aliases[head], *parts[cut:]])
            if path in index:
                return path
    if target.startswith("."):
        return _suffix(target, obj, index)
    scope = obj if obj.is_module or obj.is_class else obj.parent
    while scope is not None:
        path = _in_scope(scope, target, index)
        if path:
            return path
        scope = scope.parent
    public = _public_names(obj)
    head, _, rest = target.partition(".")
    if head in public:
        path = f"{PACKAGE}.{public[head]}.{head}" + (f".{rest}" if rest else "")
        return path if path in index else None
    return _suffix("." + target, obj, index)


def _in_scope(scope, target, index):
    head, _, rest = target.partition(".")
    member = scope.members.get(head)
    if member is None:
        return None
    if member.is_alias and not member.target_path.startswith(PACKAGE + "."):
        return OUTSIDE  # an import of another library's name
    path = member.path + (f".{rest}" if rest else "")
    if path in index:
        return path
    if member.is_alias:
        path = member.target_path + (f".{rest}" if rest else "")
        return path if path in index else None
    return None


def _suffix(suffix, obj, index):
    found = sorted(p for p in index if p.endswith(suffix))
    if not found:
        return None
    # the nearest to the object's own module, as Sphinx's search prefers
    here = obj.path
    return max(found, key=lambda p: (len(_common(p, here)), -len(p)))


def _common(a, b):
    out = []
    for x, y in zip(a.split("."), b.split(".")):
        if x != y:
            break
        out.append(x)
    return out


def _public_names(obj) -> dict[str, str]:
    """``import holorender as hr``'s names and their modules (its ``_EXPORTS``)."""
    root = obj
    while root.parent is not None:
        root = root.parent
    exports = root.members.get("_EXPORTS")
    if exports is None or exports.value is None:
        return {}
    return dict(re.findall(r"['\"](\w+)['\"]:\s*['\"]([\w.]+)['\"]", str(exports.value)))


# --------------------------------------------------------------------------- tables
def _tables(text: str) -> str:
    lines = text.split("\n")
    out, i = [], 0
    while i < len(lines):
        border = BORDER.match(lines[i])
        if not border:
            out.append(lines[i])
            i += 1
            continue
        starts = [m.start() for m in re.finditer(r"=+", lines[i])]
        rows, header, j = [], None, i + 1
        while j < len(lines):
            if BORDER.match(lines[j]):
                if header is None and rows:
                    header, rows = rows, []
                    j += 1
                    continue
                break
            cells = _cells(lines[j], starts)
            continues = rows and (not cells[0] or any(not c for c in cells[1:-1]))
            if continues:
                rows[-1] = [f"{a} {b}".strip() for a, b in zip(rows[-1], cells)]
            else:
                rows.append(cells)
            j += 1
        header = header or [[""] * len(starts)]
        out.append("| " + " | ".join(header[0]) + " |")
        out.append("|" + " --- |" * len(starts))
        out.extend("| " + " | ".join(c.replace("|", "\\|") for c in row) + " |" for row in rows)
        i = j + 1
    return "\n".join(out)


def _cells(line: str, starts: list[int]) -> list[str]:
    cells = [""] * len(starts)
    for piece in re.finditer(r"\S+(?: \S+)*", line):
        column = max(k for k, s in enumerate(starts) if s <= piece.start()) if piece.start() >= starts[0] else 0
        cells[column] = f"{cells[column]} {piece.group()}".strip()
    return cells
