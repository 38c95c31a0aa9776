"""``sphere_color``: a texture that gives each sphere of the fast path's one shape its own
color.

The spheres' shape holds no colors (Mitsuba's ``mesh_attribute`` texture rendered black on
the ``ellipsoids`` shape used before, and curves carry no attributes), so this texture
gathers the color array by ``si.prim_index`` -- the sphere's index -- itself. Any stock
BSDF can take it as its albedo::

    tex = mi.load_dict({"type": "sphere_color"})
    tex.set_colors(colors)            # float32 (N, 3), linear RGB in [0, 1]
    bsdf = mi.load_dict({"type": "diffuse", "reflectance": tex})

``surface_color`` does the same for an object's own triangles (``--as-mesh``), from their
mesh's vertex colors. The module is imported once the fast variant is selected (see
:mod:`.variant`).
"""

from __future__ import annotations

import drjit as dr
import mitsuba as mi
import numpy as np

from .shapes import VERTEX_COLOR_ATTRIBUTE, jit_array
from .variant import SURFACE_TEXTURE_PLUGIN, TEXTURE_PLUGIN, VALUE_TEXTURE_PLUGIN


class SphereColorTexture(mi.Texture):
    """Each sphere's color, gathered by ``si.prim_index`` (see the module docstring)."""

    def __init__(self, props):
        super().__init__(props)
        self.data = mi.Color3f(0.5)
        self.mean_value = 0.5

    def set_colors(self, colors: np.ndarray) -> None:
        """``colors``: float32 ``(N, 3)``, linear RGB, row i for sphere i."""
        colors = np.ascontiguousarray(colors, dtype=np.float32)
        self.data = mi.Color3f(*(jit_array(mi.Float, colors[:, c]) for c in range(3)))
        self.mean_value = float(colors.mean()) if len(colors) else 0.0

    def eval(self, si, active=True):
        return dr.gather(mi.Color3f, self.data, si.prim_index, active)

    def eval_3(self, si, active=True):
        return self.eval(si, active)

    def eval_1(self, si, active=True):
        return mi.luminance(self.eval(si, active))

    def mean(self):
        return self.mean_value

    def max(self):
        return 1.0

    def is_spatially_varying(self):
        return True

    def to_string(self):
        return f"{type(self).__name__}[{dr.width(self.data)} spheres]"


class SurfaceColorTexture(SphereColorTexture):
    """A surface's colors (``--as-mesh``): its mesh's ``vertex_color`` attribute,
    interpolated across each triangle. Mitsuba's ``mesh_attribute`` does the same but has no
    ``mean()``, which the glossy BSDFs ask of their albedo to weigh their lobes."""

    def eval(self, si, active=True):
        return mi.Color3f(si.shape.eval_attribute_3(VERTEX_COLOR_ATTRIBUTE, si, active))


class SphereValueTexture(SphereColorTexture):
    """Each sphere's own value of a material parameter (roughness, metallic,
    transmission), gathered by ``si.prim_index`` as the colors are: ``data`` a ``mi.Float``
    ``(N,)``, ``mean_value`` its mean."""

    def eval_1(self, si, active=True):
        return dr.gather(mi.Float, self.data, si.prim_index, active)

    def eval(self, si, active=True):
        return mi.Color3f(self.eval_1(si, active))


mi.register_texture(TEXTURE_PLUGIN, SphereColorTexture)
mi.register_texture(VALUE_TEXTURE_PLUGIN, SphereValueTexture)
mi.register_texture(SURFACE_TEXTURE_PLUGIN, SurfaceColorTexture)
