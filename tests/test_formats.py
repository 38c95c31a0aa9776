"""Sphere files: .scf and .ply round trips, tolerated layouts, one-line errors, atomic writes."""

import os

import numpy as np
import pytest

from holorender.core.atomic import atomic_write
from holorender.core.spheres import SphereSet
from holorender.errors import InputError, OutputError
from holorender.formats import base, load_spheres, save_spheres
from holorender.formats import scf as scf_module
from holorender.formats.base import format_rows
from holorender.formats.ply import read_ply_spheres, write_ply_spheres
from holorender.formats.scf import read_scf, write_scf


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

def test_scf_round_trip_is_exact(tmp_path):
    spheres = random_spheres()
    spheres.centers[0] = [0.0, -3.4e38, 1.1754944e-38]  # float32's extremes survive too
    path = tmp_path / "s.scf"
    write_scf(path, spheres)
    text = path.read_text()
    assert text.startswith("# holorender scene file: x y z radius r g b\n")
    assert len(text.splitlines()) == 1 + len(spheres)
    assert_same(read_scf(path), spheres)


def test_scf_wrapped_records_comments_crlf_blank_lines(tmp_path):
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


def test_scf_any_wrapping_reads_the_same_stream(tmp_path):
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
def test_scf_errors_name_file_line_and_problem(tmp_path, text, line, problem):
    message = error_of(read_scf, write(tmp_path, "palm.scf", text))
    assert message == f"{tmp_path / 'palm.scf'}:{line}: {problem}"


def test_scf_first_bad_value_in_file_order_is_reported(tmp_path):
    text = GOOD + "1 2 3 1 0 2 0\n" + "1 2 3 -1 0 0 0\n"  # the color comes first
    assert error_of(read_scf, write(tmp_path, "a.scf", text)).endswith(":2: color outside [0, 1]: g = 2")


def test_scf_undecodable_bytes(tmp_path):
    path = write(tmp_path, "bin.scf", GOOD.encode() + b"\x89PNG\xff\xfe\x00\n")
    assert error_of(read_scf, path) == f"{path}:2: undecodable bytes: this is not an .scf text file"


@pytest.mark.parametrize("text", ["", "\n\n  \r\n", "# only a comment\n# and another\n"])
def test_scf_empty_file(tmp_path, text):
    path = write(tmp_path, "palm.scf", text)
    assert error_of(read_scf, path) == f"{path}: empty file (no sphere records)"


def test_missing_file_and_folder(tmp_path):
    assert error_of(read_scf, tmp_path / "palm.scf") == f"{tmp_path / 'palm.scf'}: no such file"
    folder = tmp_path / "dir.scf"
    folder.mkdir()
    assert error_of(read_scf, folder) == f"{folder}: is a folder, not a file"
    assert error_of(read_ply_spheres, tmp_path / "p.ply") == f"{tmp_path / 'p.ply'}: no such file"


def test_write_scf_rejects_invalid_spheres_and_missing_folder(tmp_path):
    bad = SphereSet(np.zeros((1, 3)), np.float32([-1]), np.zeros((1, 3)))
    with pytest.raises(InputError, match="sphere 0: radius must be > 0"):
        write_scf(tmp_path / "bad.scf", bad)
    with pytest.raises(OutputError, match="no/such/out.scf: cannot write: No such file"):
        write_scf(tmp_path / "no" / "such" / "out.scf", random_spheres(3))
    assert os.listdir(tmp_path) == []


# --- numbers as text ------------------------------------------------------------------------

def test_numbers_are_written_as_the_shortest_decimal_that_reads_back_exactly():
    rng = np.random.default_rng(5)
    wide = (rng.standard_normal((20000, 4)) * 10.0 ** rng.integers(-38, 38, (20000, 4)))
    for values in (wide.astype(np.float32), wide, rng.uniform(0, 1, (999, 7)).astype(np.float32)):
        text = b"".join(format_rows(values))
        assert text.count(b"\n") == len(values)
        back = np.array(text.split(), dtype=values.dtype).reshape(values.shape)
        np.testing.assert_array_equal(back, values)
    text = b"".join(format_rows(np.array([[0.5, 0.1, 1.0, -2.5e-7]], np.float32)))
    assert text == b"0.5 0.1 1.0 -2.5e-7\n"


def test_write_scf_splits_large_sets_into_chunks_with_no_seam(tmp_path, monkeypatch):
    monkeypatch.setattr(base, "ROWS_PER_CHUNK", 7)
    spheres = random_spheres(50)
    write_scf(tmp_path / "s.scf", spheres)
    assert_same(read_scf(tmp_path / "s.scf"), spheres)
    assert len((tmp_path / "s.scf").read_text().splitlines()) == 51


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

def test_load_and_save_spheres_dispatch_on_extension(tmp_path):
    spheres = random_spheres(5)
    for name in ("a.scf", "b.PLY"):
        save_spheres(tmp_path / name, spheres)
        assert_same(load_spheres(tmp_path / name), spheres)
    assert (tmp_path / "b.PLY").read_bytes().startswith(b"ply\nformat binary_little_endian 1.0\n")
    with pytest.raises(InputError) as info:
        load_spheres("palm.doc")
    assert str(info.value).startswith("palm.doc: unknown file type '.doc' (expected .cif, .csv, ")
    (tmp_path / "cloud.xyz").write_text("0 0 0\n1 0 0\n")
    with pytest.raises(InputError, match="cloud.xyz: holds a point cloud, not spheres"):
        load_spheres(tmp_path / "cloud.xyz")
    with pytest.raises(InputError, match="noext: spheres are written as .scf or .ply, not ''"):
        save_spheres(tmp_path / "noext", spheres)
