"""Shapes: the spheres (one ``ellipsoids`` shape, or one ``sphere`` per element) and the floor."""

from __future__ import annotations

import numpy as np

from .materials import ground_dict, material_dict


def ellipsoids_data(centers: np.ndarray, radii: np.ndarray) -> np.ndarray:
    """float32 ``(N, 10)`` rows for Mitsuba's ``ellipsoids``: center (3), scale (3, all the
    radius), quaternion (4, stored x y z w; identity 0 0 0 1)."""
    data = np.zeros((len(radii), 10), dtype=np.float32)
    data[:, 0:3] = centers
    data[:, 3:6] = radii[:, None]
    data[:, 9] = 1.0
    return data


def ellipsoids_dict(mi, centers, radii, bsdf) -> dict:
    """All spheres as one ``ellipsoids`` shape (``extent`` 1: its default 3 triples every radius)."""
    return {"type": "ellipsoids", "id": "spheres",
            # flat (N * 10): a (3, 10) tensor would be mistaken for a 3-vector by load_dict
            "data": mi.TensorXf(ellipsoids_data(centers, radii).ravel()),
            "extent": 1.0, "bsdf": bsdf}


def sphere_dicts(centers, radii, colors, material: str, emission=None) -> dict:
    """The reference path's scene: one Mitsuba ``sphere`` per element, each with its own
    material (``{"sphere_0": {...}, ...}``). This is the validation path, so a dict per
    sphere is what it is for."""
    shapes = {}
    for i, (c, r, rgb) in enumerate(zip(centers.tolist(), radii.tolist(), colors.tolist())):
        shape = {"type": "sphere", "center": c, "radius": r,
                 "bsdf": material_dict(material, {"type": "rgb", "value": rgb})}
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
            "to_world": mi.ScalarTransform4f().translate([float(center[0]), height, float(center[2])])
            @ mi.ScalarTransform4f().rotate([1, 0, 0], -90) @ mi.ScalarTransform4f().scale(size),
            "bsdf": ground_dict()}
