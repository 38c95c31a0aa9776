"""``holorender_path``: a unidirectional path tracer for scenes whose spheres sit in one
shape (Embree's round linear curves, one short segment per sphere: see :mod:`.shapes`).

.. pluginparameters::

 * - max_depth
   - |int|
   - Longest path depth (1: only directly visible emitters, 2: direct lighting, ...).
     (Default: 8)
 * - rr_depth
   - |int|
   - Depth from which Russian roulette may end a path. (Default: 5)
 * - hide_emitters
   - |bool|
   - Hide the environment where camera rays miss (alpha 0 there). (Default: false)
 * - clamp
   - |float|
   - Upper bound on the largest channel of each indirect contribution (light reaching a
     path after its first bounce), as Cycles' "clamp indirect": removes fireflies, biased.
     0: no clamping. (holorender's setting defaults to 10, see
     :data:`holorender.core.config.CLAMP_DEFAULT`; here: 0)

It does what Mitsuba's ``path`` does -- emitter sampling and BSDF sampling combined by
multiple importance sampling (power heuristic; BSDF-sampled hits on area emitters and on
the environment weighted too), Russian roulette, a maximum depth -- and makes the
spheres' shape a set of spheres:

* the shape's hit is on a capsule around the sphere (its segment is 1e-3 r long) and in
  float32, so sphere hits are solved again, exactly, from the centers and radii (the first
  control point of each segment, :func:`~.shapes.sphere_of`), with the sphere's normal,
  ``Frame3f(n)`` and a fresh ``wi``;
* the shape reports no hit from inside, so a ray that refracted into a glass sphere would
  never find its way out: the integrator keeps the (up to four, overlapping) spheres a path
  is inside and intersects their far sides itself; the nearest of those and the next scene
  hit wins. Every sphere surface is then an air/glass interface, as on the reference path;
* the shape cannot be sampled as an area light: self-luminous spheres add their emission
  when a path hits them, with weight one (the holodeck look), or, where glowing spheres
  are the scene's only light, the integrator samples them itself -- a sphere chosen by
  its power, a direction in the cone it fills -- and weighs both by MIS. (Under a lamp
  too they are left to BSDF samples: sampling both cost 18-26 % more time per sample at
  1M spheres, 2 % of them glowing under sunsky, for the lamp's shadow rays it halves);
* a sun (:meth:`set_sun`: the ``sun`` and ``sunsky`` presets) mirrored in a glossy sphere
  lights a floor as a small, bright spot that a BSDF sample from the floor finds only by
  chance -- the fireflies on sunlit sand. Off the spheres, a share of the vertices also
  sample that light (:meth:`sample_glint`: a sphere, a point near its mirror image of the
  sun, a shadow ray from there), weighed by MIS against the BSDF samples that reach the
  same point;
* at a path's first bounce it may send several shadow rays and go on in several branches,
  or by a roulette in none, each weighed so that the image's expectation holds: per-pixel
  factors that :mod:`.splitting` learns from a pilot pass (EARS at the first vertex; the
  ``splitting`` setting, off by default: on the sun-lit benchmark scene no factor pays);
* spheres may have materials of their own: a table of BSDFs and each sphere's entry
  (:meth:`set_spheres`), picked by ``prim_index`` at each hit; a sphere's opacity lets the
  rest of the rays that meet it pass, untouched: chosen at random where a path meets it
  (such a ray neither bounces, nor enters the sphere, nor counts for alpha), as a factor
  ``1 - opacity`` on shadow rays.

A floor may be made a **shadow catcher** (:meth:`set_shadow_catcher`; the paper look over a
transparent or colored background): camera rays that hit it return no radiance and alpha
0, and write the light that reaches the floor past the spheres into two more AOVs;
:func:`~holorender.renderer.passes.catcher_alpha` turns their pixel means into the shadow's
opacity. Paths that bounce
off the floor still see it as a floor.

It also writes the AOVs of :mod:`.aovs` from the camera ray's first hit: ``albedo`` (RGB),
``nn`` (world-space shading normal) and ``dd`` (distance to the hit; 0 where the ray misses).

The sphere data comes from :meth:`~HolorenderPathIntegrator.set_spheres` after loading::

    integrator = mi.load_dict({"type": "holorender_path", "max_depth": 8, "clamp": 10})
    points = sphere_points(centers, radii, order, unit)   # the shape's data, see .shapes
    set_sphere_curves(mi.traverse(scene), points)
    integrator.set_spheres(shape, points, held_values(mi.Color3f, colors, order),
                           emission=None, bsdfs=None, slots=None, opacity=None)
    integrator.set_shadow_catcher(floor_shape)   # optional
    sums = integrator.trace(scene, pixels, first=0, count=16, pattern=64, seed=0,
                            write_aovs=True)

:meth:`~HolorenderPathIntegrator.trace` renders any set of pixels, a range of their
samples at a time, from the patterns of :mod:`.sampler` (``mi.render`` would render every
pixel, each pass with a pattern of its own), and returns each pixel's sums of its channels.

The module is imported once the fast variant is selected (see :mod:`.variant`), and
registers the integrator by name.
"""

from __future__ import annotations

import drjit as dr
import mitsuba as mi
import numpy as np

from . import aovs
from .sampler import sampler_type
from .shapes import held_radii, jit_array, sphere_of
from .splitting import SHADOWS_MAX, SPLIT_RANGE
from .variant import INTEGRATOR_PLUGIN

INSIDE_SLOTS = 4  # nested (overlapping) glass spheres a path keeps track of
# how far inside a sphere's near side a shadow ray goes on, times 1 + |p| (spawn_ray's
# offset off a surface)
RAY_OFFSET = 1e-4
# a shadow ray to a glowing sphere stops this many of its radii short of it (the shape's
# capsule around the sphere is that much larger, in float32)
SPHERE_LIGHT_MARGIN = 0.02
# sun glints (see HolorenderPathIntegrator.sample_glint): the GGX roughness of the normals
# drawn around a sphere's mirror point (the presets' glossy coats are 0.12 .. 0.25), the
# fixed-point steps that find that point from a vertex near the sphere, and the share of
# the vertices that sample them (its density weighed by that share; measured on palm.toml,
# 640x480, 64 spp: no firefly left, 1.2-1.3x the time with the sampling in a symbolic `if`
# that packets of no chosen vertex skip, 1.4x with it masked alone, 1.8-2.2x at every vertex)
GLINT_ALPHA = 0.15
GLINT_STEPS = 2
GLINT_SHARE = 0.25
# a pilot pass's factors at the first bounce (branches, shadow rays): two of each, whose
# spread measures what more of them would take off the error (see .splitting)
PILOT_SPLITS = (2.0, 2.0)


def mis_weight(pdf_a, pdf_b):
    """Power heuristic for two strategies; 0 where it is undefined."""
    a2 = dr.square(pdf_a)
    w = a2 / (a2 + dr.square(pdf_b))
    return dr.select(dr.isfinite(w), w, 0)


def _columns(array: np.ndarray):
    return [jit_array(mi.Float, array[:, i]) for i in range(array.shape[1])]


class HolorenderPathIntegrator(mi.SamplingIntegrator):
    """Mitsuba's ``path``, for spheres in one shape (see the module)."""

    def __init__(self, props):
        super().__init__(props)
        self.max_depth = props.get("max_depth", 8)
        self.rr_depth = props.get("rr_depth", 5)
        self.hide_emitters = props.get("hide_emitters", False)
        self.clamp = props.get("clamp", 0.0)
        self.sampler = props.get("sampler", "multijitter")  # see .sampler's sampler_type
        self.write_aovs = True  # the first hit's albedo, normal and depth (up to 7 % of a sample);
                                # trace() sets it as asked
        self.sphere_shape = None
        self.object_shape = None  # what a shadow catcher's light must pass: spheres or surface
        self.emission = None
        self.light_pick = None  # the glowing spheres' choice as lights, if sampled
        self.glow_lights = False  # (trace() sets it: they are the lights shadow rays go to)
        self.sphere_bsdfs = None
        self.track_inside = False
        self.passes = False
        self.catcher = None
        self.glints = False       # some spheres have a glossy coat (see set_spheres)
        self.sun = None           # the direction towards the sun, where glints are sampled
        self.glint_pick = None    # the glossy spheres' choice for a glint (see set_sun)

    def set_spheres(self, shape, points, colors, emission: np.ndarray | None = None,
                    bsdfs=None, slots: np.ndarray | None = None,
                    opacity: np.ndarray | None = None, lights: bool = False) -> None:
        """The spheres' shape and its data: ``points`` (the shape's control points, whose
        first of each segment is its sphere's center and radius: see
        :func:`~.shapes.sphere_points`), ``colors`` (``mi.Color3f``, for the albedo AOV)
        and optional emitted radiance ``(N, 3)``, linear RGB. ``bsdfs`` (a list of loaded
        BSDFs) and ``slots`` (uint32 ``(N,)``): sphere i has ``bsdfs[slots[i]]`` in place of
        the shape's one BSDF. ``opacity`` ``(N,)`` in [0, 1]: the share of the rays that meet
        a sphere's near side and stop there; the others pass it (see :meth:`sample`).
        ``lights``: the glowing spheres are sampled as lights where they are the scene's
        only lights (see the module); else they are found by BSDF samples alone (the
        holodeck look's, whose spheres all glow and reflect nothing). Every array is in the
        shape's order."""
        self.sphere_shape = mi.ShapePtr(shape)
        dr.make_opaque(self.sphere_shape)  # a literal pointer would make the 2nd pass recompile
        self.object_shape = self.sphere_shape
        self.bsdf_table = bsdfs  # (held: the pointers below do not keep them)
        self.sphere_bsdfs = None
        if bsdfs is not None:
            self.sphere_bsdfs = dr.gather(mi.BSDFPtr, mi.BSDFPtr(bsdfs),
                                          jit_array(mi.UInt32, slots, np.uint32))
            dr.make_opaque(self.sphere_bsdfs)
        # only light that enters a sphere needs its way out found
        self.track_inside = any(mi.has_flag(bsdf.flags(), mi.BSDFFlags.Transmission)
                                for bsdf in bsdfs or [shape.bsdf()])
        glossy = np.array([mi.has_flag(bsdf.flags(), mi.BSDFFlags.GlossyReflection)
                           for bsdf in bsdfs or [shape.bsdf()]])
        self.points = points
        # some spheres are glossy (their glints can be sampled); which ones, if not all
        self.glints = bool(glossy.any())
        self.glossy = jit_array(mi.Float, glossy[slots]) if self.glints and not glossy.all() \
            else None
        self.sun = self.glint_pick = None
        self.passes = opacity is not None and bool((opacity < 1).any())  # some let rays pass
        if self.passes:
            self.opacity = jit_array(mi.Float, opacity)
        self.colors = colors
        self.emission = None if emission is None else mi.Color3f(*_columns(emission))
        self.light_pick = None
        if lights and emission is not None:
            radii = held_radii(points).numpy()
            power = (np.asarray(emission, np.float64) @ [0.2126, 0.7152, 0.0722]) * radii ** 2
            glowing = np.flatnonzero(power > 0)
            if glowing.size:
                self.light_index = jit_array(mi.UInt32, glowing, np.uint32)
                self.light_pick = mi.DiscreteDistribution(jit_array(mi.Float, power[glowing]))
                self.light_pmf = jit_array(mi.Float, power / power.sum())

    def set_sun(self, direction) -> None:
        """Sample the sun's glints off the spheres' glossy coats (see :meth:`sample_glint`)
        towards ``direction`` (world space, towards the sun); None: none. Off where no
        sphere is glossy and where spheres let rays pass (their opacity). A new direction
        (a headlight turned with the camera) keeps the glints' choice of sphere, made once."""
        self.sun = None
        if direction is None or self.passes or not self.glints:
            return
        self.sun = mi.Vector3f(*(float(v) for v in np.asarray(direction) /
                                 np.linalg.norm(direction)))
        dr.make_opaque(self.sun)
        if self.glint_pick is not None:  # (the spheres' areas: the same from every side)
            return
        power = dr.square(mi.Float64(held_radii(self.points)))  # each glossy sphere's area
        if self.glossy is not None:
            power *= mi.Float64(self.glossy)
        self.glint_pick = mi.DiscreteDistribution(mi.Float(power))
        self.glint_pmf = mi.Float(power / dr.sum(power))
        dr.eval(self.glint_pmf)
        self.glint_normals = mi.MicrofacetDistribution(mi.MicrofacetType.GGX, GLINT_ALPHA,
                                                       sample_visible=False)

    def set_surface(self, shape) -> None:
        """A surface (``--as-mesh``) in place of the spheres: an ordinary shape, which a
        shadow catcher's light must pass."""
        self.object_shape = mi.ShapePtr(shape)
        dr.make_opaque(self.object_shape)

    def set_shadow_catcher(self, shape) -> None:
        """Make ``shape`` (a floor) a shadow catcher for camera rays (see the module)."""
        self.catcher = mi.ShapePtr(shape)
        dr.make_opaque(self.catcher)

    def aov_names(self, write_aovs: bool | None = None):
        """The AOVs :meth:`sample` returns: the first hit's (if ``write_aovs``, default:
        :attr:`write_aovs`), then the shadow catcher's."""
        write_aovs = self.write_aovs if write_aovs is None else write_aovs
        catcher = [aovs.CATCHER_COVER, aovs.CATCHER_LIT] if self.catcher is not None else []
        return (aovs.CHANNELS if write_aovs else []) + catcher

    def channels(self, write_aovs: bool = False) -> list[str]:
        """What :meth:`trace` sums per pixel, in order: R G B, alpha, then the AOVs."""
        return ["R", "G", "B", "A", *self.aov_names(write_aovs)]

    def to_string(self):
        return (f"HolorenderPathIntegrator[max_depth={self.max_depth}, rr_depth={self.rr_depth}, "
                f"clamp={self.clamp}]")

    # ------------------------------------------------------------------------------
    def trace(self, scene, pixels: np.ndarray, first: int, count: int, pattern: int,
              seed: int, write_aovs: bool = False, splits: np.ndarray | None = None,
              learn: bool = False) -> np.ndarray:
        """Samples ``first .. first + count - 1`` of each pixel's pattern of ``pattern``
        samples (:class:`~.sampler.PatternSampler`) in the pixels ``pixels`` (uint32 ids,
        row by row from the top left). Returns float32 ``(len(pixels), C)``: each pixel's
        sums over its samples of :meth:`channels` -- radiance, alpha (the share of samples
        that hit something, or see the environment), AOVs (the first hit's if
        ``write_aovs``). A pixel's sums depend on the pixel, the samples, the seed and its
        ``splits`` alone, not on the other pixels traced with it.

        ``splits``: float32 ``(len(pixels), 2)``, each pixel's splitting factor of the path
        at its first bounce and number of shadow rays there (see :meth:`sample`); None:
        1 and 1. ``learn``: a pilot pass, every pixel at :data:`PILOT_SPLITS`, its sums
        followed by those of :data:`~.splitting.STATISTICS` (what :mod:`.splitting` learns
        the factors from).
        """
        self.write_aovs = write_aovs
        self.glow_lights = self.light_pick is not None and not scene.emitters()
        sensor = scene.sensors()[0]
        width, height = (int(v) for v in sensor.film().crop_size())
        per_pixel = dr.opaque(mi.UInt32, count)
        lane = dr.arange(mi.UInt32, len(pixels) * count)
        slot = lane // per_pixel
        pixel = dr.gather(mi.UInt32, jit_array(mi.UInt32, pixels, np.uint32), slot)
        sampler = sampler_type(self.sampler)(pixel, dr.opaque(mi.UInt32, first) + lane
                                             - slot * per_pixel, pattern, seed)
        if learn:
            splits = np.tile(np.float32(PILOT_SPLITS), (len(pixels), 1))
        factors = None
        if splits is not None:
            # (within the factors' range: a shadow-ray count of 2^32 would never end)
            split = np.clip(np.nan_to_num(splits[:, 0], nan=1), *SPLIT_RANGE)
            shadows = np.clip(np.nan_to_num(splits[:, 1], nan=1), 1, SHADOWS_MAX)
            factors = (dr.gather(mi.Float, jit_array(mi.Float, split), slot),
                       dr.gather(mi.UInt32, jit_array(mi.UInt32, np.rint(shadows), np.uint32),
                                 slot))

        # --------------------- Camera ray through the pixel ---------------------
        row = pixel // width
        position = mi.Vector2f(mi.Float(pixel - row * width), mi.Float(row)) + sampler.next_2d()
        # a lens (depth of field) takes the pattern's next dimension: its samples are
        # stratified over the lens as the pixel's are over the pixel (a pinhole draws none,
        # so its image stays what it was)
        lens = sampler.next_2d() if sensor.needs_aperture_sample() else mi.Point2f(0.5)
        ray, weight = sensor.sample_ray(0.0, 0.0, position * mi.ScalarVector2f(1 / width,
                                                                             1 / height),
                                        lens)

        # --------------------- The path, then each pixel's sums ---------------------
        L, valid, aov_values, statistics = self.sample(scene, sampler, ray, None, mi.Bool(True),
                                                       factors, learn)
        L = L * weight
        lanes = dr.zeros(mi.Float, dr.width(lane))  # a constant (alpha 1: the sky) as wide
        values = [lanes + v for v in (L.x, L.y, L.z, dr.select(valid, mi.Float(1), 0),
                                      *aov_values)]
        if learn:
            values += [lanes + mi.luminance(L) ** 2, *(lanes + v for v in statistics)]
        dr.eval(values)  # one kernel for the paths: reductions of unevaluated outputs would
        sums = [dr.block_sum(v, count) for v in values]  # each run the paths again
        dr.eval(sums)
        return np.stack([np.asarray(s, dtype=np.float32) for s in sums], axis=1)

    def clamped(self, contribution, bounce):
        """``contribution`` (light reaching a path's ``bounce``-th hit, 0 the first) with its
        largest channel held to :attr:`clamp` where ``bounce >= 1``."""
        if not self.clamp > 0:
            return contribution
        peak = dr.max(contribution)
        return contribution * dr.select((bounce >= 1) & (peak > self.clamp), self.clamp / peak, 1)

    # ------------------------------------------------------------------------------
    def sphere_distance(self, ray, index, active, far):
        """Distance along ``ray`` to the near (or ``far``) side of sphere ``index``; inf
        where it misses. Solved from the ray's closest approach, which stays accurate
        for spheres small against their distance."""
        center, radius = sphere_of(self.points, index, active)
        oc = ray.o - center
        b = dr.dot(oc, ray.d)
        h = dr.square(radius) - dr.squared_norm(oc - b * ray.d)
        root = dr.safe_sqrt(h)
        t = -b + root if far else -b - root
        return dr.select(active & (h >= 0), t, dr.inf)

    def intersect(self, scene, ray, inside, active, coherent=False):
        """Trace ``ray``. Returns the interaction, whether it is on a sphere, whether it
        is the far side of a sphere the ray was inside, and that sphere's slot in
        ``inside`` (the up to four spheres, by index, that the ray travels inside)."""
        si = scene.ray_intersect(ray, ray_flags=mi.RayFlags.All, coherent=coherent,
                                 active=active)
        no = mi.Bool(False)
        if self.sphere_shape is None:
            return si, no, no, mi.Int32(-1)

        # The shape's hit points stray from the sphere by up to 1e-2 r, more than
        # spawn_ray's offset: refracted rays would re-enter. Solve the hit again.
        on_sphere = si.is_valid() & (si.shape == self.sphere_shape)
        t_front = self.sphere_distance(ray, si.prim_index, on_sphere, far=False)
        t_hit = dr.select(on_sphere & dr.isfinite(t_front), t_front, si.t)

        # The far sides of the spheres we are inside, which the culling shape never reports
        t_exit, slot, exit_index = mi.Float(dr.inf), mi.Int32(-1), mi.UInt32(0)
        for k in range(INSIDE_SLOTS if self.track_inside else 0):
            held = inside[k] >= 0
            index = mi.UInt32(dr.maximum(inside[k], 0))
            t_k = self.sphere_distance(ray, index, held, far=True)
            nearer = held & (t_k < t_exit)
            t_exit[nearer] = t_k
            slot[nearer] = k
            exit_index[nearer] = index
        exits = (slot >= 0) & (t_exit <= t_hit)

        # Sphere hits and exits: exact point, outward normal, a full shading frame
        hit = on_sphere | exits
        index = dr.select(exits, exit_index, si.prim_index)
        t = dr.select(exits, t_exit, t_hit)
        center, radius = sphere_of(self.points, index, hit)
        n = dr.normalize(ray(t) - center)
        si.t[hit] = t
        si.p[hit] = dr.fma(n, radius, center)
        si.n[hit] = n
        si.prim_index[hit] = index
        si.shape[hit] = self.sphere_shape
        si.sh_frame[hit] = mi.Frame3f(n)
        si.wi[hit] = si.sh_frame.to_local(-ray.d)
        return si, hit, exits, slot

    def bsdf(self, si, on_sphere, ray):
        """The BSDF at ``si``: a sphere's own where the spheres have several."""
        bsdf = si.bsdf(ray)
        if self.sphere_bsdfs is None:
            return bsdf
        return dr.select(on_sphere, dr.gather(mi.BSDFPtr, self.sphere_bsdfs, si.prim_index,
                                              on_sphere), bsdf)

    @dr.syntax
    def transmittance(self, scene, ray, active, others_block=True):
        """The share of light that passes along ``ray`` (to its ``maxt``): the product of
        ``1 - opacity`` of the spheres it crosses (their near sides: it passes no far side),
        0 where an opaque sphere or (if ``others_block``) any other shape is in the way."""
        share = mi.Float(1)
        ray = mi.Ray3f(ray)
        active = mi.Bool(active)
        while active:
            hit = scene.ray_intersect_preliminary(ray, coherent=False, active=active)
            on_sphere = hit.is_valid() & (hit.shape == self.sphere_shape)
            if others_block:
                share[hit.is_valid() & ~on_sphere] = 0
            share[on_sphere] *= 1 - dr.gather(mi.Float, self.opacity, hit.prim_index,
                                                on_sphere)
            active &= on_sphere & (share > 0)
            # on from just inside the sphere's exact near side, as spawn_ray would go on
            # from its surface (its far side the shape never reports)
            t = dr.minimum(self.sphere_distance(ray, hit.prim_index, on_sphere, far=False),
                           hit.t)
            p = ray(t)
            inward = dr.normalize(sphere_of(self.points, hit.prim_index, on_sphere)[0] - p)
            ray = mi.Ray3f(mi.Ray3f(dr.fma(inward, (1 + dr.max(dr.abs(p))) * RAY_OFFSET, p),
                                    ray.d), ray.maxt - t)
        return share

    def update_inside(self, inside, on_sphere, exits, slot, prim_index, goes_in, passing):
        """The spheres a new ray starts inside: leaving through a far side drops that
        sphere, refracting in through a near side adds it (to the first free slot;
        a fifth nested sphere is not tracked); a ray ``passing`` a sphere (its opacity)
        does not enter it."""
        if not self.track_inside:
            return inside
        leaves = exits & ~goes_in
        enters = on_sphere & ~exits & goes_in & ~passing
        placed = mi.Bool(False)
        for k in range(INSIDE_SLOTS):
            put = enters & ~placed & (inside[k] < 0)
            inside[k] = dr.select(leaves & (slot == k), -1,
                                  dr.select(put, mi.Int32(prim_index), inside[k]))
            placed |= put
        return inside

    def sphere_emission(self, si, near_side):
        """What a sphere hit on its near side gives off (its far side, seen from inside,
        gives nothing, as an area light's back)."""
        if self.emission is None:
            return mi.Color3f(0)
        return dr.gather(mi.Color3f, self.emission, si.prim_index, near_side)

    def cone(self, p, index, active):
        """Of the sphere ``index`` seen from points ``p``: ``(axis, distance, 1 - cos)``,
        the direction to its center, the distance there and one minus the cosine of the
        cone it fills (0 where ``p`` is inside it)."""
        center, radius = sphere_of(self.points, index, active)
        to_center = center - p
        distance = dr.norm(to_center)
        sin2 = dr.square(radius / distance)
        # (1 - cos as sin^2 / (1 + cos): no cancellation for small, far spheres)
        opening = dr.select(active & (sin2 < 1), sin2 / (1 + dr.safe_sqrt(1 - sin2)), 0)
        return to_center / distance, distance, opening

    def sphere_light_pdf(self, p, index, active, opening=None):
        """The solid-angle density of :meth:`sample_sphere_light` choosing sphere
        ``index``'s cone from points ``p`` (0 from inside it); ``opening``: the cone's
        1 - cos, where it is known."""
        if opening is None:
            _, _, opening = self.cone(p, index, active)
        pmf = dr.gather(mi.Float, self.light_pmf, index, active)
        return dr.select(opening > 0, pmf / (dr.two_pi * opening), 0)

    def sample_sphere_light(self, si, on_sphere, pick, uv, active):
        """A shadow ray from ``si`` to a glowing sphere, chosen by ``pick`` in [0, 1) by
        its power, at a direction ``uv`` uniform in the cone it fills. Returns ``(ray,
        direction, radiance / density, density)``; 0 where ``si`` is on or in it."""
        index = dr.gather(mi.UInt32, self.light_index,
                          self.light_pick.sample(pick, active), active)
        axis, _, opening = self.cone(si.p, index, active)
        active &= (opening > 0) & ~(on_sphere & (si.prim_index == index))
        cos_theta = 1 - uv.x * opening
        sin_theta = dr.safe_sqrt(1 - dr.square(cos_theta))
        sin_phi, cos_phi = dr.sincos(dr.two_pi * uv.y)
        d = mi.Frame3f(axis).to_world(mi.Vector3f(sin_theta * cos_phi, sin_theta * sin_phi,
                                                  cos_theta))
        t = self.sphere_distance(mi.Ray3f(si.p, d), index, active, far=False)
        radius = sphere_of(self.points, index, active)[1]
        ray = mi.Ray3f(si.spawn_ray(d), dr.maximum(t - SPHERE_LIGHT_MARGIN * radius, 0))
        pdf = dr.select(active, self.sphere_light_pdf(si.p, index, active, opening), 0)
        emitted = dr.gather(mi.Color3f, self.emission, index, active)
        return ray, d, dr.select(active & (pdf > 0), emitted / pdf, 0), pdf

    def glint_axis(self, p, index, active):
        """Of sphere ``index`` seen from points ``p``: its center, radius and the normal
        of its mirror point, where the sun's light reflects towards ``p`` (the half vector
        of the ways to ``p`` and to the sun, found in GLINT_STEPS fixed-point steps)."""
        center, radius = sphere_of(self.points, index, active)
        axis = dr.normalize(dr.normalize(p - center) + self.sun)
        for _ in range(GLINT_STEPS):
            axis = dr.normalize(dr.normalize(p - dr.fma(axis, radius, center)) + self.sun)
        return center, radius, axis

    def glint_pdf(self, p, index, y, n, active):
        """The solid-angle density at ``p`` of :meth:`sample_glint` choosing the point
        ``y`` (normal ``n``) of sphere ``index``; 0 where it is not facing ``p``."""
        _, radius, axis = self.glint_axis(p, index, active)
        to_y = y - p
        dist2 = dr.squared_norm(to_y)
        cos_y = -dr.dot(n, to_y) * dr.rsqrt(dist2)
        normal_pdf = self.glint_normals.pdf(mi.Vector3f(0, 0, 1), mi.Frame3f(axis).to_local(n))
        pmf = dr.gather(mi.Float, self.glint_pmf, index, active)
        pdf = pmf * normal_pdf * dist2 / (dr.square(radius) * cos_y)
        return dr.select(active & (cos_y > 0) & dr.isfinite(pdf), pdf, 0)

    def sample_glint(self, scene, sampler, si, bsdf, inside, active):
        """The sun's glints off the glossy spheres, by next-event estimation through them:
        the light that reaches ``si`` by one reflection off a sphere, lit there by a shadow
        ray.

        A diffuse floor finds the sun's mirror image in a glossy sphere only by the rare
        BSDF sample that lands on the sphere's small highlight: a path of a few radiance
        units, the fireflies on a sunlit floor. Here a sphere is chosen by its area
        (of the glossy ones), a normal around its mirror point seen from ``si``
        (GGX, :data:`GLINT_ALPHA`), and the point with that normal is lit as any vertex is;
        the BSDF-sampled paths that reach the same point weigh their shadow ray by the
        power heuristic against this density (:meth:`glint_pdf`) times
        :data:`GLINT_SHARE`, the chance that a vertex samples glints at all. Returns the
        radiance, the shadow ray's weight included, over that density, MIS-weighted."""
        ctx = mi.BSDFContext()
        active = mi.Bool(active)  # (&= below would change the caller's mask in place)
        index = self.glint_pick.sample(sampler.next_1d(), active)
        center, radius, axis = self.glint_axis(si.p, index, active)
        normal, _ = self.glint_normals.sample(mi.Vector3f(0, 0, 1), sampler.next_2d())
        y = dr.fma(mi.Frame3f(axis).to_world(normal), radius, center)
        wo = dr.normalize(y - si.p)
        active &= dr.norm(si.p - center) > radius
        ray = si.spawn_ray(wo)
        hit, on_sphere, exits, _ = self.intersect(scene, ray, inside, active)
        # (the chosen point is the ray's first hit: else something is in the way)
        active &= on_sphere & ~exits & (hit.prim_index == index)
        pdf = self.glint_pdf(si.p, index, hit.p, hit.n, active)
        hit_bsdf = self.bsdf(hit, on_sphere, ray)
        active &= (pdf > 0) & mi.has_flag(hit_bsdf.flags(), mi.BSDFFlags.Smooth)
        em_d, em_pdf, em_delta, em_weight = self.sample_light(scene, sampler, hit, on_sphere,
                                                              active)
        active &= em_pdf != 0
        value_em, pdf_em = hit_bsdf.eval_pdf(ctx, hit, hit.to_local(em_d), active)
        value, bsdf_pdf = bsdf.eval_pdf(ctx, si, si.to_local(wo), active)
        pdf *= GLINT_SHARE
        weight = mis_weight(pdf, bsdf_pdf) / pdf
        mis_em = dr.select(em_delta, 1, mis_weight(em_pdf, pdf_em))
        return dr.select(active, value * weight * value_em * em_weight * mis_em, 0)

    def first_hit_aovs(self, si, on_sphere, bsdf) -> dict:
        """albedo, shading normal and distance of the camera ray's first hit, by channel."""
        valid = si.is_valid()
        albedo = bsdf.eval_diffuse_reflectance(si, valid)
        if self.sphere_shape is not None:
            # each sphere's own color, also for metal and glass (no diffuse part)
            albedo[on_sphere] = dr.gather(mi.Color3f, self.colors, si.prim_index, on_sphere)
        normal = dr.select(valid, si.sh_frame.n, 0)
        depth = dr.select(valid, si.t, 0)
        values = [albedo.x, albedo.y, albedo.z, normal.x, normal.y, normal.z, depth]
        return dict(zip([*aovs.LAYERS["albedo"], *aovs.LAYERS["normal"], *aovs.LAYERS["depth"]],
                        values))

    def catcher_light(self, scene, sampler, si, bsdf, caught) -> dict:
        """The catcher AOVs of camera rays that hit the catcher (``caught``): a cover of
        1, and the luminance of the light that reaches it past the spheres -- the environment by
        one BSDF sample, area lights by one emitter sample. Only the spheres block
        light here: the sky seen past an area light is not shadowed."""
        ctx = mi.BSDFContext()

        def past_spheres(ray, active):
            """The share of light that passes the spheres along ``ray``."""
            if self.passes:
                return self.transmittance(scene, ray, active, others_block=False)
            hit = scene.ray_intersect_preliminary(ray, active=active)
            return dr.select(active & ~(hit.is_valid() & (hit.shape == self.object_shape)),
                             mi.Float(1), 0)

        # the environment, by BSDF sampling (for a matte floor: its cosine)
        lit = mi.Spectrum(0)
        environment = scene.environment()
        if environment is not None:
            bs, weight = bsdf.sample(ctx, si, sampler.next_1d(), sampler.next_2d(), caught)
            sky = dr.zeros(mi.SurfaceInteraction3f)
            sky.wi = -si.to_world(bs.wo)
            seen = caught & (bs.pdf > 0)
            lit[seen] += (weight * past_spheres(si.spawn_ray(-sky.wi), seen)
                          * environment.eval(sky, seen))

        # area lights, by emitter sampling; a sample of the environment is left out
        # (counted above), which the emitter choice's weight accounts for
        ds, em_weight = scene.sample_emitter_direction(si, sampler.next_2d(), False, caught)
        light = caught & (ds.pdf != 0) & ~mi.has_flag(ds.emitter.flags(),
                                                      mi.EmitterFlags.Infinite)
        lit[light] += (bsdf.eval(ctx, si, si.to_local(ds.d), light) * em_weight
                       * past_spheres(si.spawn_ray_to(ds.p), light))
        return {aovs.CATCHER_COVER: dr.select(caught, mi.Float(1), 0),
                aovs.CATCHER_LIT: mi.luminance(lit)}

    def sample_light(self, scene, sampler, si, on_sphere, active):
        """One shadow ray from ``si``, to the scene's lights or, where they are its only
        lights, to the glowing spheres. Returns ``(direction, density, delta, weight)``:
        the weight is the light's radiance over the density, times the share of it that
        passes what is in its way."""
        if self.glow_lights:
            ray, d, weight, pdf = self.sample_sphere_light(si, on_sphere, sampler.next_1d(),
                                                           sampler.next_2d(), active)
            delta = mi.Bool(False)
            if not self.passes:
                weight[scene.ray_test(ray, active)] = 0
        else:
            ds, weight = scene.sample_emitter_direction(si, sampler.next_2d(),
                                                        not self.passes, active)
            ray, d, pdf, delta = si.spawn_ray_to(ds.p), ds.d, ds.pdf, ds.delta
        if self.passes:  # the light that passes the spheres in its way
            weight *= self.transmittance(scene, ray, active)
        return d, pdf, delta, weight

    @dr.syntax
    def extra_shadow_rays(self, scene, sampler, si, bsdf, on_sphere, active, count, β, depth):
        """The radiance of ``count`` more shadow rays from ``si`` (each MIS-weighted against
        the BSDF sample, as the vertex's first one), and the last one's luminance: the
        shadow rays beyond the first of a vertex that sends several (see :meth:`sample`)."""
        ctx = mi.BSDFContext()
        L, last = mi.Spectrum(0), mi.Float(0)
        j = mi.UInt32(0)
        active = mi.Bool(active)
        while active & (j < count):
            em_d, em_pdf, em_delta, em_weight = self.sample_light(scene, sampler, si, on_sphere,
                                                                  active)
            lit = active & (em_pdf != 0)
            value, bsdf_pdf = bsdf.eval_pdf(ctx, si, si.to_local(em_d), lit)
            mis = dr.select(em_delta, 1, mis_weight(em_pdf, bsdf_pdf))
            contribution = dr.select(lit, self.clamped(β * mis * value * em_weight, depth), 0)
            L += contribution
            last = mi.luminance(contribution)
            j += 1
        return L, last

    # ------------------------------------------------------------------------------
    @dr.syntax
    def sample(self, scene, sampler, ray, medium=None, active=True, factors=None,
               learn=False):
        """Trace one path from the camera ray ``ray``.

        ``factors``: ``(split, shadows)`` per lane, or None (1 and 1): at the path's first
        bounce (its first vertex that does not let the ray pass) it sends ``shadows`` shadow
        rays, each weighed ``1 / shadows``, and goes on in ``floor(split)`` branches, one
        more with the chance of ``split``'s fraction (none at all where it is below 1: a
        roulette), each weighed ``1 / split``: unbiased for any factors. ``learn``: also
        return, for :mod:`.splitting`, the squared difference and the product of the first
        two branches' luminance, the squared difference of the first two shadow rays', and
        the vertices the branches reached.

        Returns ``(L, valid, aov_values, statistics)``: the radiance along it, whether the
        ray counts for alpha (it hit something, or sees the environment), the values of
        :meth:`aov_names`, in that order, and the statistics (empty unless ``learn``).
        """
        bsdf_ctx = mi.BSDFContext()
        split, shadows = factors if factors is not None else (mi.Float(1), mi.UInt32(1))

        # --------------------------- Loop state ---------------------------
        ray = mi.Ray3f(ray)
        L = mi.Spectrum(0)
        β = mi.Spectrum(1)
        η = mi.Float(1)
        depth = mi.UInt32(0)
        inside = mi.Vector4i(-1)
        active = mi.Bool(active)
        prev_si = dr.zeros(mi.SurfaceInteraction3f)
        prev_bsdf_pdf = mi.Float(1)
        prev_bsdf_delta = mi.Bool(True)
        prev_sampled_lights = mi.Bool(False)  # the last vertex sent a shadow ray
        prev_glints = mi.Bool(False)          # the last vertex sampled the sun's glints
        # the first bounce's vertex, for the branches that start again from it
        head = mi.Bool(True)                  # the path has not bounced yet
        resumed = mi.Bool(False)              # this vertex is the first bounce's, again
        branches = mi.UInt32(0)               # branches still to start from it
        first_si = dr.zeros(mi.SurfaceInteraction3f)
        first_on_sphere, first_exits, first_slot = mi.Bool(False), mi.Bool(False), mi.Int32(-1)
        first_inside = mi.Vector4i(-1)
        first_glints = mi.Bool(False)
        # (learning: the branches' and the shadow rays' luminance, the vertices reached)
        branch_start, first_branch, branch_spread = mi.Float(0), mi.Float(0), mi.Float(0)
        branch_product, shadow_spread = mi.Float(0), mi.Float(0)
        branch_vertices, branch_index = mi.Float(0), mi.UInt32(0)

        # ---------------- First hit: alpha and AOVs ----------------
        si, on_sphere, exits, slot = self.intersect(scene, ray, inside, active, coherent=True)
        bsdf = self.bsdf(si, on_sphere, ray)
        aov_values = self.first_hit_aovs(si, on_sphere, bsdf) if self.write_aovs else {}
        # alpha: the ray sees the environment, or stops at something (below)
        valid = mi.Bool(not self.hide_emitters and scene.environment() is not None)

        # ------------- Shadow catcher: seen, it only records its light -------------
        if self.catcher is not None:
            caught = active & si.is_valid() & (si.shape == self.catcher)
            aov_values.update(self.catcher_light(scene, sampler, si, bsdf, caught))
            active &= ~caught
            valid &= ~caught

        while active:
            # ---------------------- Direct emission ----------------------
            # (a branch starting again from the first bounce found its light there already)
            if self.hide_emitters:
                active &= ~((depth == 0) & ~si.is_valid())
            fresh = active & ~resumed

            # Emitters hit by BSDF sampling, MIS-weighted against emitter sampling
            ds = mi.DirectionSample3f(scene, si=si, ref=prev_si)
            em_pdf = scene.pdf_emitter_direction(prev_si, ds, ~prev_bsdf_delta)
            # (light found at the hit after bounce d lit the path's hit d - 1)
            found_at = mi.Int32(depth) - 1
            L += self.clamped(β * mis_weight(prev_bsdf_pdf, em_pdf)
                              * ds.emitter.eval(si, fresh & (prev_bsdf_pdf > 0)), found_at)

            # Self-luminous spheres: MIS-weighted where the last vertex sampled them too
            glow = self.sphere_emission(si, on_sphere & ~exits & fresh)
            if self.glow_lights:
                weighed = on_sphere & ~exits & fresh & prev_sampled_lights & ~prev_bsdf_delta
                light_pdf = self.sphere_light_pdf(prev_si.p, si.prim_index, weighed)
                glow[weighed] *= mis_weight(prev_bsdf_pdf, light_pdf)
            L += self.clamped(β * glow, found_at)

            # Continue the path from here?
            active_next = active & (depth + 1 < self.max_depth) & si.is_valid()

            # ------------------ Opacity: does the ray pass? ------------------
            # A sphere stops a ray that meets its near side with its opacity's chance;
            # else the ray goes on, untouched, at any depth: a pass is no bounce (the
            # path's last vertex stays, as in Mitsuba's volpath, whose mask BSDF is the
            # same in expectation)
            passing = mi.Bool(False)
            if self.passes:
                near_side = active & on_sphere & ~exits
                opacity = dr.gather(mi.Float, self.opacity, si.prim_index, near_side)
                passing = near_side & (sampler.next_1d() >= opacity) & ~resumed
                active_next &= ~passing

            # ---------------------- Emitter sampling ----------------------
            # (a shadow ray from inside a sphere meets its surface: always occluded)
            active_em = active_next & mi.has_flag(bsdf.flags(), mi.BSDFFlags.Smooth)
            active_em &= dr.all(inside < 0)
            sampled_lights = mi.Bool(active_em)
            first_bounce = head & ~passing
            # (a resumed branch's vertex sent its shadow rays the first time)
            active_em &= ~resumed
            em_d, em_pdf, em_delta, em_weight = self.sample_light(scene, sampler, si,
                                                                  on_sphere, active_em)
            active_em &= em_pdf != 0
            # (the BSDF at the shadow ray and its sample in one call: one dispatch where
            # the spheres have several BSDFs)
            sample_1, sample_2 = sampler.next_1d(), sampler.next_2d()
            bsdf_value_em, bsdf_pdf_em, bs, bsdf_weight = bsdf.eval_pdf_sample(
                bsdf_ctx, si, si.to_local(em_d), sample_1, sample_2, active_next)
            mis_em = dr.select(em_delta, 1, mis_weight(em_pdf, bsdf_pdf_em))
            glints = mi.Bool(False)
            if self.sun is not None:
                # a shadow ray from a sphere point that the last vertex's glints could
                # have chosen, weighed against them
                glinted = (active_em & prev_glints & on_sphere & ~exits & ~prev_bsdf_delta)
                glint_pdf = self.glint_pdf(prev_si.p, si.prim_index, si.p, si.n, glinted)
                mis_em[glinted] *= mis_weight(prev_bsdf_pdf, GLINT_SHARE * glint_pdf)
                # the glints, from off the spheres (where they show) and where the sphere
                # point sends a shadow ray; sampled at a share of those vertices
                glints = dr.select(resumed, first_glints,
                                   active_em & ~on_sphere & (depth + 2 < self.max_depth))
                chosen = glints & ~resumed & (sampler.next_1d() < GLINT_SHARE)
                if chosen:
                    L += self.clamped(β * self.sample_glint(scene, sampler, si, bsdf,
                                                            inside, chosen), depth + 1)
            # the first bounce's shadow rays: as many as its factor says, the mean of them
            # (whatever the first one found)
            several = first_bounce & sampled_lights & ~resumed
            shadow_share = dr.select(several, dr.rcp(mi.Float(shadows)), 1)
            direct = dr.select(active_em,
                               self.clamped(β * mis_em * bsdf_value_em * em_weight, depth), 0)
            L += direct * shadow_share
            if dr.hint(factors is not None, mode="scalar"):
                extra = mi.UInt32(0)
                extra[several] = shadows - 1
                more, last = self.extra_shadow_rays(scene, sampler, si, bsdf, on_sphere,
                                                    several & (extra > 0), extra, β, depth)
                L += more * shadow_share
                if dr.hint(learn, mode="scalar"):
                    shadow_spread[several] = dr.square(
                        (mi.luminance(direct) - last) * shadow_share)

            # ----------------------- BSDF sampling ------------------------
            wo_world = dr.select(passing, ray.d, si.to_world(bs.wo))
            ray = si.spawn_ray(wo_world)
            # (a branch from the first bounce starts from the spheres it was inside then)
            first_inside[first_bounce & ~resumed] = inside
            inside = self.update_inside(inside, on_sphere, exits, slot, si.prim_index,
                                        dr.dot(wo_world, si.n) < 0, passing)
            valid |= active & si.is_valid() & ~passing
            bounced = ~passing
            β[bounced] *= bsdf_weight
            η[bounced] *= bs.eta
            prev_si[bounced] = dr.detach(si, True)
            prev_bsdf_pdf[bounced] = bs.pdf
            prev_bsdf_delta[bounced] = mi.has_flag(bs.sampled_type, mi.BSDFFlags.Delta)
            prev_sampled_lights[bounced] = sampled_lights
            prev_glints[bounced] = glints

            # ------------- Splitting and roulette at the first bounce -------------
            # floor(split) branches, one more with the chance of its fraction, each
            # weighed 1 / split; the vertex is kept for the branches after this one
            if dr.hint(factors is not None, mode="scalar"):
                starts = first_bounce & active_next & ~resumed
                count = mi.UInt32(dr.floor(split))
                count[starts & (sampler.next_1d() < split - mi.Float(count))] += 1
                branches[starts] = dr.select(count > 0, count - 1, 0)
                active_next &= ~starts | (count > 0)
                β[first_bounce] *= dr.rcp(split)
                first_si[starts] = si
                first_on_sphere[starts] = on_sphere
                first_exits[starts] = exits
                first_slot[starts] = slot
                first_glints[starts] = glints
                if dr.hint(learn, mode="scalar"):
                    branch_start[first_bounce] = mi.luminance(L)
            head &= passing
            resumed = mi.Bool(False)

            # ---------------------- Russian roulette ----------------------
            depth[bounced] += 1
            β_max = dr.max(β)
            rr_prob = dr.minimum(β_max * dr.square(η), 0.95)
            rr_active = bounced & (depth >= self.rr_depth)
            β[rr_active] *= dr.rcp(rr_prob)
            rr_continue = sampler.next_1d() < rr_prob
            active = (active_next | passing) & (~rr_active | rr_continue) & (β_max != 0)

            # ------------------------- Next hit ---------------------------
            si, on_sphere, exits, slot = self.intersect(scene, ray, inside, active)

            # ------ A branch ended: the next one starts from the first bounce ------
            if dr.hint(factors is not None, mode="scalar"):
                if dr.hint(learn, mode="scalar"):
                    branch_vertices[active & ~head] += 1
                    ended = ~active & ~head & (branch_index < 2)
                    value = mi.luminance(L) - branch_start
                    second = ended & (branch_index == 1)
                    branch_spread[second] = dr.square(value - first_branch)
                    branch_product[second] = value * first_branch
                    first_branch[ended & (branch_index == 0)] = value
                    branch_index[ended] += 1
                    branch_start[ended] = mi.luminance(L)
                again = ~active & ~head & (branches > 0)
                branches[again] -= 1
                si[again] = first_si
                on_sphere[again] = first_on_sphere
                exits[again] = first_exits
                slot[again] = first_slot
                inside[again] = first_inside
                β[again] = 1
                η[again] = 1
                depth[again] = 0
                head |= again
                resumed |= again
                active |= again
            bsdf = self.bsdf(si, on_sphere, ray)

        statistics = ([branch_spread, branch_product, shadow_spread, branch_vertices]
                      if learn else [])
        return L, valid, [aov_values[name] for name in self.aov_names()], statistics

mi.register_integrator(INTEGRATOR_PLUGIN, lambda props: HolorenderPathIntegrator(props))
