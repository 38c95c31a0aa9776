"""Lidar point clouds: ``.las`` and ``.laz`` (compressed), read with laspy (lazrs for LAZ)."""

from __future__ import annotations

import os
import re

import numpy as np

from ..core.colors import srgb_to_linear
from ..errors import InputError
from ..sources.pointcloud import Cloud
from .base import read_error
from .points import check_finite, float32_or_none


def read_las(path) -> Cloud:
    """Read a ``.las`` / ``.laz`` lidar file with laspy: scaled ``x y z``, colors from
    ``red green blue`` (16-bit sRGB, /65535 and decoded; files whose colors all fit in 0-255
    are taken as 8-bit), ``intensity`` and ``classification`` as properties. ``.laz`` needs a
    LAZ backend for laspy: lazrs, which holorender installs; without one, a one-line error
    says so.
    """
    name = os.fspath(path)
    try:
        import laspy  # only for lidar files
    except ImportError:
        raise InputError(f"{name}: reading LAS files needs the 'laspy' package "
                         "(pip install laspy)") from None
    try:
        las = laspy.read(name)
    except OSError as e:
        raise read_error(name, e) from None
    except Exception as e:  # laspy raises LaspyException, ValueError, ... for bad files
        message = str(e).splitlines()[0] if str(e) else type(e).__name__
        if re.search(r"laz|backend|decompress", message, re.IGNORECASE):
            raise InputError(f"{name}: reading compressed LAZ needs a LAZ backend for laspy: "
                             "pip install lazrs (or laspy[lazrs])") from None
        raise InputError(f"{name}: not a readable LAS file ({message})") from None
    if len(las.points) == 0:
        raise InputError(f"{name}: no points")
    points = np.column_stack([np.asarray(las.x, dtype=np.float64),
                              np.asarray(las.y, dtype=np.float64),
                              np.asarray(las.z, dtype=np.float64)])
    where = lambda i: InputError(f"{name}: point {i}: ")  # noqa: E731
    check_finite(points, where, "point")
    dims = set(las.point_format.dimension_names)
    colors = None
    if {"red", "green", "blue"} <= dims:
        rgb = np.column_stack([np.asarray(las[c], dtype=np.float64)
                               for c in ("red", "green", "blue")])
        scale = 255.0 if rgb.max() <= 255 else 65535.0
        colors = srgb_to_linear(rgb / scale)
    properties = {p: np.asarray(las[p], dtype=np.float64)
                  for p in ("intensity", "classification") if p in dims}
    return Cloud(points, float32_or_none(colors), properties=properties, source=name)
