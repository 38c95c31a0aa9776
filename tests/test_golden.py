"""Golden-image regression checks: the shipped catalogue against its goldens, and the
tester itself on a small scene made here (changes it must catch, noise it must let pass)."""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import numpy as np
import pytest

from holorender import golden
from holorender.cli import main
from holorender.core.spheres import SphereSet
from holorender.errors import InputError
from holorender.formats import save_spheres as write_spheres
from holorender.renderer.film import read_exr, save_image

ROOT = Path(__file__).resolve().parents[1]


# --------------------------------------------------------------------------- the catalogue
@pytest.mark.slow
def test_catalogue_passes_against_the_committed_goldens(tmp_path, capsys):
    """THE COMMITTED GOLDENS: every scenes/*.toml against golden/NAME.exr. This fails until
    the goldens are committed (``holorender golden update``), and whenever a change alters
    what a scene looks like: then see the report it names, and update the goldens if the
    change is meant."""
    scenes = golden.find_scenes((), ROOT / "scenes")
    status = golden.check(scenes, ROOT / "golden", tmp_path / "report")
    out = capsys.readouterr().out
    assert status == 0, out
    assert out.count("PASS ") == len(scenes)


# --------------------------------------------------------------------------- a small scene
SCENE_TOML = """source = "{source}"
width = 640
height = 480
spp = 64
{extra}
[golden]
width = 96
height = 72
spp = 32
{golden}"""

# 20 spheres, 4 rows of 5 on a floor, five colors; DROPPED is in the front row, well visible
DROPPED = 17


def twenty_spheres() -> SphereSet:
    x, z = np.meshgrid(np.linspace(-2, 2, 5), np.linspace(-1.5, 1.5, 4))
    radii = np.tile([0.35, 0.45, 0.4, 0.5, 0.38], 4).astype(np.float32)
    centers = np.stack([x.ravel(), radii, z.ravel()], axis=1)
    palette = np.array([[0.85, 0.25, 0.2], [0.3, 0.75, 0.35], [0.3, 0.4, 0.9],
                        [0.9, 0.9, 0.9], [0.95, 0.8, 0.3]], np.float32)
    colors = palette[(np.arange(20) * 3) % 5]
    return SphereSet(centers, radii, colors)


def write_scene(folder: Path, spheres: SphereSet, extra: str = "", golden_table: str = "") -> Path:
    """``folder/scene.toml`` (every variant has the stem ``scene``, so one golden) and its spheres."""
    folder.mkdir(parents=True, exist_ok=True)
    write_spheres(folder / "scene.scf", spheres)
    path = folder / "scene.toml"
    path.write_text(SCENE_TOML.format(source="scene.scf", extra=extra, golden=golden_table))
    return path


@pytest.fixture(scope="module")
def base(tmp_path_factory):
    """The small scene and its golden, made by ``update``: ``(scene.toml, golden folder)``."""
    root = tmp_path_factory.mktemp("golden")
    scene = write_scene(root / "base", twenty_spheres())
    assert golden.update([scene], root / "golden") == 0
    return scene, root / "golden"


def variant(tmp_path, kind: str) -> Path:
    spheres = twenty_spheres()
    if kind == "camera turned 3 degrees":
        return write_scene(tmp_path, spheres, "azimuth = 33")  # the default is 30
    if kind == "matte -> plastic":
        return write_scene(tmp_path, spheres, 'material = "plastic"')
    if kind == "10 % darker":
        return write_scene(tmp_path, SphereSet(spheres.centers, spheres.radii, spheres.colors * 0.9))
    if kind == "a sphere dropped":
        keep = np.arange(len(spheres)) != DROPPED
        return write_scene(tmp_path, SphereSet(spheres.centers[keep], spheres.radii[keep],
                                               spheres.colors[keep]))
    if kind == "another seed":
        return write_scene(tmp_path, spheres, golden_table="seed = 7")
    raise ValueError(kind)


def test_golden_holds_rgb_and_the_variance_layer(base):
    scene, golden_dir = base
    layers = read_exr(golden_dir / "scene.exr")
    assert layers["rgb"].shape == (72, 96, 3) and layers["variance"].shape == (72, 96, 3)
    assert layers["variance"].max() > 0 and layers["rgb"].mean() > 0.05
    result = golden.golden_render(scene)  # deterministic: the same seed, the same image
    assert np.array_equal(result.rgb, layers["rgb"])
    assert np.array_equal(result.variance, layers["variance"])


@pytest.mark.parametrize("kind", ["camera turned 3 degrees", "matte -> plastic", "10 % darker",
                                  "a sphere dropped"])
def test_a_change_fails(base, tmp_path, capsys, kind):
    _, golden_dir = base
    status = golden.check([variant(tmp_path, kind)], golden_dir, tmp_path / "report")
    out = capsys.readouterr().out
    assert status == 1, out
    assert re.search(r"^FAIL scene: flip \d\.\d{3}.*, mean rel .* %, beyond 4σ .* %", out, re.M), out
    assert " > " in out  # names the figure over its limit


def test_another_seed_passes(base, tmp_path, capsys):
    _, golden_dir = base
    status = golden.check([variant(tmp_path, "another seed")], golden_dir, tmp_path / "report")
    out = capsys.readouterr().out
    assert status == 0, out
    assert out.startswith("PASS scene: flip ")
    assert not (tmp_path / "report").exists()  # no failure, no report


def test_report_shows_the_failed_scene(base, tmp_path, capsys):
    _, golden_dir = base
    report = tmp_path / "report"
    assert golden.check([variant(tmp_path / "v", "10 % darker")], golden_dir, report) == 1
    line = capsys.readouterr().out.splitlines()[0]
    page = (report / "index.html").read_text(encoding="utf-8")
    images = re.findall(r'<img src="([^"]+)"', page)
    assert images == ["scene-golden.png", "scene-new.png", "scene-flip.png"]
    assert all((report / name).is_file() for name in images)
    assert (report / "scene-new.exr").is_file() and 'href="scene-new.exr"' in page
    assert line.replace(">", "&gt;") in page  # the verdict with its figures
    assert read_exr(report / "scene-new.exr")["rgb"].shape == (72, 96, 3)


def test_missing_golden_fails_and_says_how_to_make_it(base, tmp_path, capsys):
    scene, _ = base
    assert golden.check([scene], tmp_path / "empty", tmp_path / "report") == 1
    out = capsys.readouterr().out
    assert "FAIL scene: no golden" in out and "holorender golden update scene" in out
    assert (tmp_path / "report" / "scene-new.png").is_file()
    (tmp_path / "broken").mkdir()
    (tmp_path / "broken" / "scene.exr").write_bytes(b"not an image")
    assert golden.check([scene], tmp_path / "broken", tmp_path / "report") == 1
    assert "recreate it with: holorender golden update scene" in capsys.readouterr().out


def test_cli_exit_codes_and_update_says_what_changed(base, tmp_path, capsys):
    scene, golden_dir = base
    goldens = tmp_path / "golden"
    shutil.copytree(golden_dir, goldens)
    flags = ["--scenes", str(scene.parent), "--golden", str(goldens),
             "--report", str(tmp_path / "report")]
    assert main(["golden", "check", "scene", *flags]) == 0
    darker = variant(tmp_path / "darker", "10 % darker")
    assert main(["golden", "check", str(darker), *flags]) == 1
    assert main(["golden", "check", "nosuch", *flags]) == 2
    err = capsys.readouterr().err
    assert "unknown scene 'nosuch'" in err and "known in" in err and "scene" in err

    update_flags = flags[:4]
    assert main(["golden", "update", "scene", *update_flags]) == 0
    assert capsys.readouterr().out.startswith("unchanged scene")
    assert main(["golden", "update", str(darker), *update_flags]) == 0
    out = capsys.readouterr().out
    assert out.startswith("changed scene: flip ") and "outside the thresholds" in out
    assert main(["golden", "check", str(darker), *flags]) == 0  # the new golden is the darker one
    (goldens / "scene.exr").unlink()
    assert main(["golden", "update", "scene", *update_flags]) == 0
    assert capsys.readouterr().out.splitlines()[-1].startswith("new scene")


def test_per_scene_thresholds_in_the_golden_table(base, tmp_path, capsys):
    _, golden_dir = base
    spheres = twenty_spheres()
    darker = SphereSet(spheres.centers, spheres.radii, spheres.colors * 0.9)
    lax = write_scene(tmp_path, darker, golden_table="flip = 1\nmean_rel = 1\nbeyond = 1\n")
    assert golden.check([lax], golden_dir, tmp_path / "report") == 0
    bad = write_scene(tmp_path / "bad", spheres, golden_table="flips = 0.1\n")
    with pytest.raises(InputError, match=r"unknown \[golden\] setting 'flips'"):
        golden.check([bad], golden_dir, tmp_path / "report")
    bad = write_scene(tmp_path / "bad", spheres, golden_table="seed = -1\n")
    with pytest.raises(InputError) as info:
        golden.check([bad], golden_dir, tmp_path / "report")
    assert str(info.value) == f"{bad}: [golden] seed: must be a whole number in [0, 2^31), got -1"


def test_alpha_is_compared_where_the_golden_has_it(tmp_path, capsys):
    scene = write_scene(tmp_path / "clear", twenty_spheres(), 'background = "transparent"')
    goldens = tmp_path / "golden"
    assert golden.update([scene], goldens) == 0
    capsys.readouterr()
    assert golden.check([scene], goldens, tmp_path / "report") == 0
    assert re.search(r"^PASS scene: .*, alpha mean rel 0\.00 %, alpha beyond 4σ 0\.00 %$",
                     capsys.readouterr().out, re.M)
    # the same rgb, the coverage changed: a 12 x 12 patch of background half covered, and
    # (once more) the spheres of the front row's left half gone transparent
    layers = read_exr(goldens / "scene.exr")
    empty = layers["alpha"] == 0
    assert empty.mean() > 0.2 and layers["alpha"].max() == 1
    for name, change in (("patch", (slice(0, 12), slice(0, 12))),
                         ("row", (slice(36, 72), slice(0, 48)))):
        alpha = layers["alpha"].copy()
        if name == "patch":
            assert empty[change].all()
            alpha[change] = 0.5
        else:
            alpha[change] = np.where(alpha[change] == 1, 0.9, alpha[change])
        changed = tmp_path / name
        changed.mkdir()
        save_image(changed / "scene.exr", layers["rgb"], alpha, {"variance": layers["variance"]})
        assert golden.check([scene], changed, tmp_path / "report") == 1
        line = capsys.readouterr().out.splitlines()[0]
        assert re.match(r"FAIL scene: flip 0\.000, mean rel 0\.00 %, beyond 4σ 0\.00 %, "
                        r"alpha mean rel \d+\.\d\d %( > 1\.5 %)?, alpha beyond 4σ \d+\.\d\d % "
                        r"> 1 %$", line), line
    # a golden without alpha (an opaque background): no alpha figures
    opaque = golden.compare(layers["rgb"], layers["rgb"], new_alpha=layers["alpha"])
    assert opaque.passed and opaque.alpha_mean_rel is None and "alpha" not in opaque.figures()


# --------------------------------------------------------------------------- compare itself
def test_compare_alpha_against_its_standard_error():
    rng = np.random.default_rng(0)
    rgb = rng.uniform(0, 1, (24, 32, 3)).astype(np.float32)
    alpha = np.zeros((24, 32), np.float32)
    alpha[6:18, 8:24] = 1
    alpha[6:18, 8] = 0.5  # an edge: coverage noise allowed there
    same = golden.compare(rgb, rgb, golden_alpha=alpha, new_alpha=alpha, samples=32)
    assert same.passed and same.alpha_mean_rel == 0 and same.alpha_beyond == 0
    edge = alpha.copy()
    edge[6:18, 8] = 0.6  # within 4 standard errors of a mean of 32: sqrt(0.5 (1 - 0.5) / 32)
    assert golden.compare(rgb, rgb, golden_alpha=alpha, new_alpha=edge, samples=32).alpha_beyond == 0
    # a corner gone: 4 of the 768 pixels, from covered to clear, where no noise is
    cut = alpha.copy()
    cut[6:8, 22:24] = 0
    local = golden.compare(rgb, rgb, thresholds={"beyond": 0.005}, golden_alpha=alpha,
                           new_alpha=cut, samples=32)
    assert local.failed == ["alpha_mean_rel", "alpha_beyond"]
    assert "alpha mean rel 2.15 % > 1.5 %, alpha beyond 4σ 0.52 % > 0.5 %" in local.verdict("x")
    assert local.alpha_beyond == pytest.approx(4 / 768)
    assert local.alpha_mean_rel == pytest.approx(4 / alpha.sum())
    # a new render without alpha is opaque against a golden with it
    opaque = golden.compare(rgb, rgb, golden_alpha=alpha, samples=32)
    assert opaque.failed == ["alpha_mean_rel", "alpha_beyond"]
    assert "alpha mean rel 312.90 % > 1.5 %" in opaque.verdict("x")  # (768 - 186) / 186


def test_compare_identical_and_mismatched_images():
    rng = np.random.default_rng(0)
    rgb = rng.uniform(0, 1, (24, 32, 3)).astype(np.float32)
    var = np.full_like(rgb, 1e-4)
    same = golden.compare(rgb, rgb, var, var)
    assert same.passed and same.flip == 0 and same.mean_rel == 0 and same.beyond == 0
    assert same.verdict("x") == "PASS x: flip 0.000, mean rel 0.00 %, beyond 4σ 0.00 %"
    assert same.error_map.shape == (24, 32)
    # four pixels far off: a sharp local change, beyond 4 sigma
    spot = rgb.copy()
    spot[4:6, 4:6] += 0.5
    local = golden.compare(spot, rgb, var, var, {"beyond": 0.005})
    assert local.failed == ["beyond"] and local.beyond_scales[1] == pytest.approx(4 / 768)
    # one block beyond is let off at the coarser scales: the pixels decide
    assert local.beyond == max(local.beyond_scales.values()) == pytest.approx(4 / 768)
    assert "beyond 4σ 0.52 % > 0.5 %" in local.verdict("x")
    # no variance layers: no beyond figure
    assert golden.compare(rgb, rgb).beyond is None
    wrong = golden.compare(rgb[:12], rgb, var, var)
    assert wrong.failed == ["size"] and "32x12 differs from the golden's 32x24" in wrong.verdict("x")


def test_scene_names_resolve_in_the_catalogue_folder():
    scenes = golden.find_scenes((), ROOT / "scenes")
    assert scenes and all(p.suffix == ".toml" for p in scenes)
    first = scenes[0]
    assert golden.find_scenes([first.stem], ROOT / "scenes") == [first]
    assert golden.find_scenes([str(first)], "elsewhere") == [first]
    with pytest.raises(InputError, match="unknown scene 'nope'.*" + re.escape(first.stem)):
        golden.find_scenes(["nope"], ROOT / "scenes")


def test_heat_map_runs_black_to_yellow():
    ramp = golden.heat_map(np.array([[0.0, 0.5, 1.0, 2.0]]))
    assert ramp.shape == (1, 4, 3) and ramp.dtype == np.uint8
    assert ramp[0, 0].tolist() == [0, 0, 4] and ramp[0, 3].tolist() == [252, 253, 191]
    assert ramp[0, 1, 0] > ramp[0, 1, 1]  # the middle is red-purple
