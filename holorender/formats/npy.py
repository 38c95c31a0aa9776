"""NumPy point clouds: ``.npy`` and ``.npz`` arrays, read without ever unpickling."""

from __future__ import annotations

import os
import zipfile

import numpy as np

from ..errors import InputError
from ..sources.pointcloud import Cloud
from .base import read_error
from .points import check_finite, float32_or_none, number_colors

_NPZ_KEYS = ("points", "pcd", "xyz")
_NPZ_COLOR_KEYS = ("colors", "rgb")


def read_numpy(path) -> list[Cloud]:
    """Read a ``.npy`` or ``.npz`` array as clouds, never unpickling (``allow_pickle=False``).

    Shapes: ``(N, 3)`` points, ``(N, 6)`` points and colors (floats in [0, 1] taken as linear;
    if any value is > 1, 0-255 sRGB, decoded), ``(B, N, 3)`` / ``(B, N, 6)`` a batch of B clouds.
    In a ``.npz`` the points are the array named ``points``, ``pcd`` or ``xyz`` (the first of
    these it has), else its first array; an array named ``colors`` or ``rgb`` of the same
    ``(..., 3)`` shape next to them gives the colors.
    """
    name = os.fspath(path)
    try:
        with open(name, "rb") as f:
            magic = f.read(6)
    except OSError as e:
        raise read_error(name, e) from None
    if not (magic == b"\x93NUMPY" or magic.startswith(b"PK")):
        raise InputError(f"{name}: not a NumPy .npy or .npz file (no NumPy or zip signature)")
    try:
        loaded = np.load(name, allow_pickle=False)
        if isinstance(loaded, np.lib.npyio.NpzFile):
            with loaded:
                if not loaded.files:
                    raise InputError(f"{name}: the .npz file holds no arrays")
                key = next((k for k in _NPZ_KEYS if k in loaded.files), loaded.files[0])
                array = loaded[key]
                ckey = next((k for k in _NPZ_COLOR_KEYS if k in loaded.files and k != key), None)
                extra = loaded[ckey] if ckey is not None else None
        else:
            array, extra = loaded, None
    except OSError as e:
        if isinstance(e, (FileNotFoundError, IsADirectoryError, PermissionError)):
            raise read_error(name, e) from None
        raise InputError(f"{name}: not a NumPy array file ({e})") from None
    except (ValueError, zipfile.BadZipFile, EOFError) as e:
        if "pickle" in str(e).lower():
            raise InputError(f"{name}: the file holds pickled Python objects, which holorender "
                             "refuses to unpickle (unpickling runs arbitrary code); save a "
                             "numeric array instead") from None
        raise InputError(f"{name}: not a NumPy array file ({str(e).splitlines()[0]})") from None
    array = _numeric(name, array)
    if extra is not None:
        extra = _numeric(name, extra)
        if extra.shape != array.shape or array.shape[-1:] != (3,):
            extra = None
        else:
            array = np.concatenate([array, extra], axis=-1)
    if array.ndim not in (2, 3) or array.shape[-1] not in (3, 6) or array.shape[-2] == 0:
        raise InputError(f"{name}: expected an array of shape (N, 3), (N, 6), (B, N, 3) or "
                         f"(B, N, 6), got {array.shape}")
    batch = array.ndim == 3
    array = array.astype(np.float64, copy=False)
    if not batch:
        array = array[None]
    colors = None
    if array.shape[-1] == 6:
        row = lambda i: InputError(f"{name}: row {_row(i, array.shape[1], batch)}: ")  # noqa: E731
        colors = number_colors(array[..., 3:6], row)
    clouds = []
    for b in range(len(array)):
        points = np.ascontiguousarray(array[b, :, :3])
        source = f"{name}[{b}]" if batch else name
        check_finite(points, lambda i, s=source: InputError(f"{s}: row {i}: "), "point")
        clouds.append(Cloud(points, None if colors is None else float32_or_none(colors[b]),
                            source=source))
    return clouds


def _numeric(name, array) -> np.ndarray:
    if not (np.issubdtype(array.dtype, np.integer) or np.issubdtype(array.dtype, np.floating)
            or array.dtype == np.bool_):
        raise InputError(f"{name}: expected a numeric array, got dtype {array.dtype}")
    return array


def _row(i, n, batch):
    return f"{i // n}, {i % n}" if batch else f"{i}"
