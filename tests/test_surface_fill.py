"""The default fill of surfaces: spheres about 2r/q apart, measured on the surface.

A point of the surface is *uncovered* when it is farther than r from every sphere center:
a ray along the normal there passes between the spheres. Measured on 50,000 points
sampled uniformly (by area) on real meshes at holorender's default radius and on generated
meshes with slivers, clusters of tiny triangles and triangles of mixed sizes.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.spatial import Delaunay, cKDTree

from holorender.errors import InputError
from holorender.formats.off import read_off
from holorender.sources.geometry import primitives as prim
from holorender.sources.geometry.normals import triangulate
from holorender.sources.geometry.surface_fill import (
    surface_sphere_count,
    surface_spheres,
)
from holorender.sources.objects import AUTO_RADIUS_FRACTION

MODELS = Path(__file__).resolve().parents[2] / "shared" / "models"
if not MODELS.is_dir():
    MODELS = Path(__file__).resolve().parents[1] / "scenes"


def shared_mesh(name):
    """``(vertices, triangles, radius)``: the radius holorender takes by default, a quarter
    of the median length of the faces' edges."""
    mesh = read_off(MODELS / name)
    edges = prim.polygon_edges(mesh.face_sizes, mesh.face_indices)
    return mesh.vertices, triangulate(mesh)[0], auto_radius(mesh.vertices, edges)


def wavy(points2d):
    """Points of the unit square on a gently curved sheet: ``(V, 3)``."""
    x, y = points2d.T
    return np.column_stack([x, y, 0.15 * np.sin(3 * x) * np.cos(2 * y)])


def irregular_mesh(seed=0):
    """Delaunay triangles of random points, a cluster of tiny triangles and a row of slivers
    (points 0.002 off one line), on a curved sheet."""
    rng = np.random.default_rng(seed)
    edge = np.linspace(0, 1, 9)
    border = np.concatenate([np.column_stack([edge, np.zeros(9)]),
                             np.column_stack([edge, np.ones(9)]),
                             np.column_stack([np.zeros(9), edge]),
                             np.column_stack([np.ones(9), edge])])
    p = np.concatenate([rng.uniform(0, 1, (400, 2)), rng.uniform(0.4, 0.6, (400, 2)),
                        np.column_stack([rng.uniform(0, 1, 60),
                                         0.7 + rng.normal(0, 0.002, 60)]), border])
    p = np.unique(np.round(p, 9), axis=0)
    return triangle_mesh(wavy(p), Delaunay(p).simplices.astype(np.int64))


def mixed_mesh():
    """One big triangle beside a fan of 40 needles and a grid of small triangles, sharing
    their edges: sizes over two orders of magnitude."""
    fan = np.column_stack([np.linspace(0, 1, 41), np.zeros(41)])
    grid = np.stack(np.meshgrid(np.linspace(0, 1, 21), np.linspace(-0.5, 0), indexing="ij"),
                    -1).reshape(-1, 2)[21:]                    # below the fan, sharing y = 0
    p = np.concatenate([fan, [[0.5, 1.0]], grid])
    p = np.unique(np.round(p, 9), axis=0)
    return triangle_mesh(wavy(p), Delaunay(p).simplices.astype(np.int64))


def auto_radius(v, edges):
    return AUTO_RADIUS_FRACTION * float(np.median(np.linalg.norm(v[edges[:, 1]]
                                                                 - v[edges[:, 0]], axis=1)))


def triangle_mesh(v, t):
    return v, t, auto_radius(v, prim.triangle_edges(t))


def surface_points(v, t, n=50_000, seed=1):
    rng = np.random.default_rng(seed)
    corners = v[t]
    area = prim.triangle_areas(corners)
    face = rng.choice(len(t), n, p=area / area.sum())
    u, w = rng.random(n), rng.random(n)
    flip = u + w > 1
    u[flip], w[flip] = 1 - u[flip], 1 - w[flip]
    c = corners[face]
    return c[:, 0] + u[:, None] * (c[:, 1] - c[:, 0]) + w[:, None] * (c[:, 2] - c[:, 0])


def uncovered(centers, points, r) -> float:
    d, _ = cKDTree(centers).query(points, distance_upper_bound=r)
    return float(np.mean(~np.isfinite(d)))


MESHES = {
    "bunny_adaptive.off": lambda: shared_mesh("bunny_adaptive.off"),
    "beetle.off": lambda: shared_mesh("beetle.off"),
    "fandisk_quads.off": lambda: shared_mesh("fandisk_quads.off"),
    "chamfer-cube.off": lambda: shared_mesh("chamfer-cube.off"),
    "hemisphere.off": lambda: shared_mesh("hemisphere.off"),
    "irregular": irregular_mesh,
    "mixed sizes": mixed_mesh,
}


@pytest.fixture(scope="module", params=[(name, scale) for name in MESHES
                                        for scale in (1.0, 1 / 3)],
                ids=lambda p: f"{p[0]}-r*{p[1]:.2f}")
def surface(request):
    name, scale = request.param
    v, t, r = MESHES[name]()
    return name, v, t, r * scale, surface_points(v, t)


def test_closed_from_quality_1_2_and_open_at_0_5(surface):
    _, v, t, r, points = surface
    for q in (1.2, 2.0):
        assert uncovered(surface_spheres(v, t, q, r)[0], points, r) <= 0.001, q
    assert uncovered(surface_spheres(v, t, 0.5, r)[0], points, r) > 0.25


def test_spacing_at_quality_1(surface):
    """Neighbours at q = 1: the median nearest-neighbour distance is 0.39 to 0.77 x 2r on
    the real meshes, 0.27 to 0.59 on the generated ones (the fan of 40 needles meeting at
    one corner is the worst: each needle's edge gets its spheres), and no two spheres sit
    at one place: edges and corners shared by faces are drawn once. (The issue asked for
    within 10 % of 2r, which no fill that also closes the surface at q = 1.2 reaches on
    such meshes; see the README.)"""
    name, v, t, r, _ = surface
    centers = surface_spheres(v, t, 1.0, r)[0]
    d = cKDTree(centers).query(centers, k=2)[0][:, 1]
    assert (0.35 if name.endswith(".off") else 0.25) < np.median(d) / (2 * r) < 1.0
    assert d.min() > 1e-6 * r


def test_count_and_positions_on_the_triangles(surface):
    _, v, t, r, _ = surface
    centers, owner, bary = surface_spheres(v, t, 1.0, r)
    assert len(centers) == surface_sphere_count(v, t, 1.0, r)
    assert bary.min() >= 0 and np.allclose(bary.sum(axis=1), 1)
    np.testing.assert_allclose(np.einsum("mk,mkc->mc", bary, v[t[owner]]), centers, atol=1e-12)
    # every vertex once
    assert (cKDTree(centers).query(v[np.unique(t)])[0] < 1e-12).all()
    # the same input, the same spheres, in the same order
    again = surface_spheres(v, t, 1.0, r)
    assert all(np.array_equal(a, b) for a, b in zip(again, (centers, owner, bary)))


def square(size_a=1.0):
    """Two triangles of different sizes sharing the edge x = 0, y in [0, 1]."""
    v = np.array([[0, 0, 0], [0, 1, 0], [-size_a, 0.5, 0], [0.3, 0.5, 0]], float)
    return v, np.array([[0, 1, 2], [1, 0, 3]])


def test_a_shared_edge_is_drawn_once_for_faces_of_two_sizes():
    v, t = square(2.0)
    centers = surface_spheres(v, t, 1.0, 0.05)[0]
    on_edge = centers[np.abs(centers[:, 0]) < 1e-12]
    # spacing 0.1: ten intervals, eleven spheres, none twice
    assert len(on_edge) == 11
    np.testing.assert_allclose(np.sort(on_edge[:, 1]), np.linspace(0, 1, 11), atol=1e-12)


def test_coincident_vertices_are_one_vertex():
    v, t = square()
    split = np.vstack([v, v[:2]])                       # the second triangle's own copies
    t2 = np.array([[0, 1, 2], [5, 4, 3]])
    a = surface_spheres(v, t, 1.0, 0.05)[0]
    b = surface_spheres(split, t2, 1.0, 0.05)[0]
    assert len(a) == len(b) == surface_sphere_count(split, t2, 1.0, 0.05)


def test_a_sliver_gets_its_edges_spheres_and_no_crowd_inside():
    v = np.array([[0, 0, 0], [10, 0, 0], [5, 0.01, 0]], float)
    centers = surface_spheres(v, [[0, 1, 2]], 1.0, 0.5)[0]
    # spacing 1: the long edge 10 intervals, the two halves 6 each (5.00001 > 5), no rows
    assert len(centers) == 3 + 9 + 5 + 5
    # a wide triangle of the same longest side is filled inside
    wide = np.array([[0, 0, 0], [10, 0, 0], [5, 8, 0]], float)
    assert len(surface_spheres(wide, [[0, 1, 2]], 1.0, 0.5)[0]) > 40


def test_quality_changes_the_count_smoothly():
    v, t, r = shared_mesh("sphere_low.off")
    counts = [surface_sphere_count(v, t, q, r) for q in (1.0, 1.1, 1.2, 1.5, 2.0)]
    assert all(b > a for a, b in zip(counts, counts[1:]))
    # about q^2 more spheres: twice the quality, three to four times the spheres
    assert 2.5 < counts[-1] / counts[0] < 4.5


def test_degenerate_triangles_and_bad_input():
    v = np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0], [0, 0, 0]], float)
    # a collinear triangle and one of two coincident corners: corners and edges only, on
    # the segment (the three vertices, then 1 + 1 + 3 inside the edges of lengths 1, 1, 2)
    centers = surface_spheres(v, [[0, 1, 2], [0, 3, 1]], 1.0, 0.25)[0]
    assert len(centers) == 3 + 5 == surface_sphere_count(v, [[0, 1, 2], [0, 3, 1]], 1.0, 0.25)
    assert np.abs(centers[:, 1:]).max() == 0 and set(np.round(centers[:, 0], 9)) == \
        {0, 0.5, 1, 1.5, 2}
    with pytest.raises(InputError, match="vertex index 7 out of range"):
        surface_spheres(v, [[0, 1, 7]], 1.0, 0.1)
    with pytest.raises(InputError, match="radius must be a finite number > 0"):
        surface_spheres(v, [[0, 1, 2]], 1.0, -1)
    with pytest.raises(InputError, match="absurd"):
        surface_sphere_count(v * 1e9, [[0, 1, 2]], 1.0, 1e-9)
    with pytest.raises(InputError, match="exceed the limit of 10"):
        surface_spheres(v, [[0, 1, 2]], 1.0, 0.01, max_spheres=10)


@pytest.mark.parametrize("fill", ["hollow", "solid"])
def test_faces_of_tetrahedra_and_pyramids_closed(fill):
    """Measured before: the thesis' way leaves 4-44 % of their faces open at q = 1.2 (its
    solid split jumps 8x a level, and the leaves' centroids never reach the faces)."""
    rng = np.random.default_rng(3)
    unit_pyramid = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [.5, .5, 1]], float)
    for shapes, faces, make in (
            (rng.uniform(-1, 1, (20, 4, 3)), prim.TET_FACES, prim.tetrahedron_spheres),
            (unit_pyramid + rng.uniform(-3, 3, (10, 1, 3)), prim.PYRAMID_FACES,
             prim.pyramid_spheres)):
        K, C = shapes.shape[:2]
        points = surface_points(shapes.reshape(-1, 3),
                                (faces[None] + C * np.arange(K)[:, None, None]).reshape(-1, 3))
        assert uncovered(make(shapes, fill, 1.2, 0.05).centers, points, 0.05) <= 0.001
        if fill == "solid":
            thesis = make(shapes, fill, 1.2, 0.05, surface="thesis").centers
            assert uncovered(thesis, points, 0.05) > 0.1
