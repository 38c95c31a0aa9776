"""Sphere material presets, each taking a sphere's color as its albedo.

``albedo`` is a Mitsuba texture (the per-sphere ``sphere_color`` on the fast path) or an
``{"type": "rgb", ...}`` dict (one sphere of the reference path).
"""

from __future__ import annotations

GROUND_ALBEDO = 0.5
# the paper look: a white floor that blends into its white sky, spheres with a soft sheen
PAPER_GROUND_ALBEDO = 1.0
PAPER_ALPHA = 0.25           # GGX roughness of the paper material's coat: a broad highlight
PAPER_SPECULAR = 1.0         # the coat's weight (a plastic's, but twice as rough: a sheen)


def material_dict(preset: str, albedo) -> dict:
    """A BSDF dict for ``preset``: matte, plastic, metal, glass, paper (the paper look's
    slightly glossy plastic), or ``black`` (emit only)."""
    if preset == "matte":
        return {"type": "diffuse", "reflectance": albedo}
    if preset == "plastic":
        return {"type": "roughplastic", "distribution": "ggx", "alpha": 0.12,
                "int_ior": 1.5, "diffuse_reflectance": albedo}
    if preset == "paper":
        return {"type": "roughplastic", "distribution": "ggx", "alpha": PAPER_ALPHA,
                "int_ior": 1.5, "diffuse_reflectance": albedo,
                "specular_reflectance": {"type": "rgb", "value": PAPER_SPECULAR}}
    if preset == "metal":
        return {"type": "roughconductor", "material": "none", "distribution": "ggx",
                "alpha": 0.15, "specular_reflectance": albedo}
    if preset == "glass":
        return {"type": "dielectric", "int_ior": 1.5, "ext_ior": 1.0,
                "specular_transmittance": albedo}
    if preset == "black":
        return {"type": "diffuse", "reflectance": {"type": "rgb", "value": 0.0}}
    raise ValueError(f"unknown material preset {preset!r}")


def principled_dict(albedo, roughness, metallic, transmission) -> dict:
    """The spheres' own materials (``SphereSet.roughness`` ...): Mitsuba's ``principled``
    with the color as its base color and the three parameters as textures (the fast
    path's per-sphere ones) or numbers (one sphere of the reference path)."""
    return {"type": "principled", "base_color": albedo, "roughness": roughness,
            "metallic": metallic, "spec_trans": transmission, "eta": 1.5}


def sphere_bsdf_dict(preset: str, albedo, parameters=None, opacity=None) -> dict:
    """The BSDF of one sphere of the reference path, or of all spheres of a ``preset`` on
    the fast path: :func:`material_dict`'s, or ``principled`` with ``parameters``
    (roughness, metallic, transmission), seen through ``opacity`` when it is not None."""
    bsdf = (principled_dict(albedo, *parameters) if preset == "principled"
            else material_dict(preset, albedo))
    return bsdf if opacity is None else masked_dict(bsdf, opacity)


def masked_dict(bsdf: dict, opacity: float) -> dict:
    """``bsdf`` on a reference-path sphere of ``opacity``: Mitsuba's ``mask`` on its near
    side, which passes ``1 - opacity`` of the rays untouched, and its far side letting every
    ray out (``null``), so that a ray passes the sphere or not, once -- what the fast path's
    spheres do (they have no far side to see). Under ``volpath`` shadow rays pass too."""
    # (nested BSDFs load in the order of their names)
    return {"type": "twosided", "allow_transmission": True,
            "a_near": {"type": "mask", "opacity": opacity, "bsdf": bsdf},
            "b_far": {"type": "null"}}


def ground_dict() -> dict:
    return {"type": "diffuse", "reflectance": {"type": "rgb", "value": GROUND_ALBEDO}}


def paper_ground_dict() -> dict:
    """The paper look's floor: white matte, as bright as the sky where nothing shades it."""
    return {"type": "diffuse", "reflectance": {"type": "rgb", "value": PAPER_GROUND_ALBEDO}}
