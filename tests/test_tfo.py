"""The .tfo test-object files: the thesis' letters, words, and errors with line numbers."""

from pathlib import Path

import numpy as np
import pytest

from holorender.cli import main
from holorender.errors import InputError
from holorender.formats import load_spheres
from holorender.formats.tfo import read_tfo

SCENES = Path(__file__).resolve().parents[1] / "scenes"


def write(tmp_path, text, name="x.tfo"):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_the_thesis_letters_are_true_and_false_answers(tmp_path):
    path = write(tmp_path, "3\n3 f t\n0 0 0\n1 0 0\n0 1 0\n"
                           "4 t t\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n"
                           "2 f f\n0 0 0\n1 1 1\n")
    kinds = [(p.kind, p.fill) for p in read_tfo(path)]
    assert kinds == [("triangle", "filled"), ("tetrahedron", "solid"), ("line", "frame")]


# The thesis' .tfo extract (section 4.1) writes its three-vertex primitive "3 t f"; the extract
# leaves the vertex lines out, filled in here.
THESIS_FORM = "1\n3 t f\n0.0 0.0 0.0\n1.0 0.0 0.0\n0.0 1.0 0.0\n"


def test_a_volume_letter_against_the_vertex_count_reads_what_the_count_allows(tmp_path):
    (triangle,) = read_tfo(write(tmp_path, THESIS_FORM))
    assert (triangle.kind, triangle.fill) == ("triangle", "frame")
    assert triangle.note.endswith("x.tfo:2: '3 t f' says a volume, which has 4 or 5 "
                                  "vertices; read as the triangle (frame) its 3 make")
    kinds = [(p.kind, p.fill, bool(p.note)) for p in read_tfo(write(
        tmp_path, "3\n2 t t\n0 0 0\n1 0 0\n6 t t\n" + "0 0 0\n1 0 0\n2 1 0\n1 2 0\n0 2 0\n"
        "-1 1 0\n" + "4 t t\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n"))]
    assert kinds == [("line", "filled", True), ("polygon", "filled", True),
                     ("tetrahedron", "solid", False)]


def test_the_contradicted_letters_are_said_once_and_spherized_as_read(tmp_path, capsys):
    twice = write(tmp_path, THESIS_FORM.replace("1\n", "2\n", 1) + THESIS_FORM[2:])
    flat = write(tmp_path, THESIS_FORM.replace("3 t f", "3 f f"), name="flat.tfo")
    out = tmp_path / "x.scf"
    assert main(["spherize", str(twice), "-o", str(out), "--radius", "0.05"]) == 0
    said = [line for line in capsys.readouterr().err.splitlines() if "'3 t f'" in line]
    assert said == [f"holorender: {twice}:2: '3 t f' says a volume, which has 4 or 5 "
                    "vertices; read as the triangle (frame) its 3 make (and 1 more such line)"]
    assert main(["spherize", str(flat), "-o", str(tmp_path / "flat.scf"), "--radius",
                 "0.05"]) == 0
    assert "'3 f f'" not in capsys.readouterr().err
    spheres, frame = load_spheres(out), load_spheres(tmp_path / "flat.scf")
    assert len(spheres) == 2 * len(frame) > 0


def test_words_comments_and_blank_lines(tmp_path):
    path = write(tmp_path, "# two objects\n2\n\n5 pyramid hollow  # a pyramid\n"
                           "0 0 0\n1 0 0\n1 0 1\n0 0 1\n0.5 1 0.5\n"
                           "4 flat filled\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n")
    first, second = read_tfo(path)
    assert (first.kind, first.fill) == ("pyramid", "hollow")
    assert (second.kind, second.fill) == ("polygon", "filled")
    np.testing.assert_array_equal(first.vertices[4], [0.5, 1, 0.5])


def test_every_example_in_scenes_reads():
    kinds = {(p.kind, p.fill) for f in SCENES.glob("*.tfo") for p in read_tfo(f)}
    assert {("point", "filled"), ("line", "filled"), ("triangle", "frame"),
            ("triangle", "filled"), ("tetrahedron", "frame"), ("tetrahedron", "hollow"),
            ("tetrahedron", "solid"), ("pyramid", "solid"), ("polygon", "filled")} <= kinds


@pytest.mark.parametrize("text, message", [
    ("", "empty file"),
    ("two\n", "x.tfo:1: expected the number of primitives"),
    ("1\n3 f\n", "x.tfo:2: expected 'nverts type fill'"),
    ("1\n3 q t\n", "x.tfo:2: unknown type 'q'"),
    ("1\n3 f z\n", "x.tfo:2: unknown fill 'z'"),
    ("1\n3 volume t\n", "x.tfo:2: a volume has 4 vertices (tetrahedron) or 5 (pyramid), not 3"),
    ("1\n3 f solid\n", "x.tfo:2: a flat triangle is frame or filled, not solid"),
    ("1\n4 pyramid t\n", "x.tfo:2: a pyramid cannot have 4 vertices"),
    ("1\n3 f t\n0 0 0\n1 0\n", "x.tfo:4: expected 'x y z', got 2 numbers"),
    ("1\n3 f t\n0 0 0\n1 0 zero\n", "x.tfo:4: expected 'x y z', got '1 0 zero'"),
    ("1\n3 f t\n0 0 0\n1 0 nan\n", "x.tfo:4: NaN or infinity"),
    ("1\n3 f t\n0 0 0\n", "x.tfo:2: primitive 1 announces 3 vertices, the file ends after 1"),
    ("2\n1 f t\n0 0 0\n", "x.tfo: 2 primitives announced, the file ends after 1"),
    ("1\n1 f t\n0 0 0\n1 1 1\n", "x.tfo:4: more lines than the 1 primitives announced"),
])
def test_errors_name_the_file_and_line(tmp_path, text, message):
    with pytest.raises(InputError, match=None) as caught:
        read_tfo(write(tmp_path, text))
    assert message in str(caught.value)
    assert "\n" not in str(caught.value)


def test_missing_file(tmp_path):
    with pytest.raises(InputError, match="no such file"):
        read_tfo(tmp_path / "none.tfo")
