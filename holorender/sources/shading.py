"""Per-sphere Phong shading (thesis section 3.3 and Appendix A), vectorized.

Every sphere gets one color, computed once from a shading normal (interpolated from the
primitive's vertex normals, or the direction from a solid primitive's centroid) with the
thesis' lighting model; the renderer then shows the spheres in those colors.

Direction convention
--------------------
The thesis gives the light direction as ``(0.1, 0.2, -1)`` and the view as ``(0, 0, -1)``
in OpenGL's eye frame, where the camera looks down ``-z``. ``(0, 0, -1)`` is therefore the
direction the camera *looks*, and read the same way ``(0.1, 0.2, -1)`` is the direction the
light *travels* (it shines into the scene, from behind the viewer's lower left). So
:class:`PhongParams` stores both as directions of travel, from the light / eye into the
scene, and the lighting model uses their opposites, the unit vectors from the surface
*towards* the light and *towards* the eye::

    l = -normalize(light)      v = -normalize(view)      h = normalize(l + v)

With the defaults a sphere whose normal faces the viewer, ``n = (0, 0, 1)``, gets
``n . l = 0.976``: it is lit, as in the thesis' Figure 8 (red ambient everywhere, yellow
diffuse where lit, a blue specular highlight where the normal faces ``h``). Reading
``(0.1, 0.2, -1)`` as pointing *towards* the light instead would light only the back of
every object, which the figure does not show. The directions are in world space; the
defaults suit holorender's default camera (azimuth 0: on the +z side, looking towards -z,
y up).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.config import DIRECTION, TERMS, Invalid, Number
from ..errors import InputError

__all__ = ["PhongParams", "phong_colors", "interpolate_normals", "lerp_normals",
           "radial_normals", "normalize"]


def normalize(v, fallback=None) -> np.ndarray:
    """Rows of ``v (M,3)`` scaled to unit length (float64). Zero-length rows become
    ``fallback`` (a ``(3,)`` direction, normalized) or stay zero when it is None."""
    v = np.asarray(v, dtype=np.float64)
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    ok = n > 0
    out = np.divide(v, n, out=np.zeros_like(v), where=ok)
    if fallback is not None:
        f = np.asarray(fallback, dtype=np.float64)
        f = f / np.linalg.norm(f)
        out = np.where(ok, out, f)
    return out


def _checked(check, value, name):
    try:
        return check(value)
    except Invalid as exc:
        raise InputError(f"phong: {name}: {exc}") from None


def _direction(x, name) -> np.ndarray:
    d = np.array(_checked(DIRECTION, x, name))
    d = d / np.linalg.norm(d)
    d.flags.writeable = False
    return d


def _coefficients(x, name) -> np.ndarray:
    c = np.array(_checked(TERMS, x, name))
    c.flags.writeable = False
    return c


@dataclass(frozen=True, eq=False)
class PhongParams:
    """The thesis' lighting model (Figure 8: ambient red, diffuse yellow, specular blue).

    Attributes:
        light:    direction the light travels, into the scene (normalized on creation).
        view:     direction the camera looks (normalized on creation).
        red, green, blue: ``(ka, kd, ks)`` of each color channel.
        exponent: the specular exponent ``e``.

    See the module docstring for the direction convention; :attr:`to_light`,
    :attr:`to_eye` and :attr:`halfway` are the vectors the model uses.
    """

    light: tuple = (0.1, 0.2, -1.0)
    view: tuple = (0.0, 0.0, -1.0)
    red: tuple = (1.0, 1.0, 1.0)
    green: tuple = (0.3, 0.9, 0.0)
    blue: tuple = (0.3, 0.0, 0.6)
    exponent: float = 6.0

    def __post_init__(self):
        object.__setattr__(self, "light", _direction(self.light, "light"))
        object.__setattr__(self, "view", _direction(self.view, "view"))
        for ch in ("red", "green", "blue"):
            object.__setattr__(self, ch, _coefficients(getattr(self, ch), ch))
        object.__setattr__(self, "exponent",
                           _checked(Number(at_least=0), self.exponent, "exponent"))

    @property
    def to_light(self) -> np.ndarray:
        """``l``: unit vector from the surface towards the light (``-light``)."""
        return -self.light

    @property
    def to_eye(self) -> np.ndarray:
        """``v``: unit vector from the surface towards the eye (``-view``)."""
        return -self.view

    @property
    def halfway(self) -> np.ndarray:
        """``h = normalize(l + v)``; if light and eye are exactly opposite, ``l``."""
        h = self.to_light + self.to_eye
        n = np.linalg.norm(h)
        return h / n if n > 1e-12 else self.to_light

    @property
    def coefficients(self) -> np.ndarray:
        """``(3 terms, 3 channels)``: rows ka, kd, ks; columns red, green, blue."""
        return np.stack([self.red, self.green, self.blue], axis=1)


def phong_colors(normals, params: PhongParams | None = None) -> np.ndarray:
    """Colors ``(M,3)`` float32 in [0, 1] for spheres with shading normals ``(M,3)``.

    Per channel ``I = ka + kd max(0, n.l) + ks max(0, n.h)^e``, clamped to [0, 1], with
    ``l``, ``v`` towards light and eye and the true halfway vector ``h = normalize(l + v)``.
    (The thesis' code computes all three components of ``h`` from the x components alone,
    a slip; this is the intended Blinn-Phong halfway vector.) As in the thesis the specular
    term is not gated by ``n.l > 0``. Normals are normalized here; a zero normal gets the
    ambient term only.
    """
    p = params if params is not None else PhongParams()
    n = np.asarray(normals, dtype=np.float64)
    if n.ndim != 2 or n.shape[1] != 3:
        raise InputError(f"phong: normals must have shape (M, 3), got {n.shape}")
    n = normalize(n)
    ndl = np.maximum(n @ p.to_light, 0.0)
    ndh = np.maximum(n @ p.halfway, 0.0)
    spec = np.where(ndh > 0, ndh ** p.exponent, 0.0)
    ka, kd, ks = p.coefficients
    color = ka + kd * ndl[:, None] + ks * spec[:, None]
    return np.clip(color, 0.0, 1.0).astype(np.float32)


def interpolate_normals(vertex_normals, bary) -> np.ndarray:
    """Normals ``(M,3)`` interpolated in triangles: ``vertex_normals (M,3 vertices,3)``
    weighted by barycentric ``bary (M,3)``, then normalized (zero where they cancel)."""
    vn = np.asarray(vertex_normals, dtype=np.float64)
    w = np.asarray(bary, dtype=np.float64)
    if vn.ndim != 3 or vn.shape[1:] != (3, 3) or w.shape != vn.shape[:2]:
        raise InputError(f"interpolate_normals: shapes {vn.shape} and {w.shape} do not fit "
                         f"(M,3,3) and (M,3)")
    return normalize(np.einsum("mv,mvc->mc", w, vn))


def lerp_normals(n0, n1, t) -> np.ndarray:
    """Normals ``(M,3)`` along lines: ``(1 - t) n0 + t n1``, normalized (zero where they
    cancel). ``n0``, ``n1`` ``(M,3)``, ``t (M,)``."""
    a, b = np.asarray(n0, dtype=np.float64), np.asarray(n1, dtype=np.float64)
    t = np.asarray(t, dtype=np.float64).reshape(-1, 1)
    if a.shape != b.shape or a.ndim != 2 or a.shape[1] != 3 or len(t) != len(a):
        raise InputError(f"lerp_normals: shapes {a.shape}, {b.shape}, {t.shape[:1]} "
                         f"do not fit (M,3), (M,3), (M,)")
    return normalize((1.0 - t) * a + t * b)


def radial_normals(centers, origins, fallback=(0.0, 0.0, 1.0)) -> np.ndarray:
    """Normals of solid primitives' spheres: the direction from the primitive's centroid
    ``origins`` (``(M,3)`` or ``(3,)``) to each sphere center ``(M,3)``, normalized. A
    sphere at the centroid itself (e.g. a small solid with one leaf) gets ``fallback``,
    by default facing the default viewer."""
    c = np.asarray(centers, dtype=np.float64)
    return normalize(c - np.asarray(origins, dtype=np.float64), fallback=fallback)
