"""``--as-mesh`` and ``--compare``: the thesis' "standard image" -- a mesh source rendered as
itself, under the camera, lights and colors its spheres get -- and the two side by side.

Small images (64x48 .. 96x72) of the chamfered cube in ``scenes/`` at few samples.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from scipy.ndimage import binary_erosion, binary_fill_holes

import holorender as hr
from holorender.cli import main
from holorender.errors import InputError
from holorender.formats import read
from holorender.renderer.film import read_exr
from holorender.sources.geometry.normals import (
    corner_normals,
    triangulate,
    vertex_normals,
)
from holorender.view.viewer import Viewer

SCENES = Path(__file__).resolve().parents[1] / "scenes"
CUBE = SCENES / "chamfer-cube.off"
SMALL = dict(width=64, height=48, spp=8, quality=1, radius=0.1)


def coverage(source, **settings) -> np.ndarray:
    """The alpha of ``source`` over a transparent background: where the object is."""
    result = hr.render(source, background="transparent", ground=False, aovs=False,
                       progress=False, **{**SMALL, **settings})
    return result.alpha


def test_the_mesh_fills_the_silhouette_of_its_spheres():
    mesh, spheres = coverage(CUBE, as_mesh=True, quality=2), coverage(CUBE, quality=2)
    inside, outline = mesh > 0.99, binary_fill_holes(spheres > 0.5)
    # the spheres stand out of the surface by their radius: the mesh's outline lies within
    # theirs, a little smaller, never beside it (the same camera)
    assert inside.sum() > 0.25 * mesh.size
    assert (inside & ~outline).sum() <= 0.01 * inside.sum()
    assert 0.75 < inside.sum() / outline.sum() < 1.0
    # a closed surface: nothing shows through it, nor through the default fill of small
    # spheres at quality 1, where the thesis' FilledTriangle3 leaves gaps (measured: 251 of
    # 1031 pixels inside their outline) and so does the default fill at quality 0.5
    def see_through(alpha):
        within = binary_erosion(binary_fill_holes(alpha > 0.5), iterations=2)
        return ((alpha < 0.99) & within).sum() / within.sum()

    assert see_through(coverage(CUBE, as_mesh=True, radius=0.04)) == 0
    assert see_through(coverage(CUBE, radius=0.04)) == 0
    assert see_through(coverage(CUBE, radius=0.04, fill="thesis")) > 0.1
    assert see_through(coverage(CUBE, radius=0.04, quality=0.5)) > 0.1


def test_the_mesh_takes_the_spheres_colors(tmp_path):
    out = tmp_path / "flat.exr"
    assert main(["render", str(CUBE), "--as-mesh", "--shading", "flat", "--color",
                 "0.2,0.4,0.8", "-o", str(out), "--quiet",
                 *[f"--{k}={v}" for k, v in SMALL.items()]]) == 0
    layers = read_exr(out)
    on_mesh = layers["depth"] > 0
    on_mesh &= np.abs(layers["albedo"] - [0.5, 0.5, 0.5]).max(axis=-1) > 0.01  # not the floor
    assert on_mesh.sum() > 500
    np.testing.assert_allclose(np.median(layers["albedo"][on_mesh], axis=0), [0.2, 0.4, 0.8],
                               atol=1e-3)


def test_fast_and_reference_paths_agree_on_a_mesh():
    kwargs = dict(as_mesh=True, material="matte", lighting="sun", spp=64, width=48,
                  height=36, quality=1, radius=0.1, aovs=False, progress=False)
    fast = hr.render(CUBE, backend="fast", **kwargs)
    reference = hr.render(CUBE, backend="reference", **kwargs)
    luminance = np.array([0.2126, 0.7152, 0.0722])
    assert (fast.rgb @ luminance).mean() == pytest.approx((reference.rgb @ luminance).mean(),
                                                         rel=0.02)
    with pytest.raises(InputError, match="--as-mesh with the plastic material needs the fast"):
        hr.render(CUBE, backend="reference", **{**kwargs, "material": "plastic"})


def test_creases_split_the_normals_and_smooth_surfaces_keep_theirs():
    _, cube = read(CUBE)
    triangles, _ = triangulate(cube)
    corners = corner_normals(cube.vertices, triangles)
    a, b, c = (cube.vertices[triangles[:, i]] for i in range(3))
    faces = np.cross(b - a, c - a)
    faces /= np.linalg.norm(faces, axis=1, keepdims=True)
    # a chamfered cube: every corner's normal within 50 degrees of its own face (the
    # chamfers blend in, the cube's faces, 90 degrees apart, never do)
    cosines = np.einsum("tkc,tc->tk", corners, faces)
    assert cosines.min() > np.cos(np.radians(50))
    # a smooth surface (a low sphere): the corners' normals are the vertices'
    _, ball = read(SCENES / "sphere_low.off")
    triangles, _ = triangulate(ball)
    np.testing.assert_allclose(corner_normals(ball.vertices, triangles),
                               vertex_normals(ball.vertices, triangles)[triangles], atol=1e-9)


def test_as_mesh_refuses_what_has_no_mesh(tmp_path, capsys):
    assert main(["render", str(SCENES / "palm.scf"), "--as-mesh", "-o",
                 str(tmp_path / "x.png")]) == 2
    assert capsys.readouterr().err.endswith(
        "palm.scf: --as-mesh renders a mesh or an .iof file, and this holds spheres\n")
    assert not (tmp_path / "x.png").exists()
    with pytest.raises(InputError, match="as_mesh: renders a mesh source's own triangles"):
        hr.render(hr.load_spheres(SCENES / "palm.scf"), as_mesh=True)
    with pytest.raises(InputError, match="--spin turns the spheres, and --as-mesh"):
        hr.turntable(CUBE, tmp_path / "frames", frames=2, spin=True, as_mesh=True, **SMALL)
    with pytest.raises(InputError, match="--as-mesh renders here, not on a cluster"):
        hr.render(CUBE, as_mesh=True, scheduler="tcp://127.0.0.1:1", **SMALL)


def test_compare_puts_the_mesh_beside_its_spheres(tmp_path, capsys):
    out = tmp_path / "fig15.png"
    assert main(["render", str(CUBE), "--compare", "-o", str(out),
                 *[f"--{k}={v}" for k, v in SMALL.items()]]) == 0
    assert capsys.readouterr().err.splitlines()[-1].startswith(
        f"{out}: the mesh and its spheres, side by side (")
    figure = np.asarray(Image.open(out).convert("L"), dtype=float)
    # two 64x48 tiles and labels on white, 8 pixels apart
    assert figure.shape[1] == 2 * 64 + 3 * 8 and figure.shape[0] > 48 + 2 * 8
    left, right = figure[8:56, 8:72], figure[8:56, 80:144]
    assert np.abs(left - right).mean() > 2  # a mesh and its spheres: not the same image
    assert main(["render", str(CUBE), str(CUBE), "--compare", "--out-dir", str(tmp_path)]) == 2
    assert "--compare: one source, an -o image, rendered here" in capsys.readouterr().err


def test_turntables_and_the_viewer_render_the_mesh_too(tmp_path):
    run = hr.turntable(CUBE, tmp_path / "frames", frames=2, as_mesh=True, progress=False,
                       announce=lambda message: None, **SMALL)
    assert len(run.rendered) == 2
    still = hr.render(CUBE, as_mesh=True, aovs=False, progress=False, **SMALL)
    viewer = Viewer(hr.load_scene(CUBE, as_mesh=True, **SMALL), announce=lambda message: None)
    view = viewer.new_view()
    viewer.step(view, moving=False)
    while viewer.needs_work(view):
        viewer.step(view, moving=False)
    rgb, _ = viewer.converged(view)
    np.testing.assert_allclose(rgb, still.rgb, rtol=1e-4, atol=1e-4)  # the same samples
