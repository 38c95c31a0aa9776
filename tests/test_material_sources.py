"""Where spheres' materials come from: PLY and .scf files (the .scf column line), point
clouds' properties (``--map``) and scene files' ``[[materials]]`` groups; bad values are one
line naming the file and the place."""

from __future__ import annotations

import numpy as np
import pytest

import holorender as hr
from holorender.cli import main
from holorender.core.spheres import MATERIAL_PRESETS
from holorender.errors import InputError
from holorender.formats.ply import read_ply_spheres, write_ply_spheres
from holorender.formats.scf import HEADER, read_scf, write_scf

ARRAYS = ("emission", "roughness", "metallic", "transmission", "opacity", "material")


def every_array(pile) -> hr.SphereSet:
    n = len(pile)
    rng = np.random.default_rng(3)
    return pile.replace(emission=np.where((np.arange(n) % 9 == 0)[:, None], 2 * pile.colors, 0),
                        roughness=rng.random(n), metallic=rng.random(n),
                        transmission=rng.random(n), opacity=rng.random(n),
                        material=np.arange(n) % len(MATERIAL_PRESETS))


def assert_same(back: hr.SphereSet, spheres: hr.SphereSet):
    for name in ("centers", "radii", "colors", *ARRAYS):
        expected = getattr(spheres, name)
        if expected is None:
            assert getattr(back, name) is None, name
        else:
            np.testing.assert_array_equal(getattr(back, name), expected, err_msg=name)


@pytest.mark.parametrize("binary", [True, False])
def test_ply_files_carry_the_spheres_light_and_materials(tmp_path, pile, binary):
    def round_trip(name, spheres):
        write_ply_spheres(tmp_path / name, spheres, binary=binary)
        header = (tmp_path / name).read_bytes().split(b"end_header")[0].decode()
        return header, read_ply_spheres(tmp_path / name)

    header, back = round_trip("all.ply", every_array(pile))
    assert "property float emission_red\nproperty float emission_green\n" in header
    assert "property float opacity\nproperty float material\n" in header
    assert "comment material: 0 matte 1 plastic 2 metal 3 glass 4 paper 5 principled" in header
    assert_same(back, every_array(pile))
    # what the spheres do not have is not written, and reads as its default
    header, back = round_trip("rough.ply", pile.replace(roughness=every_array(pile).roughness))
    assert back.metallic is None and back.emission is None
    np.testing.assert_array_equal(back.parameter("metallic"), 0)
    assert back.parameter("roughness") == pytest.approx(every_array(pile).roughness)
    header, back = round_trip("plain.ply", pile)
    assert back.emission is None and "emission" not in header
    assert_same(back, pile)


def test_a_lone_emission_property_is_a_strength_times_the_color(tmp_path):
    (tmp_path / "lamp.ply").write_text(
        "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
        "property float z\nproperty float radius\nproperty float red\nproperty float green\n"
        "property float blue\nproperty float emission\nend_header\n"
        "0 0 0 1 1 0.5 0.25 2\n3 0 0 1 0.2 0.2 0.2 0\n")
    np.testing.assert_allclose(read_ply_spheres(tmp_path / "lamp.ply").emission,
                               [[2, 1, 0.5], [0, 0, 0]])


def test_a_bad_preset_index_in_a_file_names_the_file_and_the_sphere(tmp_path):
    (tmp_path / "bad.ply").write_text(
        "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
        "property float z\nproperty float radius\nproperty float red\nproperty float green\n"
        "property float blue\nproperty float material\nend_header\n"
        "0 0 0 1 1 1 1 2\n3 0 0 1 1 1 1 2.5\n")
    with pytest.raises(InputError, match=r"bad\.ply: sphere 1: material must be an index "
                                         r"0 to 5 \(matte plastic metal glass paper principled\)"):
        read_ply_spheres(tmp_path / "bad.ply")


def test_scf_files_name_their_extra_columns_on_their_first_line(tmp_path, pile):
    spheres = every_array(pile)
    write_scf(tmp_path / "all.scf", spheres)
    first = (tmp_path / "all.scf").read_text().splitlines()[0]
    assert first == ("# columns: x y z radius r g b emission_red emission_green emission_blue "
                     "roughness metallic transmission opacity material")
    assert_same(read_scf(tmp_path / "all.scf"), spheres)
    # spheres without a material of their own: the thesis' seven columns, as before
    write_scf(tmp_path / "plain.scf", pile)
    assert (tmp_path / "plain.scf").read_bytes().startswith(HEADER)
    assert_same(read_scf(tmp_path / "plain.scf"), pile)
    # a lone emission column is a strength times the sphere's color
    (tmp_path / "glow.scf").write_text("# columns: x y z radius r g b emission\n"
                                       "0 0 0 1 1 0.5 0.25 2\n")
    np.testing.assert_array_equal(read_scf(tmp_path / "glow.scf").emission, [[2, 1, 0.5]])


@pytest.mark.parametrize("text, message", [
    ("# columns: x y z radius r g b shine\n0 0 0 1 1 1 1 1\n",
     "glow.scf:1: unknown column 'shine' (known: emission_red"),
    ("# columns: x y z r g b radius\n0 0 0 1 1 1 1\n",
     "glow.scf:1: the columns must start with x y z radius r g b"),
    ("# columns: x y z radius r g b opacity opacity\n0 0 0 1 1 1 1 1 1\n",
     "glow.scf:1: column 'opacity' appears twice"),
    ("# columns: x y z radius r g b emission_red\n0 0 0 1 1 1 1 1\n",
     "glow.scf:1: emission is the three columns emission_red emission_green emission_blue, "
     "or one column emission"),
    ("# columns: x y z radius r g b opacity\n0 0 0 1 1 1 1 1\n0 0 0 1 1 1 1 1.5\n",
     "glow.scf:3: opacity outside [0, 1]: opacity = 1.5"),
    ("# columns: x y z radius r g b material\n0 0 0 1 1 1 1 7\n",
     "glow.scf:2: material must be an index 0 to 5: material = 7"),
    ("# columns: x y z radius r g b opacity\n0 0 0 1 1 1 1\n",
     "glow.scf:2: record cut short: 7 of 8 numbers (x y z radius r g b opacity)"),
])
def test_bad_scf_columns_are_one_line_naming_the_line(tmp_path, text, message):
    (tmp_path / "glow.scf").write_text(text)
    with pytest.raises(InputError) as caught:
        read_scf(tmp_path / "glow.scf")
    assert str(caught.value).startswith(str(tmp_path / message.split(":")[0]) + ":")
    assert message.split(":", 1)[1] in str(caught.value)


def cloud_file(path, n: int = 400):
    """A PLY point cloud with a ``temperature`` and a ``kind`` property."""
    rng = np.random.default_rng(5)
    points = rng.normal(size=(n, 3)).astype(np.float32)
    temperature = np.linspace(10, 90, n, dtype=np.float32)
    kind = (np.arange(n) % 3).astype(np.float32)
    header = ("ply\nformat binary_little_endian 1.0\nelement vertex {}\nproperty float x\n"
              "property float y\nproperty float z\nproperty float temperature\n"
              "property float kind\nend_header\n").format(n)
    path.write_bytes(header.encode() + np.column_stack([points, temperature, kind]).tobytes())
    return temperature, kind


def test_cloud_properties_set_the_spheres_parameters(tmp_path):
    temperature, kind = cloud_file(tmp_path / "cloud.ply")
    scene = hr.load_scene(tmp_path / "cloud.ply", map="emission=temperature,roughness=temperature,"
                          "material=kind", emission_colormap="inferno", emission_strength=5)
    spheres = scene.spheres(announce=lambda _: None)
    unit = (temperature - 10) / 80
    np.testing.assert_allclose(spheres.roughness, unit, atol=1e-6)
    np.testing.assert_array_equal(spheres.material, kind)
    glow = spheres.emission.max(axis=1)
    assert glow[0] == 0 and glow[-1] == pytest.approx(5 * 0.998, rel=0.02)  # inferno's top
    assert np.all(np.diff(spheres.emission.sum(axis=1)) >= -1e-6)  # brighter as it warms
    # without a colormap the glow is the sphere's own color, as bright as the property
    plain = hr.load_scene(tmp_path / "cloud.ply", map="opacity=temperature,emission=temperature")
    spheres = plain.spheres(announce=lambda _: None)
    np.testing.assert_allclose(spheres.emission, unit[:, None] * spheres.colors, atol=1e-6)
    np.testing.assert_allclose(spheres.opacity, unit, atol=1e-6)


def test_bad_maps_are_one_line_errors(tmp_path, capsys):
    cloud_file(tmp_path / "cloud.ply")
    out = tmp_path / "out.png"
    assert main(["render", str(tmp_path / "cloud.ply"), "-o", str(out), "--map",
                 "shine=temperature"]) == 2
    assert "--map: must be PARAM=PROP pairs, PARAM one of roughness" in capsys.readouterr().err
    assert main(["render", str(tmp_path / "cloud.ply"), "-o", str(out), "--map",
                 "opacity=pressure", "--quiet"]) == 2
    assert ("cloud.ply: no property 'pressure' to map to opacity (properties: kind, "
            "temperature)") in capsys.readouterr().err
    assert not out.exists()


def group_scene(tmp_path, groups: str):
    spheres = hr.SphereSet([[0, 0, 0], [2, 0, 0], [4, 0, 0]], [0.8] * 3,
                           [[0.9, 0.9, 1.0], [1.0, 0.2, 0.1], [0.3, 0.3, 0.3]])
    hr.save_spheres(tmp_path / "three.scf", spheres)
    (tmp_path / "three.toml").write_text('source = "three.scf"\nmaterial = "plastic"\n' + groups)
    return tmp_path / "three.toml"


def test_scene_file_groups_give_spheres_of_a_color_their_material(tmp_path):
    scene = hr.load_scene(group_scene(tmp_path, """
[[materials]]
color = [0.9, 0.9, 1.0]
material = "glass"

[[materials]]
color = [1.0, 0.2, 0.1]
emission = 4
roughness = 0.2

[[materials]]
opacity = 0.5

[[materials]]
color = [0.3, 0.3, 0.3]
opacity = 1
emission = [0, 0, 2]
"""))
    notes = []
    spheres = scene.spheres(notes.append)
    names = [MATERIAL_PRESETS[k] for k in spheres.material]
    assert names == ["glass", "principled", "plastic"]  # the third keeps the setting's
    np.testing.assert_allclose(spheres.emission, [[0, 0, 0], [4, 0.8, 0.4], [0, 0, 2]])
    np.testing.assert_allclose(spheres.roughness, [0.5, 0.2, 0.5])
    np.testing.assert_array_equal(spheres.opacity, [0.5, 0.5, 1])
    assert notes == []
    # it renders, on the fast path
    image = hr.render(spheres, settings=scene.settings.replace(width=24, height=18, spp=4),
                      progress=False)
    assert image.rgb.max() > 0


def test_bad_groups_name_the_file_the_group_and_the_key(tmp_path):
    with pytest.raises(InputError, match=r"three\.toml: \[\[materials\]\] 1: opacity: must be "
                                         r"a number in \[0, 1\], got 2"):
        hr.load_scene(group_scene(tmp_path, "[[materials]]\nopacity = 2\n"))
    with pytest.raises(InputError, match=r"three\.toml: \[\[materials\]\] 1: unknown "
                                         r"materials setting 'shine'"):
        hr.load_scene(group_scene(tmp_path, "[[materials]]\nshine = 2\n"))
    with pytest.raises(InputError, match=r"three\.toml: \[\[materials\]\] 1: material: must "
                                         r"be one of matte, plastic"):
        hr.load_scene(group_scene(tmp_path, '[[materials]]\nmaterial = "gold"\n'))
    notes = []
    hr.load_scene(group_scene(tmp_path, "[[materials]]\ncolor = [0, 1, 0]\nopacity = 0.5\n")
                  ).spheres(notes.append)
    assert notes == [f"{tmp_path / 'three.toml'}: [[materials]] 1: no sphere has the color "
                     "0, 1, 0"]
