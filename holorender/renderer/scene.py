"""SphereSet + RenderSettings -> a loaded Mitsuba scene, for either backend.

The fast path puts every sphere into one ``linearcurve`` shape (one tiny round segment per
sphere, see :mod:`.shapes`) colored by the ``sphere_color`` texture and renders it with
``holorender_path``; the reference path gives each sphere its own ``sphere`` shape and
renders with Mitsuba's stock ``path``.
Everything else -- camera, lights, floor, film -- is the same dict for both; what the look
(:data:`~holorender.core.config.LOOKS`) changes is read from its preset.

The :class:`BuiltScene` can then be posed without building it again (a turntable's frames):
:meth:`BuiltScene.aim_camera` moves the sensor (and scales an orthographic view, focuses a
lens, turns a headlight with it), :meth:`BuiltScene.move_spheres` the spheres.
"""

from __future__ import annotations

import dataclasses
import functools
import time
from dataclasses import dataclass

import drjit as dr
import mitsuba as mi
import numpy as np

from ..errors import InputError
from ..core.spheres import MATERIAL_DEFAULTS, MATERIAL_PRESETS, PRINCIPLED, SphereSet, \
    enclosing_sphere, surface_bounds
from .camera import CameraView, box_framed, box_framing, camera_pose, camera_up, \
    framing_height, rotate_y, sensor_dict, view_basis, view_direction
from .lights import headlight_direction, headlight_to_world, lighting_dicts, sun_direction
from .materials import material_dict, paper_ground_dict, sphere_bsdf_dict
from .shapes import SEGMENT_AXIS, VERTEX_COLOR, ground_plane_dict, held_radii, held_values, \
    set_sphere_curves, spatial_order, sphere_curves_dict, sphere_dicts, sphere_points, \
    sphere_transform, surface_mesh, turned_points
from .variant import INTEGRATOR_PLUGIN, SURFACE_TEXTURE_PLUGIN, TEXTURE_PLUGIN, \
    VALUE_TEXTURE_PLUGIN

# z-up data turned into holorender's y-up frame: (x, y, z) -> (x, z, -y), a proper rotation
Z_UP_TO_Y_UP = np.array([[1, 0, 0], [0, 0, 1], [0, -1, 0]], dtype=np.float64)


def to_y_up(points: np.ndarray, up: str) -> np.ndarray:
    """Points ``(..., 3)`` in the y-up frame the renderer uses."""
    return points if up == "y" else points @ Z_UP_TO_Y_UP.T


def from_y_up(points: np.ndarray, up: str) -> np.ndarray:
    """Points or directions ``(..., 3)`` of the renderer's y-up frame in the data's axes (the
    inverse of :func:`to_y_up`)."""
    return points if up == "y" else points @ Z_UP_TO_Y_UP


def scene_unit(radii: np.ndarray) -> float:
    """The length that becomes 1 in the Mitsuba scene: the median radius.

    In units of the median radius the numbers of a hit (the float32 ray-sphere solutions of
    Embree and of the integrator's re-solve) stay near 1 whatever the data's units, so small
    spheres seen from afar keep their size. (Mitsuba's ``ellipsoids`` shape, used before,
    solved its quadratic exactly only for radius 1: a sphere of radius 0.01 seen from 5
    units drew ten times too large.)
    """
    lo, hi = radii.min(), radii.max()
    return float(lo) if lo == hi else float(np.median(radii))  # (one radius: no partition)


def segment_axis(view, forward) -> tuple:
    """The direction of the fast path's sphere segments for a camera looking along
    ``forward``: x (:data:`~.shapes.SEGMENT_AXIS`), or for an orthographic view, whose
    rays are all parallel, the camera's up vector, which lies across them."""
    if view.projection != "orthographic":
        return SEGMENT_AXIS
    return tuple(float(v) for v in camera_up(forward))


def _unit(vector) -> np.ndarray:
    return vector / np.linalg.norm(vector)


def _to_scene(point, up: str, unit: float):
    """A point given in the data's axes and units, in the scene's (y up, ``unit`` long)."""
    return None if point is None else tuple(to_y_up(np.asarray(point, float), up) / unit)


@dataclass
class BuiltScene:
    """A loaded scene and what the film needs to know about it."""
    scene: "mi.Scene"
    backend: str
    has_alpha: bool            # the film carries an alpha channel
    background: object         # "environment", "transparent" or an RGB triple to composite
    shadow_catcher: bool       # the floor is a shadow catcher (with AOVs of its own)
    unit: float                # one scene unit in the data's units (see scene_unit)
    # the scene's own frame (y up, in units): what the camera framed
    frame_center: np.ndarray   # (3,) the center the camera was framed on
    frame_radius: float        # the radius it was framed to fit
    view: object               # the settings with the camera's lengths in units
    surface: bool = False      # the object's triangles are rendered, not its spheres
    view_height: float | None = None  # an orthographic view's height (units), as framed
    segment_axis: tuple = SEGMENT_AXIS  # the fast path's sphere segments lie along this
    albedo: object = None      # the fast path's sphere_color texture (see recolor)
    # the fast path's shape holds sphere order[k] k-th (uint32, see shapes.spatial_order);
    # its points (Dr.Jit, see shapes.sphere_points) are the spheres' one copy. centers,
    # radii and the arguments of move_spheres and recolor are in the caller's order
    order: np.ndarray | None = None
    # where the camera is now: origin, target (scene frame and units), an orthographic
    # view's height (units) or None
    pose: tuple | None = None
    points: object = None
    # the reference path's spheres: centers float32 (N, 3), radii float32 (N,)
    reference_spheres: tuple | None = None
    # what the build's stages took: {stage: (wall seconds, CPU seconds of every thread)}
    stages: dict = dataclasses.field(default_factory=dict)

    @property
    def centers(self) -> np.ndarray:
        """The spheres' centers, float32 ``(N, 3)``, in the scene's frame and units, in the
        caller's order (the fast path's read back from its shape: a copy)."""
        return self._callers(slice(0, 3), 0)

    @property
    def radii(self) -> np.ndarray:
        """The spheres' radii, float32 ``(N,)``, in the scene's units, in the caller's order."""
        return self._callers(3, 1)

    def _callers(self, columns, reference: int) -> np.ndarray:
        if self.points is None:
            return self.reference_spheres[reference]
        held = self.points.numpy().reshape(-1, 8)[:, columns]
        values = np.empty_like(held)
        values[self.order] = held
        return values

    def held(self, values: np.ndarray) -> np.ndarray:
        """Per-sphere ``values`` ``(N, ...)`` in the order the scene's shape holds them."""
        return values if self.order is None else np.take(values, self.order, 0)

    def sensor(self, origin, target, view_height: float | None = None,
               focus: float | None = None, film: dict | None = None,
               sampler: dict | None = None) -> dict:
        """The sensor dict (with ``film`` and ``sampler``) of a camera at ``origin`` looking
        at ``target`` (scene frame and units); ``view_height`` (orthographic) and ``focus``
        (a lens) default to the settings' (``auto``: :meth:`auto_focus`)."""
        view = self.view
        if view.aperture > 0 and focus is None:
            focus = view.focus if view.focus != "auto" else self.auto_focus(origin, target)
        return sensor_dict(mi, origin, target, view, film or {}, sampler or {},
                           self.frame_radius, view_height or self.view_height, focus)

    def aim_camera(self, origin, target, view_height: float | None = None,
                   focus: float | None = None) -> None:
        """Put the camera at ``origin`` looking at ``target`` (scene frame and units), an
        orthographic one ``view_height`` high, a lens focused at ``focus`` (defaults: see
        :meth:`sensor`); a headlight turns with it (the other lights stay)."""
        params = self.params
        sensor = self.sensor(origin, target, view_height, focus)
        axis = segment_axis(self.view, np.asarray(target, float) - np.asarray(origin, float))
        if self.points is not None and axis != self.segment_axis:
            self._set_points(turned_points(self.points, axis))
            self.segment_axis = axis
        params["camera.to_world"] = sensor["to_world"]
        towards = np.asarray(origin, float) - np.asarray(target, float)
        if "headlight.to_world" in params and not np.allclose(
                _unit(towards), _unit(self.pose[0] - self.pose[1])):
            params["headlight.to_world"] = headlight_to_world(mi, towards)
            if getattr(self.scene.integrator(), "sun", None) is not None:  # its glints
                self.scene.integrator().set_sun(headlight_direction(towards))
        self.pose = (np.asarray(origin, float), np.asarray(target, float),
                     view_height or self.view_height)
        if "focus_distance" in sensor:  # (opaque: a new focus compiles nothing new)
            params["camera.focus_distance"] = dr.opaque(type(params["camera.focus_distance"]),
                                                        sensor["focus_distance"])
        params.update()

    def camera_view(self, turn: float = 0.0) -> CameraView:
        """The camera as it is posed now, in the data's axes and units (for overlays);
        ``turn``: degrees the spheres are turned about the vertical (a spinning turntable's
        frame), which the data's axes turn with."""
        origin, target, view_height = self.pose
        right, up, forward = from_y_up(rotate_y(view_basis(origin, target), turn),
                                       self.view.up)
        return CameraView(tuple(map(float, right)), tuple(map(float, up)),
                          tuple(map(float, forward)),
                          None if view_height is None else float(view_height * self.unit))

    def hit_distance(self, origin, direction) -> float | None:
        """How far the ray from ``origin`` along the unit ``direction`` (scene frame and
        units) goes to the first surface it meets (a sphere solved exactly), or None where
        it meets none."""
        if self.backend == "fast":  # (opaque: the next ray compiles nothing new)
            ray = mi.Ray3f(*(type_(*(dr.opaque(mi.Float, float(v)) for v in vector))
                             for type_, vector in ((mi.Point3f, origin),
                                                   (mi.Vector3f, direction))))
            # the shape's own hits are only near the spheres: the integrator solves them
            si = self.scene.integrator().intersect(self.scene, ray, mi.Vector4i(-1),
                                                   mi.Bool(True))[0]
        else:
            si = self.scene.ray_intersect(mi.Ray3f(list(map(float, origin)),
                                                   list(map(float, direction))))
        t = float(np.asarray(dr.select(si.is_valid(), si.t, np.inf)).ravel()[0])
        return t if np.isfinite(t) else None

    def auto_focus(self, origin, target) -> float:
        """The focus ``auto`` means: the distance to the surface at the image centre, or
        where that ray meets nothing, to the framed center (along the view's axis)."""
        forward = np.asarray(target, float) - np.asarray(origin, float)
        forward /= np.linalg.norm(forward)
        t = self.hit_distance(origin, forward)
        if t is None:
            t = float(np.dot(self.frame_center - np.asarray(origin, float), forward))
        return max(t, 1e-3 * self.frame_radius)  # a center behind the camera: just ahead

    @functools.cached_property
    def params(self):
        """The scene's parameters (``mi.traverse``), found once."""
        return mi.traverse(self.scene)

    def move_spheres(self, centers: np.ndarray, unit: float = 1.0, up: str = "y") -> None:
        """Move the spheres to ``centers`` ``(N, 3)``, radii kept: in the scene's frame and
        units, or given in the data's axes ``up`` and ``unit`` long (as build_scene takes
        them: ``unit=self.unit, up=settings.up`` gives the very points a new build would)."""
        if self.surface:
            raise InputError("--spin turns the spheres, and --as-mesh renders the mesh in "
                             "their place: orbit the camera instead")
        if self.points is not None:
            self._set_points(sphere_points(centers, held_radii(self.points), self.order,
                                           unit, up, self.segment_axis))
        else:  # the reference path: one sphere shape each
            centers = (to_y_up(np.asarray(centers, np.float64), up) / unit).astype(np.float32)
            params = self.params
            for i, (c, r) in enumerate(zip(centers.tolist(), self.radii.tolist())):
                params[f"sphere_{i}.to_world"] = sphere_transform(mi, c, r)
            params.update()
            self.reference_spheres = (centers, self.reference_spheres[1])

    def _set_points(self, points) -> None:
        """Make ``points`` (see :func:`~.shapes.sphere_points`) the shape's and the
        integrator's spheres."""
        set_sphere_curves(self.params, points)
        self.scene.integrator().points = points
        self.points = points

    def recolor(self, colors: np.ndarray) -> None:
        """New colors ``(N, 3)`` (linear RGB) for the spheres, on the fast path (a film's
        next frame, colored by a property): the color texture and the albedo AOV's. The
        glossy BSDFs keep the lobe weights they took from the first colors' mean (only their
        sampling, not the image's expectation, depends on it)."""
        if self.albedo is None:
            raise InputError("recolor: only the fast path's spheres can be recolored")
        self.albedo.data = self.scene.integrator().colors = held_values(mi.Color3f, colors,
                                                                        self.order)


def _value_texture(values: np.ndarray, order: np.ndarray):
    """A texture of per-sphere ``values`` ``(N,)`` (the caller's order), held in ``order``."""
    texture = mi.load_dict({"type": VALUE_TEXTURE_PLUGIN})
    texture.data = held_values(mi.Float, values, order)
    texture.mean_value = float(values.mean(dtype=np.float64))
    return texture


def _sphere_bsdfs(spheres: SphereSet, preset: str, look, albedo, order: np.ndarray):
    """The fast path's BSDFs of the spheres: one for each preset they use (their
    ``material`` indices into MATERIAL_PRESETS, else ``preset`` or principled, see
    :meth:`~holorender.core.spheres.SphereSet.presets`), the look's replacement of it, the
    spheres' own parameters as per-sphere textures (their opacities are the integrator's).
    Returns ``(bsdfs, slots)``: the loaded BSDFs and each sphere's index into them, uint32
    ``(N,)`` in ``order`` (None where there is one BSDF)."""
    presets = spheres.presets(preset) if spheres.material is not None else None
    if presets is None:  # one preset for all: no array of N to count
        own = any(getattr(spheres, name) is not None for name in MATERIAL_DEFAULTS)
        used = np.array([PRINCIPLED if own else MATERIAL_PRESETS.index(preset)])
    else:
        used = np.flatnonzero(np.bincount(presets, minlength=len(MATERIAL_PRESETS)))
    parameters = ([_value_texture(spheres.parameter(name), order) for name in MATERIAL_DEFAULTS]
                  if PRINCIPLED in used else None)
    bsdfs = [mi.load_dict(sphere_bsdf_dict(look.material(MATERIAL_PRESETS[k]), albedo,
                                           parameters))
             for k in used]
    slots = None
    if len(used) > 1:
        slot = np.zeros(len(MATERIAL_PRESETS), np.uint32)
        slot[used] = np.arange(len(used))
        slots = np.take(slot, np.take(presets, order))
    return bsdfs, slots


def _surface_bsdf(bsdf: dict) -> dict:
    """A surface's BSDF, the same on both sides (meshes in the wild mix their faces'
    windings, and a one-sided BSDF renders a face seen from behind black); glass has two
    sides of its own."""
    return bsdf if bsdf["type"] == "dielectric" else {"type": "twosided", "bsdf": bsdf}


def _surface_albedo(surface, backend: str, material: str):
    """The texture of a surface's colors: the fast path's ``surface_color``; on the
    reference path Mitsuba's ``mesh_attribute``, which the glossy materials cannot take."""
    if backend == "fast":
        albedo = mi.load_dict({"type": SURFACE_TEXTURE_PLUGIN})
        albedo.set_colors(surface.colors)
        return albedo
    if material in ("plastic", "paper"):
        raise InputError(f"--as-mesh with the {material} material needs the fast path "
                         "(Mitsuba's mesh_attribute texture has no mean for its coat)")
    return VERTEX_COLOR


class Stages(dict):
    """``{stage: (wall seconds, CPU seconds)}`` of steps done one after another: each
    :meth:`done` closes the stage begun where the last one ended."""

    def __init__(self):
        super().__init__()
        self._start = time.perf_counter(), time.process_time()

    def done(self, name: str) -> None:
        dr.sync_thread()  # (Dr.Jit runs its kernels in threads of its own: a stage waits)
        now = time.perf_counter(), time.process_time()
        before = self.get(name, (0.0, 0.0))
        self[name] = tuple(b + n - s for b, n, s in zip(before, now, self._start))
        self._start = now


def build_scene(spheres: SphereSet, settings, backend: str, pass_spp: int,
                surface=None) -> BuiltScene:
    """Load the Mitsuba scene for ``spheres`` under ``settings`` on a resolved ``backend``.

    ``surface`` (a :class:`~holorender.sources.objects.Surface`, in the data's units and axes):
    render these triangles in place of the spheres, under the camera, lights and floor the
    spheres would have (``--as-mesh``). The variant (``llvm_ad_rgb`` or ``scalar_rgb``) must
    already be selected.
    """
    stages = Stages()
    look = settings.look_preset
    unit = scene_unit(spheres.radii)
    fast_spheres = backend == "fast" and surface is None
    order = points = reference = None
    if fast_spheres:  # the spheres' one copy: the shape's points, in space order
        order = spatial_order(spheres.centers, *spheres.bounds)
        stages.done("space order")
        points = sphere_points(spheres.centers, spheres.radii, order, unit, settings.up)
        stages.done("points")
        held = points.numpy().reshape(-1, 8)
        centers, radii = held[:, :3], held[:, 3]
    else:
        centers = (to_y_up(spheres.centers.astype(np.float64), settings.up)
                   / unit).astype(np.float32)
        radii = spheres.radii / np.float32(unit)
        reference = (centers, radii)
    view = dataclasses.replace(
        settings,
        look_from=_to_scene(settings.look_from, settings.up, unit),
        look_at=_to_scene(settings.look_at, settings.up, unit),
        distance=None if settings.distance is None else settings.distance / unit,
        view_height=None if settings.view_height is None else settings.view_height / unit,
        aperture=settings.aperture / unit,
        focus=settings.focus if settings.focus == "auto" else settings.focus / unit)
    lo, hi = surface_bounds(centers, radii)
    center, radius = enclosing_sphere(centers, radii, lo, hi)
    stages.done("framing")
    if settings.frame_to is not None:  # one camera for many sphere sets (a batch, a grid)
        center = np.asarray(_to_scene(settings.frame_to[:3], settings.up, unit), np.float64)
        radius = float(settings.frame_to[3]) / unit
    elif (key := box_framed(view)) is not None:
        # the box seen from the camera's side, in place of the sphere (see box_framing)
        target = center if view.look_at is None else np.asarray(view.look_at)
        view = dataclasses.replace(view, **{key: box_framing(
            lo, hi, radius, target, view_direction(view), view)})
    origin, target = camera_pose(center, radius, view)
    view_height = None if settings.projection != "orthographic" else \
        view.view_height or framing_height(radius, settings.width, settings.height)

    # A floor that is a shadow catcher (the paper look, fast path) shows only its shadow,
    # over the look's backdrop, a color or nothing. The reference path has no catcher: its
    # paper figure has a white floor in front of the backdrop, clipping to white where no
    # shadow darkens it.
    # A camera below the floor would see only its underside: no floor then, unless asked
    floor = settings.ground if settings.ground is not None or origin[1] > lo[1] else False
    catcher = look.shadow_catcher and backend == "fast" and floor is not False
    background = settings.background
    if background == "environment" and look.backdrop is not None:
        background = look.backdrop
    has_alpha = background != "environment"  # the film has alpha unless the sky is seen
    film = {"type": "hdrfilm", "width": settings.width, "height": settings.height,
            "pixel_format": "rgba" if has_alpha else "rgb", "component_format": "float32",
            "rfilter": {"type": "box"}}
    # (the fast path brings its own sampler, see .sampler; Mitsuba's is never drawn from)
    # (Mitsuba has no Owen-scrambled Sobol': sobol is its multijitter there; its ldsampler
    # would round a pass's samples down to a square power of two)
    sampler = {"type": ({"sobol": "multijitter"}.get(settings.sampler, settings.sampler)
                        if backend == "reference" else "independent"),
               "sample_count": pass_spp}
    posed = BuiltScene(None, backend, has_alpha, background, catcher, unit, center, radius,
                       view, surface is not None, view_height, order=order,
                       pose=(origin, target, view_height), reference_spheres=reference)
    axis = segment_axis(view, target - origin)
    if fast_spheres and axis != posed.segment_axis:
        points = turned_points(points, axis)
    posed.segment_axis = axis
    # (an auto focus traces a ray of the loaded scene: focused below, once it is loaded)
    focus = float(np.linalg.norm(target - origin)) if view.focus == "auto" else None
    scene = {"type": "scene", "camera": posed.sensor(origin, target, focus=focus, film=film,
                                                     sampler=sampler)}
    if look.lit:
        scene.update(lighting_dicts(mi, look.lighting or settings.lighting, center, radius,
                                    settings.azimuth, origin - target))
    ground = floor
    if ground is None:
        ground = look.ground and background != "transparent"
    if ground or catcher:
        scene["ground"] = ground_plane_dict(mi, float(lo[1]), center, radius)
        if look.shadow_catcher:  # white, so that it fades into the white sky
            scene["ground"]["bsdf"] = paper_ground_dict()

    material = look.material(settings.material)
    emission = spheres.colors if look.emits else spheres.emission
    # Hide the environment behind a background; glowing spheres keep it (Mitsuba's path
    # would hide them too)
    hide = background != "environment" and emission is None
    scene["integrator"] = ({"type": INTEGRATOR_PLUGIN, "max_depth": settings.max_depth,
                            "hide_emitters": hide, "clamp": settings.clamp,
                            "sampler": settings.sampler}
                           if backend == "fast" else
                           # (volpath: light passes spheres with an opacity, as it does
                           # on the fast path; path would take them for opaque in shadow
                           # rays)
                           {"type": "path" if spheres.opacity is None else "volpath",
                            "max_depth": settings.max_depth, "hide_emitters": hide})
    sphere_albedo = None
    if surface is not None:  # the object's own triangles in place of its spheres
        scene["surface"] = surface_mesh(
            mi, to_y_up(surface.vertices, settings.up) / unit, surface.triangles,
            to_y_up(surface.normals, settings.up), surface.colors,
            _surface_bsdf(material_dict(material, _surface_albedo(surface, backend, material))),
            emits=look.emits)
        loaded = mi.load_dict(scene)
        if backend == "fast":
            loaded.integrator().set_surface(
                next(s for s in loaded.shapes() if s.id() == "surface"))
    elif backend == "fast":
        albedo = sphere_albedo = mi.load_dict({"type": TEXTURE_PLUGIN})
        # (the glossy BSDFs weigh their lobes by the albedo's mean as they load; its data
        # comes after the shape's update, which needs the memory more)
        albedo.mean_value = float(spheres.colors.mean(dtype=np.float64))
        bsdfs, slots = _sphere_bsdfs(spheres, settings.material, look, albedo, order)
        with sphere_curves_dict(bsdfs[0]) as curves:
            loaded = mi.load_dict({**scene, "spheres": curves})
        stages.done("scene")
        set_sphere_curves(mi.traverse(loaded), points)
        stages.done("Mitsuba's update")
        albedo.data = held_values(mi.Color3f, spheres.colors, order)
        shape = next(s for s in loaded.shapes() if s.id() == "spheres")
        loaded.integrator().set_spheres(
            shape, points, albedo.data,
            None if emission is None else posed.held(emission),
            bsdfs if len(bsdfs) > 1 else None, slots,
            None if spheres.opacity is None else posed.held(spheres.opacity),
            lights=not look.emits)
        posed.points = points
        if look.lit:
            loaded.integrator().set_sun(sun_direction(look.lighting or settings.lighting,
                                                      settings.azimuth, origin - target))
    else:
        scene.update(sphere_dicts(centers, radii, spheres, look, settings.material,
                                  emission))
        loaded = mi.load_dict(scene)
    if backend == "fast" and catcher:
        loaded.integrator().set_shadow_catcher(
            next(s for s in loaded.shapes() if s.id() == "ground"))
    posed.scene, posed.albedo = loaded, sphere_albedo
    stages.done("integrator" if fast_spheres else "scene")
    posed.stages = stages
    if view.aperture > 0 and view.focus == "auto":
        posed.aim_camera(origin, target)
    return posed
