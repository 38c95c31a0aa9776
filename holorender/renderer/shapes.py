"""Shapes: the spheres (one ``linearcurve`` shape, or one ``sphere`` per element) and the floor.

The fast path's spheres are Embree's round linear curves: one segment per sphere, its first
control point the sphere's center, its second ``SEGMENT`` radii from there (Embree drops
segments of length zero), both of the sphere's radius -- a capsule that holds the sphere,
which the integrator's exact re-solve of each hit makes a sphere. The integrator reads each
sphere's center and radius from that first point (:func:`sphere_of`): the shape's data is
the spheres' only copy. Embree intersects curves natively, where
Mitsuba's ``ellipsoids`` (the shape before) is a user geometry called back per candidate:
measured, 2 % less time per sample at 100k spheres, 14 % at 1M. ``linearcurve`` loads only
from a file, so the shape is loaded from a file of one segment and its data then replaced
(:func:`set_sphere_curves`), which costs no parsing.
"""

from __future__ import annotations

import contextlib
import os
import tempfile

import drjit as dr
import mitsuba as mi
import numpy as np

from ..core.spheres import CHUNK, MATERIAL_DEFAULTS, MATERIAL_PRESETS
from ..errors import InputError
from .materials import ground_dict, sphere_bsdf_dict

SEGMENT = 1e-3  # a sphere's segment length, in radii
# Its direction: x, unless rays run along x. Embree misses a round segment seen exactly
# end-on, which only an orthographic view along it does (every ray parallel to it), so an
# orthographic scene's segments lie across its view (see BuiltScene.aim_camera)
SEGMENT_AXIS = (1.0, 0.0, 0.0)
VERTEX_COLOR_ATTRIBUTE = "vertex_color"  # a surface's own colors, per vertex
VERTEX_COLOR = {"type": "mesh_attribute", "name": VERTEX_COLOR_ATTRIBUTE}
ONE_SEGMENT = "0 0 0 1\n0.001 0 0 1\n"  # the file the shape is loaded from


@contextlib.contextmanager
def sphere_curves_dict(bsdf):
    """Yield the dict of the spheres' shape (of one placeholder segment, read from a file
    that lasts as long as the context): load it, then :func:`set_sphere_curves`."""
    fd, path = tempfile.mkstemp(suffix=".txt", prefix="holorender-curve-")
    try:
        with os.fdopen(fd, "w") as f:
            f.write(ONE_SEGMENT)
        yield {"type": "linearcurve", "id": "spheres", "filename": path, "bsdf": bsdf}
    finally:
        os.unlink(path)


# the grid the spheres are ordered along (see spatial_order): 2^5 cells an axis, a 15-bit
# Morton key, which NumPy's stable argsort sorts by radix (linear in N)
ORDER_BITS = 5
# each axis' 5 bits spread to every third place: the Morton key of a cell is
# SPREAD[x] | SPREAD[y] << 1 | SPREAD[z] << 2
SPREAD = np.array([sum(((v >> b) & 1) << (3 * b) for b in range(ORDER_BITS))
                   for v in range(1 << ORDER_BITS)], np.uint16)


def spatial_order(centers: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """The order ``(N,)`` (uint32) of the spheres ``centers`` ``(N, 3)`` along a Morton curve
    through the cells of a grid of 32^3 over the bounds ``lo``, ``hi`` ``(3,)`` that hold
    them, the caller's order kept within a cell: spheres near in space come near in memory,
    so that Embree's build, its traversal and the integrator's gathers for a ray's candidates
    share cache lines (a simulation's file lists its particles by id, scattered through the
    box). Measured at 10M random spheres, in the caller's order against this one: Embree's
    build 1.7x the CPU time, passes 1.15x; a finer curve (2^10 cells an axis, a 30-bit key)
    gave neither more. The key takes 16 bits, so the sort is NumPy's radix sort: linear in N
    and stable (the same order for the same spheres: an image's seed holds)."""
    scale = np.float32((1 << ORDER_BITS) / max(float((np.asarray(hi) - lo).max()), 1e-30))
    key = np.empty(len(centers), np.uint16)
    for start in range(0, len(centers), CHUNK):  # (a column at a time: see surface_bounds)
        chunk, part = centers[start:start + CHUNK], key[start:start + CHUNK]
        for axis in range(3):
            cell = ((chunk[:, axis] - lo[axis]) * scale).astype(np.int32)
            spread = SPREAD.take(np.clip(cell, 0, (1 << ORDER_BITS) - 1, out=cell))
            part[...] = spread if axis == 0 else part | spread << axis
    return np.argsort(key, kind="stable").astype(np.uint32)


def jit_array(kind, values: np.ndarray, dtype=np.float32):
    """``values`` as the Dr.Jit array type ``kind`` (``mi.Float``, ``mi.UInt32``...), in
    memory aligned for its vector loads. Dr.Jit maps a NumPy array's memory as it is, and a
    kernel's code (its hash, so whether it is compiled again) depends on whether each array
    it reads is aligned: NumPy's buffers come at addresses that vary from one allocation to
    the next (measured: a film's first moved frame compiled the render's kernel anew)."""
    values = np.ascontiguousarray(values, dtype)
    if values.ctypes.data % 64:
        buffer = np.empty(values.nbytes + 64, np.uint8)
        offset = -buffer.ctypes.data % 64
        aligned = buffer[offset:offset + values.nbytes].view(dtype).reshape(values.shape)
        aligned[...] = values
        values = aligned
    return kind(values.ravel())


def held_values(kind, values: np.ndarray, order: np.ndarray):
    """Per-sphere ``values`` ``(N,)`` or ``(N, k)`` (float32) in ``order`` (uint32 ``(N,)``,
    see :func:`spatial_order`) as the Dr.Jit array ``kind`` (``mi.Float``, ``mi.Color3f``):
    one gather, in a kernel of Dr.Jit's own memory."""
    values = np.ascontiguousarray(values, np.float32)
    held = dr.gather(kind, mi.Float(values.ravel()), mi.UInt32(order))
    dr.eval(held)
    return held


def sphere_points(centers: np.ndarray, radii: np.ndarray, order: np.ndarray, unit: float,
                  up: str = "y", axis=SEGMENT_AXIS):
    """The control points of the spheres' segments as the shape holds them: ``mi.Float``
    ``(8 N)``, sphere ``order[k]`` the k-th segment, its first point ``(x, y, z, r)`` its center
    and radius, its second ``SEGMENT`` radii along the unit vector ``axis`` from there.
    ``centers`` ``(N, 3)`` (float32 or float64, the caller's order) are given in the data's
    axes (``up``) and units, ``radii`` ``(N,)`` so too (float32), or as the held radii of
    points already made (:func:`held_radii`: moved spheres keep theirs); the points are in the
    scene's frame (y up) and units (``unit`` long): the values :func:`~.scene.to_y_up` and a
    float64 division give (the centers, from float32), a float32 division (the radii). One
    kernel, on all cores; every value it depends on is opaque, so another scene or pose
    compiles nothing new."""
    n = len(radii)
    k = dr.arange(mi.UInt32, n)
    i = dr.gather(mi.UInt32, mi.UInt32(np.ascontiguousarray(order, np.uint32)), k)
    c = dr.gather(mi.Point3f, mi.Float(np.ascontiguousarray(centers, np.float32).ravel()), i)
    x, y, z = (mi.Float(mi.Float64(v) / dr.opaque(mi.Float64, unit)) for v in c)
    if up != "y":  # z up: (x, y, z) -> (x, z, -y)
        y, z = z, -y
    r = radii if not isinstance(radii, np.ndarray) else \
        dr.gather(mi.Float, mi.Float(np.ascontiguousarray(radii, np.float32)), i) \
        / dr.opaque(mi.Float, np.float32(unit))
    points = _segments(k, x, y, z, r, axis, n)
    dr.eval(points)
    return points


def held_radii(points):
    """The radii of ``points`` (see :func:`sphere_points`), in their order (unevaluated: read
    by the kernel that uses them)."""
    return dr.gather(mi.Float, points, dr.arange(mi.UInt32, dr.width(points) // 8) * 8 + 3)


def turned_points(points, axis):
    """``points`` (see :func:`sphere_points`) with each segment's second point along the unit
    vector ``axis`` instead (an orthographic view's, across its rays)."""
    n = dr.width(points) // 8
    k = dr.arange(mi.UInt32, n)
    first = dr.gather(mi.Point4f, points, 2 * k)
    turned = _segments(k, first.x, first.y, first.z, first.w, axis, n)
    dr.eval(turned)
    return turned


def _segments(k, x, y, z, r, axis, n):
    """The flat control points ``(8 n)`` of segments ``k`` from ``(x, y, z, r)``, the
    second point ``SEGMENT r`` along ``axis`` (opaque: a new axis compiles nothing)."""
    step = SEGMENT * r
    ax, ay, az = (dr.opaque(mi.Float, float(a)) for a in axis)
    points = dr.empty(mi.Float, 8 * n)
    # (one packet of eight floats a sphere: one kernel, where a scatter a value made eight)
    dr.scatter(points, dr.llvm.ad.ArrayXf(x, y, z, r, dr.fma(step, ax, x), dr.fma(step, ay, y),
                                          dr.fma(step, az, z), r), k)
    return points


def sphere_of(points, index, active=True):
    """``(center, radius)`` of the spheres ``index`` (uint32, the shape's order) in
    ``points`` (see :func:`sphere_points`): each one load of its segment's first point."""
    first = dr.gather(mi.Point4f, points, 2 * index, active)
    return mi.Point3f(first.x, first.y, first.z), first.w


def set_sphere_curves(params, points) -> None:
    """Make the loaded shape's segments those of ``points`` (see :func:`sphere_points`;
    ``params``: the scene's ``mi.traverse``, the shape's id ``spheres``)."""
    n = dr.width(points) // 8
    params["spheres.control_point_count"] = 2 * n
    params["spheres.control_points"] = points
    params["spheres.segment_indices"] = dr.arange(mi.UInt32, n) * 2
    # the shape's update first, alone: the temporaries of its bounding box (Mitsuba 3.9's
    # device_reduce_bbox, six floats a control point: 48 B a sphere) go back from Dr.Jit's
    # cache of freed memory before the scene (depth 0) builds Embree's BVH beside them; in
    # one params.update() they were a sixth of a 10M still's peak
    scene = {node: keys for node, keys in params.nodes_to_update.items() if node[0] == 0}
    for node in scene:
        del params.nodes_to_update[node]
    params.update()
    dr.flush_malloc_cache()
    for (_, node), keys in scene.items():
        node.parameters_changed(list(keys))


def surface_mesh(mi, vertices, triangles, normals, colors, bsdf, emits: bool = False):
    """A Mitsuba mesh (loaded) of ``triangles (T, 3)`` between ``vertices (V, 3)`` with
    smooth ``normals (V, 3)`` and a ``vertex_color`` attribute ``colors (V, 3)`` (linear
    RGB), which ``bsdf`` (a dict or a loaded BSDF; with ``emits``, an area emitter too)
    reads: an object's own surface, in the scene's frame and units, as its spheres are."""
    props = mi.Properties()
    props["bsdf"] = mi.load_dict(bsdf) if isinstance(bsdf, dict) else bsdf
    if emits:
        props["emitter"] = mi.load_dict({"type": "area", "radiance": VERTEX_COLOR})
    mesh = mi.Mesh("surface", len(vertices), len(triangles), props=props,
                   has_vertex_normals=True)
    params = mi.traverse(mesh)
    floats, indices = type(params["vertex_positions"]), type(params["faces"])  # the variant's
    params["vertex_positions"] = floats(np.ascontiguousarray(vertices, np.float32).ravel())
    params["vertex_normals"] = floats(np.ascontiguousarray(normals, np.float32).ravel())
    params["faces"] = indices(np.ascontiguousarray(triangles, np.uint32).ravel())
    mesh.add_attribute(VERTEX_COLOR_ATTRIBUTE, 3,
                       floats(np.ascontiguousarray(colors, np.float32).ravel()))
    params.update()
    return mesh



def sphere_dicts(centers, radii, spheres, look, material: str, emission=None) -> dict:
    """The reference path's scene: one Mitsuba ``sphere`` per element at ``centers``
    ``(N, 3)`` of ``radii`` ``(N,)`` (the scene's frame and units), each with its own
    material (``{"sphere_0": {...}, ...}``): the preset of the ``spheres``' (a
    :class:`~holorender.core.spheres.SphereSet`) material index, else of their own parameters,
    else ``material``'s, as ``look`` replaces it, under the sphere's opacity; ``emission``
    ``(N, 3)`` makes each an area light. This is the validation path, so a dict per sphere
    is what it is for."""
    presets = [look.material(MATERIAL_PRESETS[k]) for k in spheres.presets(material)]
    parameters = np.column_stack([spheres.parameter(name) for name in MATERIAL_DEFAULTS])
    # glass needs its far side: its spheres keep opacity 1, unmasked
    transmits = np.array([p == "glass" or (p == "principled" and t > 0)
                          for p, t in zip(presets, parameters[:, 2])])
    opacity = spheres.opacity
    if opacity is not None and (transmits & (opacity < 1)).any():
        raise InputError(f"sphere {np.argmax(transmits & (opacity < 1))}: an opacity below 1 "
                         "on a sphere that transmits (glass) renders on the fast path only")
    shapes = {}
    for i, (c, r, rgb) in enumerate(zip(centers.tolist(), radii.tolist(),
                                        spheres.colors.tolist())):
        masked = opacity is not None and not transmits[i]
        bsdf = sphere_bsdf_dict(presets[i], {"type": "rgb", "value": rgb},
                                parameters[i].tolist(), float(opacity[i]) if masked else None)
        shape = {"type": "sphere", "center": c, "radius": r, "bsdf": bsdf}
        if emission is not None:
            shape["emitter"] = {"type": "area",
                                "radiance": {"type": "rgb", "value": emission[i].tolist()}}
        shapes[f"sphere_{i}"] = shape
    return shapes


def sphere_transform(mi, center, radius: float):
    """The ``to_world`` of a reference-path ``sphere`` at ``center`` of ``radius`` (so that
    posing a sphere is a parameter update, not a new shape)."""
    return mi.ScalarTransform4f().translate(list(center)) @ mi.ScalarTransform4f().scale(radius)


def ground_plane_dict(mi, height: float, center, radius: float) -> dict:
    """A matte floor at ``height`` (y), wide enough to reach the horizon in any framing."""
    size = 1e4 * radius  # so far that the horizon shows no gap below the sky
    return {"type": "rectangle",
            "to_world": mi.ScalarTransform4f().translate(
                [float(center[0]), height, float(center[2])])
            @ mi.ScalarTransform4f().rotate([1, 0, 0], -90) @ mi.ScalarTransform4f().scale(size),
            "bsdf": ground_dict()}
