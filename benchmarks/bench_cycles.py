"""holorender against Blender's Cycles on one sphere scene: time per sample, end to end, and
equal-quality efficiency, side by side in one run.

The scene (the same in both engines): N random spheres in [-1, 1]^3 of radius 0.6 / cbrt(N),
random colors, matte; a camera at (0, 0.5, 5) looking at the origin with a 40-degree
horizontal field of view; a sun of irradiance 2 shining along (-1, -1, -1) and an even sky of
radiance 0.3 (holorender's ``sun`` lighting); a diffuse floor of albedo 0.5 under the lowest
sphere. holorender ``max_depth`` 4 = Cycles ``max_bounces`` 2 (both: direct light at three
path vertices). Cycles: CPU, points from geometry nodes' Mesh to Points, a box pixel filter
(as holorender's), denoising off. Both clamp indirect light at 10, each engine's default.

Quality is the relative MSE, ``mean((x - r)^2 / (r^2 + 0.01))`` over pixels and channels,
against each engine's own render at ``--reference-spp`` (1024); efficiency is
``1 / (relMSE x seconds)``, the seconds those of sampling (the scene built and, for
holorender, its kernels compiled: each engine's warm render time). End to end: a fresh
scene at 64 spp, build and compilation included (holorender: in a fresh process, its kernel
cache empty), and each engine's peak memory (its process's high-water mark). With adaptive
sampling each engine stops pixels by its own noise threshold (``--thresholds``; the spp then
a cap), and the table also gives the 95th percentile of the per-pixel relative error, which
adaptive sampling evens out and an MSE does not reward.

Run from the repository root::

    python benchmarks/bench_cycles.py          # 100k and 1M spheres, ~30 min on 2 cores
    python benchmarks/bench_cycles.py --sizes 100000 --spp 16 64 --reference-spp 256
    python benchmarks/bench_cycles.py --sizes 100000 1000000 10000000 --spp 16 64 --thresholds
                                               # no adaptive cases, up to 10M: ~25 min

Cycles comes from Blender's ``bpy`` wheel, which pins its own NumPy: install it in a
virtual environment of its own and name its Python::

    python3 -m venv ~/bpy-venv && ~/bpy-venv/bin/pip install bpy==5.0.1
    python benchmarks/bench_cycles.py --bpy ~/bpy-venv/bin/python

Without ``--bpy`` (or ``$HOLORENDER_BPY``) it prints holorender's side alone. Reference
renders are kept in ``--cache`` (a temporary folder by default) by their settings.
``--profile`` prints instead where the time of one of holorender's passes goes, and
``--ablations`` what each of its choices gives (each undone in turn, in the same run).
"""

from __future__ import annotations

import argparse
import functools
import hashlib
import json
import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CAMERA = (0.0, 0.5, 5.0)
HORIZONTAL_FOV = 40.0
MAX_DEPTH = 4          # holorender; Cycles max_bounces = MAX_DEPTH - 2
RELATIVE_EPSILON = 0.01


def scene_spheres(n: int, seed: int = 0):
    """``(centers (N, 3), radius, colors (N, 3))`` of the benchmark scene, y up."""
    import numpy as np

    rng = np.random.default_rng(seed)
    return (rng.uniform(-1, 1, (n, 3)), 0.6 / n ** (1 / 3), rng.uniform(0.05, 0.95, (n, 3)))


def vertical_fov(width: int, height: int) -> float:
    """holorender's field of view (of the smaller side) for the scene's horizontal one."""
    small, large = sorted((width, height))
    return math.degrees(2 * math.atan(math.tan(math.radians(HORIZONTAL_FOV) / 2) * small / large))


# --------------------------------------------------------------------------- Cycles (in bpy)
def cycles_worker(job: dict) -> None:
    """In Blender's Python: build the scene, render each of ``job["renders"]`` to an EXR,
    print one JSON line per render (``{"path", "seconds", ...}``)."""
    import bpy
    import numpy as np
    from mathutils import Vector

    centers, radius, colors = scene_spheres(job["n"], job["seed"])
    to_z_up = lambda p: (p[0], -p[2], p[1])  # noqa: E731 -- holorender's y-up to Blender's z-up
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    scene.render.engine = "CYCLES"
    cycles = scene.cycles
    cycles.device = "CPU"
    cycles.use_denoising = False
    cycles.max_bounces = MAX_DEPTH - 2
    cycles.diffuse_bounces = cycles.glossy_bounces = MAX_DEPTH - 2
    cycles.transmission_bounces = cycles.volume_bounces = cycles.transparent_max_bounces = 0
    cycles.pixel_filter_type = "BOX"
    cycles.filter_width = 1.0
    scene.render.use_persistent_data = True  # the BVH is built once, for the first render
    scene.render.resolution_x, scene.render.resolution_y = job["width"], job["height"]
    scene.render.resolution_percentage = 100
    scene.render.image_settings.file_format = "OPEN_EXR"
    scene.render.image_settings.color_depth = "32"
    scene.render.image_settings.color_mode = "RGB"

    # the spheres: a mesh of their centers, made points by geometry nodes
    mesh = bpy.data.meshes.new("centers")
    mesh.vertices.add(len(centers))
    mesh.vertices.foreach_set("co", np.column_stack([centers[:, 0], -centers[:, 2],
                                                     centers[:, 1]]).astype(np.float32).ravel())
    # (a vector attribute: Cycles reads a color attribute of points as black)
    attribute = mesh.attributes.new("rgb", "FLOAT_VECTOR", "POINT")
    attribute.data.foreach_set("vector", colors.astype(np.float32).ravel())
    material = bpy.data.materials.new("spheres")
    material.use_nodes = True
    nodes, links = material.node_tree.nodes, material.node_tree.links
    nodes.clear()
    color = nodes.new("ShaderNodeAttribute")
    color.attribute_name, color.attribute_type = "rgb", "GEOMETRY"
    diffuse = nodes.new("ShaderNodeBsdfDiffuse")
    output = nodes.new("ShaderNodeOutputMaterial")
    links.new(color.outputs["Vector"], diffuse.inputs["Color"])
    links.new(diffuse.outputs["BSDF"], output.inputs["Surface"])
    tree = bpy.data.node_groups.new("points", "GeometryNodeTree")
    tree.interface.new_socket("Geometry", in_out="INPUT", socket_type="NodeSocketGeometry")
    tree.interface.new_socket("Geometry", in_out="OUTPUT", socket_type="NodeSocketGeometry")
    group_in, group_out = tree.nodes.new("NodeGroupInput"), tree.nodes.new("NodeGroupOutput")
    points = tree.nodes.new("GeometryNodeMeshToPoints")
    points.inputs["Radius"].default_value = radius
    set_material = tree.nodes.new("GeometryNodeSetMaterial")
    set_material.inputs["Material"].default_value = material
    tree.links.new(group_in.outputs[0], points.inputs["Mesh"])
    tree.links.new(points.outputs["Points"], set_material.inputs["Geometry"])
    tree.links.new(set_material.outputs["Geometry"], group_out.inputs[0])
    spheres = bpy.data.objects.new("spheres", mesh)
    spheres.modifiers.new("points", "NODES").node_group = tree
    scene.collection.objects.link(spheres)

    # the floor under the lowest sphere, grey
    floor_mesh = bpy.data.meshes.new("floor")
    size, height = 1e4, float((centers[:, 1] - radius).min())
    floor_mesh.from_pydata([(-size, -size, height), (size, -size, height), (size, size, height),
                            (-size, size, height)], [], [(0, 1, 2, 3)])
    grey = bpy.data.materials.new("floor")
    grey.use_nodes = True
    grey.node_tree.nodes["Principled BSDF"].inputs["Base Color"].default_value = (0.5, 0.5, 0.5, 1)
    grey.node_tree.nodes["Principled BSDF"].inputs["Roughness"].default_value = 1.0
    grey.node_tree.nodes["Principled BSDF"].inputs["Specular IOR Level"].default_value = 0.0
    floor_mesh.materials.append(grey)
    scene.collection.objects.link(bpy.data.objects.new("floor", floor_mesh))

    # the sun along (-1, -1, -1) (y up), a delta light; the sky even
    sun = bpy.data.lights.new("sun", "SUN")
    sun.energy, sun.angle = 2.0, 0.0
    sun_object = bpy.data.objects.new("sun", sun)
    sun_object.rotation_euler = Vector(to_z_up((-1, -1, -1))).to_track_quat("-Z", "Y").to_euler()
    scene.collection.objects.link(sun_object)
    world = bpy.data.worlds.new("sky")
    world.use_nodes = True
    world.node_tree.nodes["Background"].inputs["Color"].default_value = (0.3, 0.3, 0.3, 1)
    world.node_tree.nodes["Background"].inputs["Strength"].default_value = 1.0
    scene.world = world

    camera = bpy.data.cameras.new("camera")
    camera.sensor_fit, camera.angle = "HORIZONTAL", math.radians(HORIZONTAL_FOV)
    camera_object = bpy.data.objects.new("camera", camera)
    camera_object.location = to_z_up(CAMERA)
    camera_object.rotation_euler = (-Vector(to_z_up(CAMERA))).to_track_quat("-Z", "Y").to_euler()
    scene.collection.objects.link(camera_object)
    scene.camera = camera_object

    for render in job["renders"]:
        cycles.samples = render["spp"]
        cycles.seed = render["seed"]
        cycles.use_adaptive_sampling = render.get("threshold") is not None
        if cycles.use_adaptive_sampling:
            cycles.adaptive_threshold = render["threshold"]
            cycles.adaptive_min_samples = render.get("min_spp", 0)
        scene.render.filepath = render["path"]
        start = time.perf_counter()
        bpy.ops.render.render(write_still=True)
        print("CYCLES " + json.dumps({**render, "seconds": time.perf_counter() - start}),
              flush=True)
    print("CYCLES " + json.dumps({"peak_mib": peak_mib()}), flush=True)


def run_cycles(python: str, n: int, width: int, height: int, renders: list[dict]) -> list[dict]:
    """Run :func:`cycles_worker` in Blender's Python; the renders with their seconds, then
    ``{"peak_mib"}``, the worker's peak memory."""
    job = {"n": n, "seed": 0, "width": width, "height": height, "renders": renders}
    done = subprocess.run([python, __file__, "--cycles-worker", json.dumps(job)],
                          capture_output=True, text=True, check=False)
    results = [json.loads(line[len("CYCLES "):]) for line in done.stdout.splitlines()
               if line.startswith("CYCLES ")]
    if done.returncode != 0 or len(results) != len(renders) + 1:
        raise RuntimeError(f"Cycles failed (exit status {done.returncode}): "
                           f"{done.stderr.strip()[-2000:]}")
    return results


def peak_mib() -> float:
    """This process's peak resident memory, MiB."""
    import resource

    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


# --------------------------------------------------------------------------- holorender
def e2e_worker(job: dict) -> None:
    """In a fresh process (an empty kernel cache): build the scene, render it at 64 spp,
    print ``{"seconds", "peak_mib"}``."""
    from holorender.renderer.passes import Renderer

    start = time.perf_counter()
    Renderer(holorender_spheres(job["n"]),
             holorender_settings(job["width"], job["height"], spp=64)).render(progress=False)
    print("E2E " + json.dumps({"seconds": time.perf_counter() - start,
                               "peak_mib": peak_mib()}), flush=True)


def run_e2e(n: int, width: int, height: int) -> dict:
    """:func:`e2e_worker` in a fresh process: holorender's end to end and peak memory."""
    from bench_science import compile_bytecode  # (benchmarks/ is on a script's path)

    compile_bytecode()  # as pip installs it
    job = {"n": n, "width": width, "height": height}
    done = subprocess.run([sys.executable, __file__, "--e2e-worker", json.dumps(job)],
                          capture_output=True, text=True, check=False)
    lines = [line for line in done.stdout.splitlines() if line.startswith("E2E ")]
    if done.returncode != 0 or not lines:
        raise RuntimeError(f"holorender failed (exit status {done.returncode}): "
                           f"{done.stderr.strip()[-2000:]}")
    return json.loads(lines[0][len("E2E "):])


def holorender_settings(width: int, height: int, **changes):
    from holorender.core.config import RenderSettings

    return RenderSettings(width=width, height=height, max_depth=MAX_DEPTH, lighting="sun",
                          look_from=CAMERA, look_at=(0, 0, 0), azimuth=0.0,
                          fov=vertical_fov(width, height)).replace(**changes)


def holorender_spheres(n: int):
    import numpy as np

    from holorender.core.spheres import SphereSet

    centers, radius, colors = scene_spheres(n)
    return SphereSet(centers, np.full(n, radius), colors)


# --------------------------------------------------------------------------- figures
def relative_mse(image, reference) -> float:
    import numpy as np

    image, reference = np.asarray(image, np.float64), np.asarray(reference, np.float64)
    return float(np.mean(np.square(image - reference) / (np.square(reference) + RELATIVE_EPSILON)))


def relative_error_p95(image, reference) -> float:
    """The 95th percentile of the per-pixel relative error of luminance."""
    import numpy as np

    weights = np.array([0.2126, 0.7152, 0.0722])
    x, r = np.asarray(image, np.float64) @ weights, np.asarray(reference, np.float64) @ weights
    return float(np.percentile(np.abs(x - r) / (r + math.sqrt(RELATIVE_EPSILON)), 95))


def cached(cache: Path, key: dict, make):
    """``make()`` (an image array), kept in ``cache`` by ``key``."""
    import numpy as np

    digest = hashlib.sha1(json.dumps(key, sort_keys=True).encode()).hexdigest()[:16]
    path = cache / f"{digest}.npy"
    if path.is_file():
        return np.load(path)
    image = make()
    np.save(path, image)
    return image


def reference_render(args, n: int, spheres, settings):
    """holorender's own ``--reference-spp`` render of the scene (kept in ``--cache``)."""
    import holorender
    from holorender.renderer.passes import Renderer

    renderer = Renderer(spheres, settings.replace(spp=args.reference_spp))
    return cached(Path(args.cache), {"engine": "holorender", "n": n, "w": args.width,
                                     "h": args.height, "spp": args.reference_spp,
                                     "version": holorender.__version__, "code": code_key()},
                  lambda: renderer.render(seed=12345, progress=False).rgb)


def measure(args) -> None:
    import numpy as np

    from holorender.renderer.film import read_exr
    from holorender.renderer.passes import Renderer

    cases = [(spp, None) for spp in args.spp] + [(args.adaptive_spp, t) for t in args.thresholds]
    rows = []
    for n in args.sizes:
        spheres = holorender_spheres(n)
        settings = holorender_settings(args.width, args.height, spp=64)
        e2e = run_e2e(n, args.width, args.height)  # a fresh scene in a fresh process
        reference = reference_render(args, n, spheres, settings)
        ours = {}
        for spp, threshold in cases:
            changes = {"spp": spp, "noise_threshold": threshold}
            renderer = Renderer(spheres, settings.replace(**changes))
            renderer.render(seed=99, progress=False)  # warm: the kernels compiled
            runs = []
            for seed in range(1, args.seeds + 1):
                result = renderer.render(seed=seed, progress=False)
                runs.append((result.seconds, relative_mse(result.rgb, reference),
                             relative_error_p95(result.rgb, reference),
                             float(result.samples.mean())))
            ours[spp, threshold] = np.mean(runs, axis=0)
        theirs = {}
        cycles_e2e = None
        if args.bpy:
            with tempfile.TemporaryDirectory(prefix="bench_cycles_exr_") as folder:
                renders = [{"spp": 64, "seed": 0, "path": f"{folder}/e2e.exr"}]  # builds the BVH
                renders.append({"spp": args.reference_spp, "seed": 12345,
                                "path": f"{folder}/ref.exr"})
                for spp, threshold in cases:
                    for seed in range(1, args.seeds + 1):
                        renders.append({"spp": spp, "seed": seed, "threshold": threshold,
                                        "min_spp": args.min_spp,
                                        "path": f"{folder}/{spp}-{threshold}-{seed}.exr"})
                *done, cycles_peak = run_cycles(args.bpy, n, args.width, args.height, renders)
                cycles_e2e = {"seconds": done[0]["seconds"], **cycles_peak}
                cycles_reference = read_exr(done[1]["path"])["rgb"]
                for spp, threshold in cases:
                    runs = [r for r in done[2:] if r["spp"] == spp and r["threshold"] == threshold]
                    images = [(r["seconds"], read_exr(r["path"])["rgb"]) for r in runs]
                    theirs[spp, threshold] = np.mean(
                        [(seconds, relative_mse(image, cycles_reference),
                          relative_error_p95(image, cycles_reference), spp)
                         for seconds, image in images], axis=0)
        rows.append((n, e2e, cycles_e2e, ours, theirs))
        report(args, rows)


def code_key() -> str:
    """A hash of holorender's sources, so that a cached reference is of today's renderer."""
    h = hashlib.sha1()
    for path in sorted((ROOT / "holorender").rglob("*.py")):
        h.update(path.read_bytes())
    return h.hexdigest()[:12]


def report(args, rows) -> None:
    print(f"\nholorender vs Cycles: {args.width}x{args.height}, sun and sky, matte, depth "
          f"{MAX_DEPTH} (Cycles max_bounces {MAX_DEPTH - 2}), relMSE against each engine's "
          f"own {args.reference_spp}-spp render, mean of {args.seeds} seeds; efficiency = "
          "1 / (relMSE x seconds)")
    head = (f"{'N':>9} {'case':>14} | {'hr s':>7} {'hr s/spp':>8} {'hr relMSE':>9} {'hr p95':>6} "
            f"{'hr eff':>7} | {'cy s':>7} {'cy s/spp':>8} {'cy relMSE':>9} {'cy p95':>6} "
            f"{'cy eff':>7} | {'hr/cy':>5}")
    print(head)
    print("-" * len(head))
    for n, e2e, cycles_e2e, ours, theirs in rows:
        for (spp, threshold), (seconds, error, p95, mean_spp) in ours.items():
            case = f"{spp} spp" if threshold is None else f"T={threshold:g} ({mean_spp:.0f})"
            ours_eff = 1 / (error * seconds)
            line = (f"{n:>9,} {case:>14} | {seconds:7.2f} {seconds / mean_spp:8.4f} {error:9.3e} "
                    f"{p95:6.3f} {ours_eff:7.1f} |")
            if (spp, threshold) in theirs:
                cs, ce, cp, _ = theirs[spp, threshold]
                line += (f" {cs:7.2f} {cs / spp if threshold is None else math.nan:8.4f} "
                         f"{ce:9.3e} {cp:6.3f} {1 / (ce * cs):7.1f} | {ours_eff * ce * cs:5.2f}")
            print(line)
        print(f"{n:>9,} {'end to end':>14} | {e2e['seconds']:7.2f} s (64 spp, build and "
              f"compile), peak {e2e['peak_mib']:,.0f} MiB"
              + (f"  | Cycles {cycles_e2e['seconds']:.2f} s (64 spp, BVH included), peak "
                 f"{cycles_e2e['peak_mib']:,.0f} MiB (all its renders)" if cycles_e2e else ""))
    sys.stdout.flush()


def profile(args) -> None:
    """Where a pass's time goes (holorender alone): one pass of 16 spp over every pixel,
    warm, best of 3, for paths cut shorter and shorter, with and without the AOVs; and the
    share of the wall time the kernels themselves ran (the rest: Python, tracing the
    kernel, launching it)."""
    import drjit as dr
    import numpy as np

    from holorender.renderer.passes import Pass, Renderer

    count = 16
    print(f"\nwhere a pass goes: {args.width}x{args.height}, {count} spp, best of 3, seconds "
          "per sample per pixel")
    print(f"{'N':>9} {'case':>34} | {'s/spp':>7} {'kernels':>7}")
    for n in args.sizes:
        spheres = holorender_spheres(n)
        pixels = np.arange(args.width * args.height, dtype=np.uint32)
        cases = [(f"max_depth {d}" + (" (as benchmarked)" if d == MAX_DEPTH else ""), d, False)
                 for d in (MAX_DEPTH, 3, 2, 1)] + [(f"max_depth {MAX_DEPTH} with AOVs",
                                                    MAX_DEPTH, True)]
        for label, depth, aovs in cases:
            renderer = Renderer(spheres, holorender_settings(args.width, args.height, spp=count,
                                                             max_depth=depth))
            renderer.trace(Pass(0, 0, count, 1, pixels), aovs)  # compiles
            best = (math.inf, 0.0)
            dr.set_flag(dr.JitFlag.KernelHistory, True)
            for seed in range(2, 5):
                dr.kernel_history()
                start = time.perf_counter()
                renderer.trace(Pass(0, 0, count, seed, pixels), aovs)
                wall = time.perf_counter() - start
                ran = sum(k.get("execution_time", 0.0) for k in dr.kernel_history()) / 1000
                best = min(best, (wall, ran))
            dr.set_flag(dr.JitFlag.KernelHistory, False)
            print(f"{n:>9,} {label:>34} | {best[0] / count:7.4f} {best[1] / best[0]:7.0%}")
        sys.stdout.flush()


def ablations(args) -> None:
    """What each of holorender's choices gives (holorender alone): at ``--spp``'s first
    count, time per sample, relMSE against holorender's reference render (as in the main
    table) and efficiency, with each choice undone in turn, all in this run."""
    import numpy as np

    from holorender.renderer import lights
    from holorender.renderer.passes import Renderer, pass_seed

    spp = args.spp[0]
    undo = {
        "as it ships": {},
        "every light 1 shadow-ray share": {"weights": 1.0},
        "independent samples": {"sampler": "independent"},
        "a fresh pattern each pass": {"fresh_pattern": True},
        "one shadow ray and branch -> learned per pixel": {"splitting": "learned"},
        "multijitter -> Owen-scrambled Sobol'": {"sampler": "sobol"},
        "AOVs written": {"aovs": True},
        "Russian roulette from depth 1": {"rr_depth": 1},
        "Russian roulette from depth 2": {"rr_depth": 2},
    }
    print(f"\nwhat each choice gives: {args.width}x{args.height}, {spp} spp, mean of "
          f"{args.seeds} seeds, relMSE against holorender's {args.reference_spp}-spp render")
    print(f"{'N':>9} {'case':>34} | {'s/spp':>7} {'relMSE':>9} {'eff':>7}")
    real_sky, real_weight = lights._sky, lights.sampling_weight
    for n in args.sizes:
        spheres = holorender_spheres(n)
        settings = holorender_settings(args.width, args.height, spp=spp)
        reference = reference_render(args, n, spheres, settings)
        for label, change in undo.items():
            if "weights" in change:  # Mitsuba's default: one share each
                lights._sky = lambda radiance: (real_sky(radiance)[0], change["weights"])
                lights.sampling_weight = lambda *a: change["weights"]
            try:
                renderer = Renderer(spheres, settings.replace(
                    sampler=change.get("sampler", settings.sampler),
                    splitting=change.get("splitting", settings.splitting)))
            finally:
                lights._sky, lights.sampling_weight = real_sky, real_weight
            if "rr_depth" in change:
                renderer.built.scene.integrator().rr_depth = change["rr_depth"]
            aovs = change.get("aovs", False)
            tracer = None
            if change.get("fresh_pattern"):  # each pass a pattern of its own samples
                tracer = functools.partial(fresh_pattern_pass, renderer.built.scene, pass_seed)
            renderer.render(seed=99, progress=False, aovs=aovs, tracer=tracer)  # warm
            runs = [renderer.render(seed=seed, progress=False, aovs=aovs, tracer=tracer)
                    for seed in range(1, args.seeds + 1)]
            seconds = float(np.mean([r.seconds for r in runs]))
            error = float(np.mean([relative_mse(r.rgb, reference) for r in runs]))
            print(f"{n:>9,} {label:>34} | {seconds / spp:7.4f} {error:9.3e} "
                  f"{1 / (error * seconds):7.1f}")
        sys.stdout.flush()


def fresh_pattern_pass(scene, pass_seed, work):
    """A pass's sums, its samples drawn from a pattern of their own, seeded by the pass (the
    pattern stops at the pass, as Mitsuba's samplers' do)."""
    return scene.integrator().trace(scene, work.pixels, 0, work.count, work.count,
                                    pass_seed(work.seed, work.index))


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[100_000, 1_000_000])
    parser.add_argument("--width", type=int, default=320)
    parser.add_argument("--height", type=int, default=240)
    parser.add_argument("--spp", type=int, nargs="+", default=[16, 64, 256])
    parser.add_argument("--reference-spp", type=int, default=1024)
    parser.add_argument("--seeds", type=int, default=2)
    parser.add_argument("--thresholds", type=float, nargs="*", default=[0.05, 0.02],
                        help="noise thresholds of the adaptive cases")
    parser.add_argument("--adaptive-spp", type=int, default=512,
                        help="the most samples a pixel gets in the adaptive cases")
    parser.add_argument("--min-spp", type=int, default=16)
    parser.add_argument("--bpy", default=os.environ.get("HOLORENDER_BPY"),
                        help="Python of a virtual environment with bpy (Blender as a module)")
    parser.add_argument("--cache", help="folder for the reference renders (kept between runs)")
    parser.add_argument("--profile", action="store_true",
                        help="instead: where a pass's time goes, holorender alone")
    parser.add_argument("--ablations", action="store_true",
                        help="instead: what each of holorender's choices gives, holorender "
                             "alone, at the first --spp")
    parser.add_argument("--cycles-worker", help=argparse.SUPPRESS)
    parser.add_argument("--e2e-worker", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.cycles_worker:
        cycles_worker(json.loads(args.cycles_worker))
        return 0
    os.environ["HOME"] = tempfile.mkdtemp(prefix="bench_cycles_home_")  # an empty kernel cache
    sys.path.insert(0, str(ROOT))
    if args.e2e_worker:
        e2e_worker(json.loads(args.e2e_worker))
        return 0
    args.cache = args.cache or tempfile.mkdtemp(prefix="bench_cycles_")
    Path(args.cache).mkdir(parents=True, exist_ok=True)
    (profile if args.profile else ablations if args.ablations else measure)(args)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
