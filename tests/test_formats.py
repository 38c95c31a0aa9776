"""Sphere files: .scf and .ply round trips, tolerated layouts, one-line errors, atomic writes."""

import os

import numpy as np
import pytest

from holorender.atomic import atomic_write
from holorender.errors import InputError
from holorender.formats import read_spheres, write_spheres
from holorender.formats import scf as scf_module
from holorender.formats.ply import read_ply_spheres, write_ply_spheres
from holorender.formats.scf import read_scf, write_scf
from holorender.spheres import SphereSet


def random_spheres(n=50, seed=0):
    rng = np.random.default_rng(seed)
    centers = rng.normal(size=(n, 3)) * 10.0 ** rng.integers(-6, 7, size=(n, 1))
    return SphereSet(centers, rng.uniform(1e-4, 5, n), rng.uniform(0, 1, (n, 3)))


def assert_same(a, b):
    for field in ("centers", "radii", "colors"):
        np.testing.assert_array_equal(getattr(a, field), getattr(b, field))


def error_of(reader, path):
    with pytest.raises(InputError) as info:
        reader(path)
    message = str(info.value)
    assert "\n" not in message
    return message


def write(tmp_path, name, content):
    path = tmp_path / name
    path.write_bytes(content if isinstance(content, bytes) else content.encode())
    return path


# --- .scf -----------------------------------------------------------------------------------

@pytest.fixture(params=["compiled", "numpy"])
def parser(request, monkeypatch):
    """Run a test with the compiled parser, then again with the NumPy fallback."""
    if request.param == "numpy":
        monkeypatch.setattr(scf_module, "_scfparse", None)
    elif scf_module._scfparse is None:
        pytest.skip("holorender.formats._scfparse is not built (pip install -e . builds it)")
    return request.param


def test_scf_round_trip_is_exact(tmp_path, parser):
    spheres = random_spheres()
    spheres.centers[0] = [0.0, -3.4e38, 1.1754944e-38]  # float32's extremes survive too
    path = tmp_path / "s.scf"
    write_scf(path, spheres)
    text = path.read_text()
    assert text.startswith("# holorender scene file: x y z radius r g b\n")
    assert len(text.splitlines()) == 1 + len(spheres)
    assert_same(read_scf(path), spheres)


def test_scf_wrapped_records_comments_crlf_blank_lines(tmp_path, parser):
    text = ("\ufeff# a palm, as the thesis' extract lays it out\r\n"
            "\r\n"
            "0 1 2   # center\r\n"
            "0.5\t1 0.25 # radius, r, g\r\n"
            "\r\n"
            "0.125 3 4 5 1e-1 0 1 .5\r\n"
            "  # a comment line with numbers 1 2 3\r\n"
            "   \r\n")
    spheres = read_scf(write(tmp_path, "palm.scf", text))
    np.testing.assert_array_equal(spheres.centers, np.float32([[0, 1, 2], [3, 4, 5]]))
    np.testing.assert_array_equal(spheres.radii, np.float32([0.5, 0.1]))
    np.testing.assert_array_equal(spheres.colors, np.float32([[1, 0.25, 0.125], [0, 1, 0.5]]))


def test_scf_any_wrapping_reads_the_same_stream(tmp_path, parser):
    spheres = random_spheres(30)
    path = tmp_path / "one_per_line.scf"
    write_scf(path, spheres)
    numbers = path.read_text().split("\n", 1)[1].split()
    even = "\n".join(" ".join(numbers[i:i + 5]) for i in range(0, len(numbers), 5))  # 5 a line
    cuts = np.cumsum(np.resize([3, 9, 1, 6, 2], len(numbers)))
    ragged = "\n".join(" ".join(chunk) for chunk in np.split(numbers, cuts[cuts < len(numbers)]))
    for name, text in (("even.scf", even), ("ragged.scf", ragged)):
        assert_same(read_scf(write(tmp_path, name, text)), spheres)


GOOD = "0 0 0 1 0.5 0.5 0.5\n"


@pytest.mark.parametrize("text, line, problem", [
    (GOOD + "# note\n1 2 abc 1 0 0 0\n", 3, "'abc' is not a number"),
    (GOOD + "1 2 3 1_000 0 0 0\n", 2, "'1_000' is not a number"),
    (GOOD + "0x1p3 2 3 1 0 0 0\n", 2, "'0x1p3' is not a number"),
    (GOOD + "1,5 2 3 1 0 0 0\n", 2, "'1,5' is not a number"),
    (GOOD + "1 2 3\n4 0 0 0 1e\n", 3, "'1e' is not a number"),
    ("1 2 3 1 0.5 0.5 0.5 # fine\n" * 3 + "\n1 2 3 -0.5 0 0 0\n", 5, "radius must be > 0, got -0.5"),
    (GOOD + "1 2 3\n\n 0 0 0 0\n", 4, "radius must be > 0, got 0"),
    (GOOD + "1 2 3 1\n0 1.5\n0\n", 3, "color outside [0, 1]: g = 1.5"),
    (GOOD + "1 2 3 1 -0.01 0 0\n", 2, "color outside [0, 1]: r = -0.01"),
    (GOOD * 2 + "nan 2 3 1 0 0 0\n", 3, "NaN or infinity in x"),
    (GOOD + "1 2 3 inf 0 0 0\n", 2, "NaN or infinity in radius"),
    (GOOD + "1 -Infinity 3 1 0 0 0\n", 2, "NaN or infinity in y"),
    (GOOD + "1 2 NaN 1 0 0 0 oops\n", 2, "NaN or infinity in z"),  # also parse error later
    (GOOD + "1 2 1e39 1 0 0 0\n", 2, "z = 1e39 is too large for float32"),
    (GOOD + GOOD + "\n1 2 3\n4 # wrapped\n", 4, "record cut short: 4 of 7 numbers (x y z radius r g b)"),
    (GOOD + "1 2 3 1 0 0 0 \xe9\n", 2, "'\xe9' is not a number"),
])
def test_scf_errors_name_file_line_and_problem(tmp_path, parser, text, line, problem):
    message = error_of(read_scf, write(tmp_path, "palm.scf", text))
    assert message == f"{tmp_path / 'palm.scf'}:{line}: {problem}"


def test_scf_first_bad_value_in_file_order_is_reported(tmp_path, parser):
    text = GOOD + "1 2 3 1 0 2 0\n" + "1 2 3 -1 0 0 0\n"  # the color comes first
    assert error_of(read_scf, write(tmp_path, "a.scf", text)).endswith(":2: color outside [0, 1]: g = 2")


def test_scf_undecodable_bytes(tmp_path, parser):
    path = write(tmp_path, "bin.scf", GOOD.encode() + b"\x89PNG\xff\xfe\x00\n")
    assert error_of(read_scf, path) == f"{path}:2: undecodable bytes: this is not an .scf text file"


@pytest.mark.parametrize("text", ["", "\n\n  \r\n", "# only a comment\n# and another\n"])
def test_scf_empty_file(tmp_path, parser, text):
    path = write(tmp_path, "palm.scf", text)
    assert error_of(read_scf, path) == f"{path}: empty file (no sphere records)"


def test_missing_file_and_folder(tmp_path, parser):
    assert error_of(read_scf, tmp_path / "palm.scf") == f"{tmp_path / 'palm.scf'}: no such file"
    folder = tmp_path / "dir.scf"
    folder.mkdir()
    assert error_of(read_scf, folder) == f"{folder}: is a folder, not a file"
    assert error_of(read_ply_spheres, tmp_path / "p.ply") == f"{tmp_path / 'p.ply'}: no such file"


def test_write_scf_rejects_invalid_spheres_and_missing_folder(tmp_path):
    bad = SphereSet(np.zeros((1, 3)), np.float32([-1]), np.zeros((1, 3)))
    with pytest.raises(InputError, match="sphere 0: radius must be > 0"):
        write_scf(tmp_path / "bad.scf", bad)
    with pytest.raises(InputError, match="no/such/out.scf: cannot write"):
        write_scf(tmp_path / "no" / "such" / "out.scf", random_spheres(3))
    assert os.listdir(tmp_path) == []


# --- the compiled .scf parser ----------------------------------------------------------------

needs_parser = pytest.mark.skipif(scf_module._scfparse is None,
                                  reason="holorender.formats._scfparse is not built")


def parse64(text, **options):
    """The compiled parser's float64 values and error for ``text`` (str or bytes)."""
    raw, bad = scf_module._scfparse.parse(text.encode() if isinstance(text, str) else text,
                                          **options)
    return np.frombuffer(raw, dtype=np.float64), bad


def float32_scene(n, seed=0):
    """``n`` spheres whose float32 values have random bits: any exponent, subnormals too."""
    rng = np.random.default_rng(seed)
    bits = rng.integers(0, 2**32, size=(n, 7), dtype=np.uint64).astype(np.uint32)
    values = bits.view(np.float32)
    centers = np.where(np.isfinite(values[:, :3]), values[:, :3], np.float32(1.5))
    radii = np.abs(values[:, 3])
    radii[~np.isfinite(radii) | (radii == 0)] = 0.25
    colors = (bits[:, 4:] % np.uint32(0x3F800001)).view(np.float32)  # all of [0, 1]
    return SphereSet(centers, radii, colors)


@needs_parser
def test_parser_float32_round_trip_is_exact(tmp_path):
    """~100k random float32 values written by write_scf (%.9g) come back bit for bit."""
    spheres = float32_scene(14300)
    path = tmp_path / "bits.scf"
    write_scf(path, spheres)
    assert_same(read_scf(path), spheres)
    tokens = path.read_bytes().split(b"\n", 1)[1].split()
    raw, bad = scf_module._scfparse.parse(path.read_bytes(), float32=True)
    assert bad is None
    expected = np.array([float(t) for t in tokens]).astype(np.float32)
    np.testing.assert_array_equal(np.frombuffer(raw, dtype=np.float32).view(np.uint32),
                                  expected.view(np.uint32))


def random_decimals(n, seed=1):
    """``n`` random decimal tokens: 1-25 digits, a point anywhere or none, exponents to +-340."""
    rng = np.random.default_rng(seed)
    tokens = []
    for _ in range(n):
        digits = "".join(rng.choice(list("0123456789"), size=int(rng.integers(1, 26))))
        if rng.random() < 0.7:
            at = int(rng.integers(0, len(digits) + 1))
            digits = digits[:at] + "." + digits[at:]
            if digits == ".":
                digits = "0."
        sign = rng.choice(["", "-", "+"])
        exponent = ""
        if rng.random() < 0.6:
            exponent = f"{rng.choice(['e', 'E'])}{int(rng.integers(-340, 320)):+d}"
        tokens.append(sign + digits + exponent)
    # 9 to 17 significant digits of doubles of every magnitude, as repr and %.Ng write them
    for value in rng.normal(size=n // 4) * 10.0 ** rng.integers(-320, 308, size=n // 4):
        tokens.append("%.*g" % (int(rng.integers(9, 18)), value))
    return tokens


def significant_digits(token):
    mantissa = token.lower().split("e")[0].lstrip("+-").replace(".", "")
    return len(mantissa.lstrip("0"))


@needs_parser
def test_parser_matches_python_float():
    """Correctly rounded, as Python's float(), whatever the count of digits or the exponent."""
    tokens = random_decimals(20000)
    values, bad = parse64(" \n".join(tokens))
    assert bad is None and len(values) == len(tokens)
    expected = np.array([float(t) for t in tokens])
    wrong = values.view(np.uint64) != expected.view(np.uint64)  # -0.0 too
    assert not wrong.any(), [(t, v, x) for t, v, x in zip(np.array(tokens)[wrong], values[wrong],
                                                          expected[wrong])][:5]
    assert sum(significant_digits(t) > 19 for t in tokens) > 1000  # the long-number path
    # and as float32, exactly what NumPy makes of Python's double
    raw, _ = scf_module._scfparse.parse(" ".join(tokens).encode(), float32=True)
    with np.errstate(over="ignore"):
        np.testing.assert_array_equal(np.frombuffer(raw, dtype=np.float32).view(np.uint32),
                                      expected.astype(np.float32).view(np.uint32))


@needs_parser
@pytest.mark.parametrize("token, value", [
    ("1e-45", np.float32(1e-45)), ("3.4028235e38", np.float32(3.4028235e38)),
    ("-0.0", np.float32(-0.0)), (".5", 0.5), ("5.", 5), ("+1", 1), ("1E5", 1e5), ("-.25e+2", -25),
    ("0", 0), ("007", 7), ("1.17549435e-38", np.float32(1.17549435e-38)), ("1e-46", 0),
    ("123456789012345678901234567890", np.float32(1.2345679e29)), ("0." + "0" * 60 + "1e61", 1),
])
def test_parser_tricky_numbers(tmp_path, token, value):
    raw, bad = scf_module._scfparse.parse(token.encode(), float32=True)
    assert bad is None
    parsed = np.frombuffer(raw, dtype=np.float32)
    np.testing.assert_array_equal(parsed, np.float32([value]))
    assert np.signbit(parsed[0]) == token.startswith("-")
    record = f"1 2 {token} 1 0 0 0\n"
    np.testing.assert_array_equal(read_scf(write(tmp_path, "t.scf", record)).centers[0, 2],
                                  np.float32(value))


@needs_parser
@pytest.mark.parametrize("text, offset, length", [
    ("nan", 0, 3), ("1 inf", 2, 3), ("-", 0, 1), (".", 0, 1), ("+.", 0, 2), ("-.e1", 0, 4),
    ("1e", 0, 2), ("1e+", 0, 3), ("1e5x 2", 0, 4), ("1.2.3", 0, 5), ("--1", 0, 3), ("1-2", 0, 3),
    ("0x10", 0, 4), ("1_0", 0, 3), ("1,5", 0, 3), ("2 abc#x\n", 2, 3), ("e5", 0, 2), ("1e5.", 0, 4),
    ("0.5#c\n1 \x00 2", 8, 1), ("1 \xe9", 2, 2), ("3 " + "9" * 40 + "x", 2, 41),
])
def test_parser_bad_tokens(text, offset, length):
    values, bad = parse64(text)
    assert bad == (offset, length)
    before = scf_module._COMMENT.sub(b"", text.encode()[:offset]).split()
    assert len(values) == len(before)  # all the numbers before it


@needs_parser
@pytest.mark.parametrize("text, expected", [
    ("", []), (" \t\r\n\v\f", []), ("# only\n#\n", []), ("#", []), ("1", [1]), ("1 2", [1, 2]),
    ("1#c", [1]), ("0.5#c\n2", [0.5, 2]), ("1\r\n2\r\n", [1, 2]), ("1" * 100000, [np.inf]),
    ("1" * 300, [float("1" * 300)]), ("0." + "0" * 100000 + "1", [0]),
    ("1" * 50000 + "e-49990", [float("1" * 10 + "." + "1" * 10)]), ("1e" + "9" * 1000, [np.inf]),
    ("-1e-" + "9" * 1000, [-0.0]), ("0" * 100000 + "1.5", [1.5]),
])
def test_parser_edge_inputs(text, expected):
    values, bad = parse64(text)
    assert bad is None
    np.testing.assert_array_equal(values, expected)
    np.testing.assert_array_equal(np.signbit(values), np.signbit(expected))


@needs_parser
def test_parser_long_tokens_are_not_misread():
    # 16+ digits after the sign take the slow path, 16 bytes with a dot the fast one; past 800
    # significant digits only whether one is nonzero still counts
    halfway = "1.00000000000000011102230246251565404236316680908203125"  # 1 + 2**-53 exactly
    for token in ["1234567890123456", "123456789012345.6", "9007199254740993", "0.1234567890123456",
                  "12345678.12345678", "-99999999999999999999.5", halfway, halfway + "0" * 2000,
                  halfway + "0" * 2000 + "1", halfway[:-1] + "4" + "9" * 2000 + "e0"]:
        values, bad = parse64(token)
        assert bad is None and values[0] == float(token), token


def scrambled_scene_text(spheres, seed=3):
    """The numbers of ``spheres`` wrapped 1 to 12 to a line, with comments and CRLF between."""
    rng = np.random.default_rng(seed)
    records = np.column_stack([spheres.centers, spheres.radii, spheres.colors]).ravel()
    numbers = ("%.9g " * len(records) % tuple(records.tolist())).split()
    lines, at = [], 0
    while at < len(numbers):
        take = int(rng.integers(1, 13))
        line = " ".join(numbers[at:at + take])
        at += take
        kind = rng.integers(0, 8)
        if kind == 0:
            line += " # a comment 1 2 3 nan"
        elif kind == 1:
            line += "#tight"
        elif kind == 2:
            lines.append("# a line of comment 4 5 6 7")
        lines.append(line + ("\r" if kind == 3 else ""))
    return "\ufeff" + "\n".join(lines)  # a BOM, and no newline at the end


@needs_parser
def test_parser_chunks_give_the_same_numbers(tmp_path, monkeypatch):
    """Records wrapped across chunk boundaries, comments near them: every thread count, and a
    file large enough (> 2 MiB) to be mapped and split by itself, read as NumPy reads it."""
    spheres = float32_scene(40000, seed=5)
    path = write(tmp_path, "big.scf", scrambled_scene_text(spheres))
    assert path.stat().st_size > 2 << 20
    compiled = read_scf(path)
    assert_same(compiled, spheres)
    monkeypatch.setattr(scf_module, "_scfparse", None)
    assert_same(read_scf(path), compiled)
    monkeypatch.undo()
    data = path.read_bytes()[3:]
    whole, _ = parse64(data, threads=1)
    for threads in (2, 3, 5, 8):
        values, bad = parse64(data, threads=threads)
        assert bad is None
        np.testing.assert_array_equal(values, whole)
    small = scrambled_scene_text(random_spheres(40), seed=9).encode("utf-8")[3:]
    for threads in range(1, 9):  # chunks of a few lines each, some empty
        np.testing.assert_array_equal(parse64(small, threads=threads)[0], parse64(small)[0])


@needs_parser
def test_parser_reports_the_first_bad_token_in_file_order(tmp_path):
    line = "1 2 3 0.5 0.25 0.5 1\n"
    text = line * 50000 + "1 2 x 0.5 0 0 0\n" + line * 50000 + "y\n" + line * 10
    data = text.encode()
    for threads in (1, 2, 4, 8):
        values, bad = parse64(data, threads=threads)
        assert bad == (len(line) * 50000 + 4, 1)
        assert len(values) == 7 * 50000 + 2
    path = write(tmp_path, "two_bad.scf", text)
    assert error_of(read_scf, path) == f"{path}:50001: 'x' is not a number"
    nan = line * 50000 + "1 2 3 nan 0 0 0 oops\n" + line
    path = write(tmp_path, "nan.scf", nan)
    assert error_of(read_scf, path) == f"{path}:50001: NaN or infinity in radius"


@needs_parser
def test_parser_takes_any_buffer():
    data = b"1 2.5\n-3"
    for buffer in (data, bytearray(data), memoryview(data), np.frombuffer(data, np.uint8)):
        np.testing.assert_array_equal(parse64(buffer)[0], [1, 2.5, -3])
    np.testing.assert_array_equal(parse64(memoryview(b"xx7 8")[2:])[0], [7, 8])
    with pytest.raises(TypeError):
        scf_module._scfparse.parse("1 2 3")


# --- atomic writes --------------------------------------------------------------------------

def test_failed_write_leaves_old_file_and_no_temp_files(tmp_path, monkeypatch):
    path = tmp_path / "palm.scf"
    path.write_text("old contents\n")

    def failing_rows(values):
        yield b"1 2 3 1 0 0 0\n"
        raise RuntimeError("disk on fire")

    monkeypatch.setattr(scf_module, "format_rows", failing_rows)
    with pytest.raises(RuntimeError, match="disk on fire"):
        write_scf(path, random_spheres(3))
    assert path.read_text() == "old contents\n"
    assert os.listdir(tmp_path) == ["palm.scf"]


def test_atomic_write_replaces_on_success_only(tmp_path):
    path = tmp_path / "image.png"
    path.write_bytes(b"old")
    with pytest.raises(KeyboardInterrupt):
        with atomic_write(path) as f:
            f.write(b"half")
            raise KeyboardInterrupt
    assert path.read_bytes() == b"old"
    with atomic_write(path) as f:
        f.write(b"new")
    assert path.read_bytes() == b"new"
    assert os.listdir(tmp_path) == ["image.png"]


# --- .ply -----------------------------------------------------------------------------------

def make_ply(fmt, props, rows, before="", after=""):
    """A PLY file written by hand: ``props`` are (type, name), ``rows`` one tuple per vertex."""
    header = ["ply", f"format {fmt} 1.0", "comment written by the test", before,
              f"element vertex {len(rows)}", *(f"property {t} {n}" for t, n in props),
              after, "end_header", ""]
    head = "\n".join(line for line in header if line).encode() + b"\n"
    if fmt == "ascii":
        return head + "".join(" ".join(map(str, r)) + "\n" for r in rows).encode()
    order = "<" if fmt == "binary_little_endian" else ">"
    codes = {"float": "f4", "double": "f8", "uchar": "u1", "int": "i4", "half": "f2"}
    dtype = np.dtype([(n, order + codes[t]) for t, n in props])
    return head + np.array([tuple(r) for r in rows], dtype=dtype).tobytes()


PROPS = [("float", "x"), ("float", "y"), ("float", "z"), ("float", "nx"), ("double", "scale"),
         ("uchar", "red"), ("uchar", "green"), ("uchar", "blue"), ("uchar", "alpha")]
ROWS = [(1.5, -2, 3, 0, 0.25, 255, 0, 128, 7), (0, 0, 1e-3, 1, 2, 0, 255, 255, 255)]


@pytest.mark.parametrize("fmt", ["binary_little_endian", "binary_big_endian", "ascii"])
def test_ply_hand_written_formats(tmp_path, fmt):
    path = write(tmp_path, "cloud.ply", make_ply(fmt, PROPS, ROWS))
    spheres = read_ply_spheres(path)
    np.testing.assert_array_equal(spheres.centers, np.float32([[1.5, -2, 3], [0, 0, 1e-3]]))
    np.testing.assert_array_equal(spheres.radii, np.float32([0.25, 2]))
    # uchar colors are sRGB-encoded: 128 decodes to linear 0.2158
    np.testing.assert_allclose(spheres.colors, [[1, 0, 0.21586], [0, 1, 1]], atol=1e-5)


def test_ply_skips_other_elements(tmp_path):
    props = [("float", "x"), ("float", "y"), ("float", "z"), ("float", "radius"),
             ("float", "red"), ("float", "green"), ("float", "blue")]
    rows = [(1, 2, 3, 0.5, 0.1, 0.2, 0.3)]
    body = make_ply("binary_little_endian", props, rows,
                    before="element camera 2\nproperty float focal\nproperty uchar id",
                    after="element face 0\nproperty list uchar int vertex_indices")
    head, data = body.split(b"end_header\n")
    path = write(tmp_path, "c.ply", head + b"end_header\n" + bytes(10) + data)  # 2 cameras: 10 bytes
    spheres = read_ply_spheres(path)
    np.testing.assert_array_equal(spheres.colors, np.float32([[0.1, 0.2, 0.3]]))
    ascii_body = make_ply("ascii", props, rows, before="element camera 1\nproperty float focal")
    head, data = ascii_body.split(b"end_header\n")
    path = write(tmp_path, "a.ply", head + b"end_header\n35\n" + data)
    np.testing.assert_array_equal(read_ply_spheres(path).centers, np.float32([[1, 2, 3]]))


@pytest.mark.parametrize("binary", [True, False])
def test_ply_round_trip_is_exact(tmp_path, binary):
    spheres = random_spheres()
    path = tmp_path / "s.ply"
    write_ply_spheres(path, spheres, binary=binary)
    head = path.read_bytes().split(b"end_header\n")[0].decode()
    assert head.startswith("ply\nformat %s 1.0\n" % ("binary_little_endian" if binary else "ascii"))
    assert f"element vertex {len(spheres)}\nproperty float x\nproperty float y\n" in head
    assert_same(read_ply_spheres(path), spheres)
    assert os.listdir(tmp_path) == ["s.ply"]


XYZ = [("float", "x"), ("float", "y"), ("float", "z")]
COLORS = [("float", "red"), ("float", "green"), ("float", "blue")]


@pytest.mark.parametrize("content, problem", [
    (b"PLY\nformat ascii 1.0\nend_header\n", ":1: not a PLY file (it does not start with 'ply')"),
    (b"\x89PNG\r\n", ":1: not a PLY file (it does not start with 'ply')"),
    (b"ply\nformat ascii 1.0\nelement vertex 1\n", ": PLY header has no 'end_header' line"),
    (b"ply\nformat binary_middle_endian 1.0\nend_header\n", ":2: unsupported PLY format 'binary_middle_endian'"),
    (b"ply\nelement vertex 0\nend_header\n", ": PLY header has no 'format' line"),
    (b"ply\nformat ascii 1.0\nelement face 0\nend_header\n", ": PLY header has no 'element vertex'"),
    (b"ply\nformat ascii 1.0\nelement vertex 1\nbogus line\nend_header\n", ":4: malformed header line: 'bogus line'"),
    (b"ply\nformat binary_little_endian 1.0\nelement vertex 2\nend_header\n", ":3: vertex element has no 'x' property"),
    (make_ply("binary_little_endian", [*XYZ, ("half", "radius")], []), ":8: unsupported property type 'half'"),
    (make_ply("binary_little_endian", [*XYZ[:2], ("float", "radius"), *COLORS], [(1, 2, 3, 1, 1, 1)]),
     ":4: vertex element has no 'z' property"),
    (make_ply("binary_little_endian", [*XYZ, *COLORS], [(1, 2, 3, 1, 1, 1)]),
     ":4: vertex element has no 'radius' (or 'scale') property"),
    (make_ply("binary_little_endian", [*XYZ, ("float", "radius")], [(1, 2, 3, 1)]),
     ":4: vertex element has no 'red' property"),
    (make_ply("binary_little_endian", [*XYZ, ("float", "radius"), *COLORS[:2], ("int", "blue")],
              [(1, 2, 3, 1, 1, 1, 1)]), ":11: color 'blue' must be uchar or float, got int"),
    (make_ply("binary_big_endian", [*XYZ, ("float", "radius"), *COLORS], [(1, 2, 3, 1, 1, 1, 1)] * 3)[:-5],
     ":4: data cut short: 3 vertices need 84 bytes, the file has 79"),
    (make_ply("ascii", [*XYZ, ("float", "radius"), *COLORS], [(1, 2, 3, 1, 1, 1, 1)] * 3)[:-14],
     ":4: data cut short: 3 vertices declared, 2 found"),
    (make_ply("ascii", [*XYZ, ("float", "radius"), *COLORS], [(1, 2, 3, 1, 1, 1, 1), (1, 2, "x", 1, 1, 1, 1)]),
     ":14: 'x' is not a number"),
    (make_ply("ascii", [*XYZ, ("float", "radius"), *COLORS], [(1, 2, 3, 1, 1, 1), (1, 2, 3, 1, 1, 1, 1)]),
     ":13: expected 7 numbers per vertex, found 6"),
    (make_ply("ascii", [*XYZ, ("float", "radius"), *COLORS], [(1, 2, 3, 1, 1, 1, 1), (1, 2, 3, -1, 1, 1, 1)]),
     ": sphere 1: radius must be > 0"),
    (make_ply("binary_little_endian", [*XYZ, ("float", "radius"), *COLORS], []), ": no spheres"),
    (b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty list uchar int i\nend_header\n",
     ":5: list properties of vertices are not supported"),
])
def test_ply_errors_name_file_and_header_line(tmp_path, content, problem):
    path = write(tmp_path, "cloud.ply", content)
    assert error_of(read_ply_spheres, path) == f"{path}{problem}"


# --- dispatch -------------------------------------------------------------------------------

def test_read_and_write_spheres_dispatch_on_extension(tmp_path):
    spheres = random_spheres(5)
    for name in ("a.scf", "b.PLY"):
        write_spheres(tmp_path / name, spheres)
        assert_same(read_spheres(tmp_path / name), spheres)
    assert (tmp_path / "b.PLY").read_bytes().startswith(b"ply\nformat binary_little_endian 1.0\n")
    with pytest.raises(InputError) as info:
        read_spheres("palm.xyz")
    assert str(info.value) == "palm.xyz: unknown sphere file type '.xyz' (expected .scf or .ply)"
    with pytest.raises(InputError, match="unknown sphere file type ''"):
        write_spheres(tmp_path / "noext", spheres)
