"""Objects into spheres (the thesis' CreateSceneFile): meshes, .iof triangles and .tfo
primitives become a shaded :class:`~holorender.core.spheres.SphereSet`.

Every object is reduced to two kinds of parts, each handled as whole arrays:

* triangles with a normal and a color at each corner, filled with spheres about ``2r/q``
  apart (:func:`~holorender.sources.geometry.surface_fill.surface_spheres`; fill ``thesis``: the
  thesis' FilledTriangle3, :func:`~holorender.sources.geometry.primitives.filled_triangle_spheres`),
  each sphere taking the corner normals and colors interpolated at its barycentric weights;
* edges between vertices with normals and colors, drawn as frames (each edge once, each
  vertex once), each sphere taking its edge's end normals interpolated along it.

Solid tetrahedra and pyramids are filled by recursive splitting inside a shell of their
filled faces; their spheres take the direction from the primitive's centroid as their
normal. Colors then come from the shading: ``thesis`` (per-sphere Phong,
:mod:`holorender.sources.shading`), ``flat`` (one color) or ``mesh`` (the file's own vertex or face
colors).
"""

from __future__ import annotations

import functools
import os
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from ..core.config import DIRECTION, RGB, TERMS, Choice, Number, Optional, Options, Whole, setting
from ..errors import InputError, to_stderr
from .geometry import primitives as prim
from .geometry.normals import corner_normals, polygon_normals, triangulate, vertex_normals
from .geometry.surface_fill import SurfaceFill
from .mesh import Mesh
from .shading import (PhongParams, interpolate_normals, lerp_normals, normalize, phong_colors,
                      radial_normals)
from ..core.spheres import SphereSet

FILLS = ("filled", "thesis", "frame", "hollow", "solid")  # .tfo: each primitive its own
SHADINGS = ("auto", "thesis", "flat", "mesh")
AUTO_RADIUS_FRACTION = 0.25  # of the median edge length
_THESIS = PhongParams()


@dataclass(frozen=True)
class SpherizeOptions(Options):
    """How objects become spheres (a scene file's ``[spherize]`` table).

    ``quality``: below 1 the spheres leave gaps, at 1 neighbours touch, above 1 they overlap.
    ``light``, ``view``, ``exponent`` and the per-channel ``(red, green, blue)`` terms
    ``ambient``, ``diffuse``, ``specular`` make the thesis' Phong model (:attr:`phong`).
    """

    KIND: ClassVar[str] = "spherize "

    quality: float = setting(
        1.0, Number(positive=True),
        "below 1 the spheres leave gaps, at 1 they touch, above 1 they overlap", "spherize")
    radius: float | None = setting(None, Optional(Number(positive=True)), "sphere radius",
                                   "spherize", shown="a quarter of the median edge length, said")
    fill: str = setting("filled", Choice(FILLS),
                        "meshes: filled (spheres 2r/q apart, closed from quality 1.2), thesis "
                        "(the thesis' FilledTriangle3) or frame; .tfo files: thesis fills their "
                        "triangles, polygons and volumes the thesis' way", "spherize")
    shading: str = setting("auto", Choice(SHADINGS),
                           "thesis: per-sphere Phong; flat: --color; mesh: the file's colors; "
                           "auto: thesis for sphere files (spherize) and the holodeck look, "
                           "else the file's colors if it has any, else flat", "spherize")
    color: tuple = setting((0.8, 0.8, 0.8), RGB,
                           "the color of flat shading, and of point clouds' --color-by color",
                           "spherize", metavar="R,G,B")
    light: tuple = setting(tuple(_THESIS.light), DIRECTION,
                           "Phong light direction (travelling into the scene)", "spherize",
                           metavar="X,Y,Z", shown="0.1,0.2,-1")
    view: tuple = setting(tuple(_THESIS.view), DIRECTION, "Phong view direction", "spherize",
                          metavar="X,Y,Z", shown="0,0,-1")
    exponent: float = setting(_THESIS.exponent, Number(at_least=0), "Phong specular exponent",
                              "spherize")
    ambient: tuple = setting(tuple(_THESIS.coefficients[0]), TERMS, "Phong ka per channel",
                             "spherize", metavar="R,G,B")
    diffuse: tuple = setting(tuple(_THESIS.coefficients[1]), TERMS, "Phong kd per channel",
                             "spherize", metavar="R,G,B")
    specular: tuple = setting(tuple(_THESIS.coefficients[2]), TERMS, "Phong ks per channel",
                              "spherize", metavar="R,G,B")
    max_spheres: int = setting(prim.MAX_SPHERES, Whole(1),
                               "refuse to make more spheres than this", "spherize",
                               shown=f"{prim.MAX_SPHERES:,}")

    @functools.cached_property
    def phong(self) -> PhongParams:
        """The thesis' lighting model with these options."""
        terms = np.array([self.ambient, self.diffuse, self.specular])  # (term, channel)
        return PhongParams(self.light, self.view, tuple(terms[:, 0]), tuple(terms[:, 1]),
                           tuple(terms[:, 2]), self.exponent)


def resolved_shading(options: SpherizeOptions, kind: str, data,
                     baked: bool) -> SpherizeOptions:
    """``options`` with ``shading = "auto"`` made what it means for this object: ``thesis``
    where the spheres' colors are the image (``baked``: a sphere file written by
    ``spherize``, the holodeck look), else under path-traced light -- which shades the
    spheres itself -- the file's own colors (``mesh``) if it has any, else ``flat``
    (``--color``, a light grey). Any other shading is kept."""
    if options.shading != "auto":
        return options
    if baked:
        shading = "thesis"
    elif kind == "mesh" and (data.vertex_colors is not None or data.face_colors is not None):
        shading = "mesh"
    else:
        shading = "flat"
    return options.replace(shading=shading)


def spherize(kind: str, data, options: SpherizeOptions, source: str = "objects",
             announce=None) -> SphereSet:
    """The spheres of an object file's contents, as :func:`holorender.formats.read` gives
    them: ``kind`` ``"mesh"``, ``"primitives"`` or ``"triangles"`` and its ``data``. The
    spherize functions read ``auto`` shading as ``thesis`` (see :func:`resolved_shading`
    for what a render makes of it)."""
    if kind == "mesh":
        return spherize_mesh(data, options, source, announce)
    if kind == "primitives":
        return spherize_primitives(data, options, source, announce)
    if kind == "triangles":
        return spherize_triangles(*data, options, source, announce)
    raise InputError(f"{source}: holds {kind}, not objects to spherize")


# ------------------------------------------------------------------------------ meshes
def spherize_mesh(mesh: Mesh, options: SpherizeOptions, source: str = "mesh",
                  announce=None) -> SphereSet:
    """A mesh as filled triangles or as a frame of its polygon edges.

    Normals are the area-weighted vertex normals; ``mesh`` shading takes the vertex colors
    (interpolated) or else the face colors."""
    if options.fill not in ("filled", "thesis", "frame"):
        raise InputError(f"{source}: a mesh is spherized 'filled', 'thesis' or 'frame', not "
                         f"{options.fill!r} (solid needs .tfo tetrahedra or pyramids)")
    triangles, face_of = triangulate(mesh)
    if len(triangles) == 0:
        raise InputError(f"{source}: the mesh has no faces")
    vertex_colors = face_colors = None
    if options.shading == "mesh":
        vertex_colors, face_colors = _mesh_colors(mesh, source)
    edges = prim.polygon_edges(mesh.face_sizes, mesh.face_indices)
    radius = options.radius or _auto_radius(mesh.vertices, edges, source, announce)
    normals = vertex_normals(mesh.vertices, triangles)
    if options.fill == "frame":
        if face_colors is not None:
            vertex_colors = _face_colors_at_vertices(mesh, face_colors)
        return _frame(mesh.vertices, normals, vertex_colors, edges, radius, options, source)
    corner_colors = None
    if vertex_colors is not None:
        corner_colors = vertex_colors[triangles]
    elif face_colors is not None:
        corner_colors = np.repeat(face_colors[face_of][:, None], 3, axis=1)
    return _filled(mesh.vertices, triangles, normals[triangles], corner_colors, radius,
                   options, source)


def spherize_triangles(vertices: np.ndarray, normals: np.ndarray, options: SpherizeOptions,
                       source: str = "triangles", announce=None) -> SphereSet:
    """Triangles ``(T, 3, 3)`` with corner normals ``(T, 3, 3)`` (an .iof file's contents)."""
    if options.fill not in ("filled", "thesis", "frame"):
        raise InputError(f"{source}: triangles are spherized 'filled', 'thesis' or 'frame', "
                         f"not {options.fill!r}")
    if options.shading == "mesh":
        raise InputError(f"{source}: an .iof file has no colors for --shading mesh")
    # corners at one position are one vertex, so shared edges and corners are drawn once
    points, corner = np.unique(vertices.reshape(-1, 3), axis=0, return_inverse=True)
    edges = prim.triangle_edges(corner.reshape(-1, 3))
    radius = options.radius or _auto_radius(points, edges, source, announce)
    if options.fill == "frame":
        point_normals = np.zeros_like(points)
        point_normals[corner.ravel()] = normals.reshape(-1, 3)  # one of each vertex's corners
        return _frame(points, point_normals, None, edges, radius, options, source)
    return _filled(points, corner.reshape(-1, 3), normals, None, radius, options, source)


# ------------------------------------------------------------------------------ surfaces
@dataclass(frozen=True, eq=False)
class Surface:
    """An object's own triangles, to render in place of its spheres (``--as-mesh``, the
    thesis' "standard image"): ``vertices`` float64 ``(V, 3)``, ``triangles`` int64
    ``(T, 3)``, smooth unit ``normals`` ``(V, 3)`` (split at creases, see
    :func:`~holorender.sources.geometry.normals.corner_normals`) and linear RGB ``colors``
    ``(V, 3)``, shaded as the spheres are (thesis Phong at each vertex, ``--color``, or the
    file's colors)."""
    vertices: np.ndarray
    triangles: np.ndarray
    normals: np.ndarray
    colors: np.ndarray


def surface(kind: str, data, options: SpherizeOptions, source: str = "objects") -> Surface:
    """The :class:`Surface` of a mesh or an .iof file's triangles (``kind``, ``data`` as
    :func:`holorender.formats.read` gives them); InputError for anything else.
    ``options.shading`` must be resolved (:func:`resolved_shading`)."""
    mesh_colors = None
    if kind == "mesh":  # each triangle its own corners: a crease splits its vertices
        triangles, face_of = triangulate(data)
        if len(triangles) == 0:
            raise InputError(f"{source}: the mesh has no faces")
        vertices = data.vertices[triangles].reshape(-1, 3)
        normals = corner_normals(data.vertices, triangles).reshape(-1, 3)
        if options.shading == "mesh":
            vertex_colors, face_colors = _mesh_colors(data, source)
            mesh_colors = (vertex_colors[triangles] if vertex_colors is not None
                           else np.repeat(face_colors[face_of], 3, axis=0)).reshape(-1, 3)
    elif kind == "triangles":
        if options.shading == "mesh":
            raise InputError(f"{source}: an .iof file has no colors for --shading mesh")
        vertices, normals = data[0].reshape(-1, 3), normalize(data[1].reshape(-1, 3))
    else:
        raise InputError(f"{source}: --as-mesh renders a mesh or an .iof file, and this holds "
                         f"{'spheres' if kind == 'spheres' else kind}")
    return Surface(np.asarray(vertices, np.float64), np.arange(len(vertices)).reshape(-1, 3),
                   normals, _shade(normals, mesh_colors, options))


# ------------------------------------------------------------------------------ .tfo
def spherize_primitives(primitives, options: SpherizeOptions, source: str = "primitives",
                        announce=None) -> SphereSet:
    """.tfo primitives (:class:`~holorender.formats.tfo.Primitive`), each with its own fill.

    Flat primitives face the viewer: their normal is the one of the plane's two that points
    to the eye; a point's normal points to the eye, a line's is the direction to the eye
    made perpendicular to the line. Frames and hollow volumes take the direction from the
    primitive's centroid at each vertex, solids at each sphere.
    """
    if options.shading == "mesh":
        raise InputError(f"{source}: a .tfo file has no colors for --shading mesh")
    notes = [p.note for p in primitives if p.note]
    if notes:  # once, however many lines the letters contradict
        (announce or to_stderr)(f"holorender: {notes[0]}" + (
            f" (and {len(notes) - 1} more such line{'s' * (len(notes) > 2)})"
            if len(notes) > 1 else ""))
    lengths = np.concatenate([np.linalg.norm(p.vertices[e[:, 0]] - p.vertices[e[:, 1]], axis=1)
                              for p in primitives for e in [_local_edges(p)]])
    everything = np.concatenate([p.vertices for p in primitives])
    radius = options.radius or _auto_radius_from(lengths, everything, source, announce)
    groups = {}
    for p in primitives:
        groups.setdefault((p.kind, p.fill), []).append(p.vertices)
    # count every group first, so that a run over the limit allocates nothing
    plans = [_plan(kind, fill, shapes, radius, options) for (kind, fill), shapes in groups.items()]
    _check_count(sum(count for count, _ in plans), options, source)
    parts = [build() for _, build in plans]
    centers = np.concatenate([c for c, _ in parts])
    normals = np.concatenate([n for _, n in parts])
    return _spheres(centers, radius, _shade(normals, None, options))


def _local_edges(primitive) -> np.ndarray:
    """A primitive's edges ``(E, 2)`` as indices into its own vertices."""
    n = len(primitive.vertices)
    if primitive.kind == "tetrahedron":
        return prim.TET_EDGES
    if primitive.kind == "pyramid":
        return prim.PYRAMID_EDGES
    if n == 1:
        return np.zeros((0, 2), np.int64)
    if n == 2:
        return np.array([[0, 1]])
    return np.stack([np.arange(n), (np.arange(n) + 1) % n], axis=1)


def _plan(kind, fill, shapes, radius, options):
    """``(sphere count, build)`` for one group of like primitives; ``build()`` returns
    their sphere centers ``(M, 3)`` and normals ``(M, 3)``."""
    q, eye = options.quality, options.phong.to_eye
    if kind == "point":
        pts = np.stack(shapes)[:, 0]
        return len(pts), lambda: (pts.copy(), np.tile(eye, (len(pts), 1)))
    if kind == "line":
        pts = np.stack(shapes)

        def line():
            centers, owner, _ = prim.line_spheres(pts[:, 0], pts[:, 1], q, radius, max_spheres=None)
            d = normalize(pts[:, 1] - pts[:, 0], fallback=eye)[owner]
            return centers, normalize(eye - (d @ eye)[:, None] * d, fallback=eye)
        return prim.line_sphere_count(pts[:, 0], pts[:, 1], q, radius), line
    if kind in ("triangle", "polygon"):
        return _flat_polygons(shapes, fill, radius, options)
    return _volumes(kind, fill, np.stack(shapes), radius, options)


def _flat_polygons(shapes, fill, radius, options):
    """Planar polygons (triangles too) facing the eye, filled or as frames: ``(count, build)``."""
    q = options.quality
    sizes = np.array([len(s) for s in shapes])
    mesh = Mesh(np.concatenate(shapes), sizes, np.arange(sizes.sum()))
    plane = polygon_normals(mesh)
    plane *= np.where(plane @ options.phong.to_eye < 0, -1.0, 1.0)[:, None]
    normals = np.repeat(plane, sizes, axis=0)  # every vertex of a face: its plane's normal
    if fill == "frame":
        edges = prim.polygon_edges(mesh.face_sizes, mesh.face_indices)

        def frame():
            centers, owner, t, _, _ = prim.frame_spheres(mesh.vertices, edges, q, radius,
                                                         max_spheres=None)
            ends = edges[owner]
            return centers, lerp_normals(normals[ends[:, 0]], normals[ends[:, 1]], t)
        return prim.frame_sphere_count(mesh.vertices, edges, q, radius), frame
    triangles, _ = triangulate(mesh)
    count, make = _triangle_fill(mesh.vertices, triangles, q, radius, options.fill)

    def filled():
        centers, owner, bary = make()
        return centers, interpolate_normals(normals[triangles][owner], bary)
    return count, filled


def _volumes(kind, fill, pts, radius, options):
    """Tetrahedra ``(K, 4, 3)`` or pyramids ``(K, 5, 3)`` as frame, hollow or solid:
    ``(count, build)``."""
    fill = "solid" if fill == "filled" else fill
    tetrahedra = kind == "tetrahedron"
    surface = "thesis" if options.fill == "thesis" else "filled"
    count = (prim.tetrahedron_count if tetrahedra else prim.pyramid_count)(
        pts, fill, options.quality, radius, surface)

    def build():
        make = prim.tetrahedron_spheres if tetrahedra else prim.pyramid_spheres
        spheres = make(pts, fill, options.quality, radius, max_spheres=None, surface=surface)
        centroid = pts.mean(axis=1)[spheres.owner]
        if fill == "solid":
            return spheres.centers, radial_normals(spheres.centers, centroid)
        corners = pts[spheres.owner]  # (M, P, 3)
        rows = np.arange(len(spheres.owner))
        if fill == "frame":
            ends = (prim.TET_EDGES if tetrahedra else prim.PYRAMID_EDGES)[spheres.part]
            n0 = radial_normals(corners[rows, ends[:, 0]], centroid)
            n1 = radial_normals(corners[rows, ends[:, 1]], centroid)
            return spheres.centers, lerp_normals(n0, n1, spheres.t)
        table = prim.TET_FACES if tetrahedra else prim.PYRAMID_FACES
        faces = corners[rows[:, None], table[spheres.part]]  # (M, 3, 3)
        n = normalize(np.cross(faces[:, 1] - faces[:, 0], faces[:, 2] - faces[:, 0]))
        outward = np.where(((faces.mean(axis=1) - centroid) * n).sum(axis=1) < 0, -1.0, 1.0)
        return spheres.centers, n * outward[:, None]
    return count, build


# ------------------------------------------------------------------------------ parts
def _triangle_fill(vertices, triangles, quality, radius, fill):
    """``(sphere count, build)`` of triangles ``(T, 3)`` into ``vertices (V, 3)`` filled
    ``fill`` (``thesis``: FilledTriangle3; else spheres ``2r/q`` apart); ``build()`` gives
    ``(centers (M, 3), owner (M,) triangle, bary (M, 3))``."""
    if fill == "thesis":
        tri = vertices[triangles]
        return (prim.filled_triangle_count(tri, quality, radius),
                lambda: prim.filled_triangle_spheres(tri, quality, radius, max_spheres=None))
    surface = SurfaceFill(vertices, triangles, quality, radius)
    return len(surface), surface.spheres


def _filled(vertices, triangles, tri_normals, tri_colors, radius, options, source) -> SphereSet:
    """Triangles ``(T, 3)`` into ``vertices (V, 3)`` filled with spheres; corner normals and
    colors ``(T, 3, 3)``."""
    count, make = _triangle_fill(vertices, triangles, options.quality, radius, options.fill)
    _check_count(count, options, source)
    centers, owner, bary = make()
    normals = interpolate_normals(tri_normals[owner], bary)
    colors = None if tri_colors is None else np.einsum("mk,mkc->mc", bary, tri_colors[owner])
    return _spheres(centers, radius, _shade(normals, colors, options))


def _frame(vertices, normals, vertex_colors, edges, radius, options, source) -> SphereSet:
    """Unique ``edges (E, 2)`` between ``vertices (V, 3)`` as lines of spheres."""
    _check_count(prim.frame_sphere_count(vertices, edges, options.quality, radius),
                 options, source)
    centers, owner, t, _, _ = prim.frame_spheres(vertices, edges, options.quality, radius,
                                                 max_spheres=None)
    ends = edges[owner]
    sphere_normals = lerp_normals(normals[ends[:, 0]], normals[ends[:, 1]], t)
    colors = None
    if vertex_colors is not None:
        colors = (1 - t)[:, None] * vertex_colors[ends[:, 0]] + t[:, None] * vertex_colors[ends[:, 1]]
    return _spheres(centers, radius, _shade(sphere_normals, colors, options))


def _shade(normals, mesh_colors, options) -> np.ndarray:
    """Per-sphere colors ``(M, 3)`` for the chosen shading (``auto``: ``thesis``)."""
    if options.shading in ("thesis", "auto"):
        return phong_colors(normals, options.phong)
    if options.shading == "flat":
        return np.tile(np.asarray(options.color, np.float32), (len(normals), 1))
    return np.clip(mesh_colors, 0, 1)


def _mesh_colors(mesh: Mesh, source):
    """``(vertex colors, None)`` or ``(None, face colors)`` for ``mesh`` shading."""
    if mesh.vertex_colors is not None:
        return mesh.vertex_colors, None
    if mesh.face_colors is not None:
        return None, mesh.face_colors
    raise InputError(f"{source}: the mesh has no vertex or face colors for --shading mesh")


def _face_colors_at_vertices(mesh: Mesh, face_colors: np.ndarray) -> np.ndarray:
    """Vertex colors ``(V, 3)``: each vertex the mean color of the faces around it."""
    face = np.repeat(np.arange(len(mesh)), mesh.face_sizes)
    counts = np.bincount(mesh.face_indices, minlength=len(mesh.vertices))
    summed = np.column_stack([np.bincount(mesh.face_indices, face_colors[face, c],
                                          minlength=len(mesh.vertices)) for c in range(3)])
    return summed / np.maximum(counts, 1)[:, None]


def _spheres(centers, radius, colors) -> SphereSet:
    return SphereSet(centers, np.full(len(centers), radius, np.float32), colors)


def _check_count(count: int, options, source) -> None:
    if count > options.max_spheres:
        raise InputError(f"{source}: would make {count:,} spheres, more than the limit of "
                         f"{options.max_spheres:,} (raise --max-spheres, lower --quality or "
                         "raise --radius)")


def _auto_radius(vertices, edges, source, announce) -> float:
    lengths = np.linalg.norm(vertices[edges[:, 0]] - vertices[edges[:, 1]], axis=1)
    return _auto_radius_from(lengths, vertices, source, announce)


def _auto_radius_from(lengths, vertices, source, announce) -> float:
    """A quarter of the median edge length (or of 1 % of the extent, for points alone)."""
    lengths = lengths[lengths > 0]
    if len(lengths):
        radius, why = AUTO_RADIUS_FRACTION * float(np.median(lengths)), "a quarter of the median edge length"
    else:
        extent = float(np.ptp(vertices, axis=0).max()) if len(vertices) else 0.0
        radius, why = (0.01 * extent, "1 % of the extent") if extent > 0 else (0.1, "a default")
    (announce or to_stderr)(
        f"holorender: {os.fspath(source)}: no --radius given, using {radius:.6g} ({why})")
    return radius
