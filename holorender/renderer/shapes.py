"""Shapes: the spheres (one ``linearcurve`` shape, or one ``sphere`` per element) and the floor.

The fast path's spheres are Embree's round linear curves: one segment per sphere, both its
control points at the sphere's center (``SEGMENT`` radii apart: Embree drops segments of
length zero) and of its radius -- a capsule that holds the sphere, which the integrator's
exact re-solve of each hit makes a sphere. Embree intersects curves natively, where
Mitsuba's ``ellipsoids`` (the shape before) is a user geometry called back per candidate:
measured, 2 % less time per sample at 100k spheres, 14 % at 1M. ``linearcurve`` loads only
from a file, so the shape is loaded from a file of one segment and its data then replaced
(:func:`set_sphere_curves`), which costs no parsing.
"""

from __future__ import annotations

import contextlib
import os
import tempfile

import numpy as np

from ..core.spheres import MATERIAL_DEFAULTS, MATERIAL_PRESETS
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


def spatial_order(centers: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """The order ``(N,)`` of the spheres ``centers`` ``(N, 3)`` along a Morton curve through
    bounds ``lo``, ``hi`` ``(3,)`` that hold them (1024 steps an axis): spheres near in
    space come near in memory, so that the shape's data and the integrator's gathers for a
    ray's candidates share cache lines (a simulation's file lists its particles by id,
    scattered through the box). Measured at 1M random spheres, 640x480, 10 interleaved
    passes: -10 % time (median), -7.5 % (best)."""
    step = max(float((np.asarray(hi) - lo).max()), 1e-30) / 1023
    code = np.zeros(len(centers), np.uint32)
    for axis in range(3):  # each axis' 10 bits spread to every third place, interleaved
        v = ((centers[:, axis] - lo[axis]) / step).astype(np.uint32)
        v = (v | (v << 16)) & 0x030000FF
        v = (v | (v << 8)) & 0x0300F00F
        v = (v | (v << 4)) & 0x030C30C3
        v = (v | (v << 2)) & 0x09249249
        code |= v << axis
    return np.argsort(code)  # (the same order for the same spheres: an image's seed holds)


def set_sphere_curves(params, centers: np.ndarray, radii: np.ndarray,
                      axis=SEGMENT_AXIS) -> None:
    """Make the loaded shape's segments the spheres ``centers (N, 3)``, ``radii (N,)``
    (``params``: the scene's ``mi.traverse``; the shape's id is ``spheres``), along the
    unit vector ``axis``."""
    offset = (0.5 * SEGMENT * radii)[:, None] * np.asarray(axis, np.float32)
    points = np.empty((len(radii), 2, 4), np.float32)
    points[:, 0, :3], points[:, 1, :3] = centers - offset, centers + offset
    points[:, :, 3] = radii[:, None]
    params["spheres.control_point_count"] = 2 * len(radii)
    params["spheres.control_points"] = type(params["spheres.control_points"])(points.ravel())
    params["spheres.segment_indices"] = type(params["spheres.segment_indices"])(
        np.arange(0, 2 * len(radii), 2, dtype=np.uint32))
    params.update()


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
