"""holorender against OVITO on the same LAMMPS dumps: read time, time to a 640x480 still at
16 samples per pixel, and peak memory, at 100k and 1M atoms, side by side in one run.

The dumps (made once, kept in ``--cache``): one timestep of N atoms of 3 types at random
positions in a cubic periodic box of number density 0.8, columns ``id type x y z``, the
positions at full double precision (the shortest decimals that read back exactly: 66 MB at
1M atoms, as LAMMPS writes with ``dump_modify format float %.17g``). Every measurement runs in a fresh
process of its own, so each peak memory (the process' maximum resident set) is that side's
alone:

* read: holorender's reader of the file (``formats.format_of(path).read(path)[0]``, the
  frame parsed) against OVITO's ``import_file(path).compute()``; the first read in the
  process (``cold``: lazy imports and page cache as they come) and the best of
  ``--repeats`` more (``warm``);
* still (``--render``): ``holorender.render(path, width=640, height=480, spp=16)`` end to end
  (read, spheres, scene build, kernels, passes) against OVITO's ``import_file`` +
  ``Viewport.render_image`` of the same size with ``TachyonRenderer(antialiasing_samples=16)``
  and ``OSPRayRenderer(samples_per_pixel=16, refinement_iterations=1)``; the images are
  saved side by side as ``stills_<N>.png`` in ``--out``. Every particle has the radius
  :data:`RADIUS`, 0.5, on both sides, given to OVITO too (OVITO 3.17's own default is 1.2,
  spheres that overlap in these boxes; holorender's for particles of types alone, half the
  median nearest-neighbour distance, is 0.28). The cameras and lights are each program's
  own: the same spheres, not the same image. Beside them, holorender under the studio light
  and the sphere framing, what a box got before it had the box look (``holorender
  (studio)``), as the baseline of the legibility figures;
* legibility (with ``--render``): each still's mean luminance (Rec. 709 weights on the sRGB
  values) over the box's pixels, those not the white background, and the share of the frame
  they fill (:func:`holorender.renderer.film.subject_brightness`), for every engine from its
  image of the same run.

Run from the repository root::

    python benchmarks/bench_science.py                       # holorender's side alone
    python benchmarks/bench_science.py --ovito ~/ovito-venv/bin/python --render

OVITO pins its own libraries: install it in a virtual environment of its own and name its
Python (``--ovito`` or ``$HOLORENDER_OVITO``)::

    python3 -m venv ~/ovito-venv && ~/ovito-venv/bin/pip install ovito

Its renderers need a Vulkan loader even to render in software (Debian:
``apt-get install libvulkan1 mesa-vulkan-drivers``). Timings on a shared machine are noisy:
run it twice and compare the runs.
"""

from __future__ import annotations

import argparse
import compileall
import functools
import json
import os
import re
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DENSITY = 0.8
WIDTH, HEIGHT, SPP = 640, 480, 16
RADIUS = 0.5  # every particle's radius, on both sides: the same spheres
# what a box of atoms got before the box look (holorender.app.scene.KIND_DEFAULTS)
STUDIO_LOOK = {"lighting": "studio", "framing": "sphere"}


def make_dump(path: Path, n: int, seed: int = 0, frames: int = 1, step: float = 0.05) -> Path:
    """Write the benchmark dump of ``n`` atoms to ``path`` once (kept if it is there):
    ``frames`` timesteps, the atoms moving by a random step of ``step`` between them."""
    import numpy as np

    from holorender.formats.base import format_rows

    if path.exists():
        return path
    rng = np.random.default_rng(seed)
    side = (n / DENSITY) ** (1 / 3)
    positions = rng.uniform(0, side, (n, 3))
    types = rng.integers(1, 4, n)
    prefix = np.char.add(np.char.add(np.arange(1, n + 1).astype("S"), b" "),
                         np.char.add(types.astype("S"), b" "))
    part = path.with_suffix(".part")
    with open(part, "wb") as f:
        for timestep in range(frames):
            f.write((f"ITEM: TIMESTEP\n{timestep}\nITEM: NUMBER OF ATOMS\n{n}\n"
                     "ITEM: BOX BOUNDS pp pp pp\n" + f"0 {side!r}\n" * 3
                     + "ITEM: ATOMS id type x y z\n").encode())
            chunk = 1 << 17
            for start in range(0, n, chunk):  # whole chunks of lines at a time, in C
                end = min(n, start + chunk)
                xyz = b"".join(bytes(c) for c in format_rows(positions[start:end])).split(b"\n")
                f.write(b"\n".join(np.char.add(prefix[start:end], np.array(xyz[:-1])).tolist())
                        + b"\n")
            positions = (positions + rng.normal(0, step, positions.shape)) % side
    part.replace(path)
    return path


# --------------------------------------------------------------------------- the workers
def peak_mb() -> float:
    """This process' peak resident memory, MB (Linux reports kB)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def holorender_read(job: dict) -> dict:
    from holorender import formats

    path = job["path"]
    times, count = [], 0
    for _ in range(1 + job["repeats"]):
        start = time.perf_counter()
        count = len(formats.format_of(path).read(path)[0])  # one frame held at a time
        times.append(time.perf_counter() - start)
    return {"cold": times[0], "warm": min(times[1:] or times), "atoms": count,
            "peak_mb": peak_mb()}


def ovito_read(job: dict) -> dict:
    from ovito.io import import_file

    times, count = [], 0
    for _ in range(1 + job["repeats"]):
        start = time.perf_counter()
        count = import_file(job["path"]).compute().particles.count
        times.append(time.perf_counter() - start)
    return {"cold": times[0], "warm": min(times[1:] or times), "atoms": count,
            "peak_mb": peak_mb()}


def holorender_still(job: dict) -> dict:
    import holorender

    start = time.perf_counter()
    result = holorender.render(job["path"], width=WIDTH, height=HEIGHT, spp=SPP,
                               atom_radius=RADIUS, progress=False, **job.get("look", {}))
    # (the image written, as OVITO's render_image writes its own)
    holorender.save_image(job["image"], result.rgb, result.alpha, exposure=result.exposure)
    return {"seconds": time.perf_counter() - start, "peak_mb": peak_mb()}


def ovito_scene(job: dict):
    """In OVITO's Python: ``(renderer, pipeline, viewport)`` for ``job["path"]``, the file
    imported and in the scene, the viewport framed on it; ``job["renderer"]`` is
    ``tachyon`` or ``ospray``, at :data:`SPP` samples."""
    from ovito.io import import_file
    from ovito.vis import OSPRayRenderer, TachyonRenderer, Viewport

    renderer = (TachyonRenderer(antialiasing_samples=SPP) if job["renderer"] == "tachyon"
                else OSPRayRenderer(samples_per_pixel=SPP, refinement_iterations=1))
    pipeline = import_file(job["path"])
    pipeline.source.data.particles.vis.radius = RADIUS
    pipeline.add_to_scene()
    viewport = Viewport(type=Viewport.Type.Perspective, camera_dir=(-1, -1, -1))
    viewport.zoom_all((WIDTH, HEIGHT))
    return renderer, pipeline, viewport


def ovito_still(job: dict) -> dict:
    start = time.perf_counter()
    renderer, _, viewport = ovito_scene(job)
    viewport.render_image(size=(WIDTH, HEIGHT), filename=job["image"], renderer=renderer)
    return {"seconds": time.perf_counter() - start, "peak_mb": peak_mb()}


WORKERS = {"holorender_read": holorender_read, "ovito_read": ovito_read,
           "holorender_still": holorender_still, "ovito_still": ovito_still}


def answer(job: str, workers: dict) -> int:
    """Run the worker a ``--worker`` job (JSON) names, in this process, printing its result
    as :func:`run` reads it."""
    job = json.loads(job)
    print("RESULT " + json.dumps(workers[job["worker"]](job)), flush=True)
    return 0


@functools.cache
def compile_bytecode() -> None:
    """holorender's modules compiled to bytecode, as ``pip install`` leaves a package (and
    left OVITO's, NumPy's and Mitsuba's): a source tree run under PYTHONDONTWRITEBYTECODE=1
    (this machine's environment) compiled every module at every start, 0.06 s of a 1M-atom
    dump's 0.66 s to spheres, counted to holorender alone."""
    compileall.compile_dir(ROOT / "holorender", quiet=1)


def run(python: str, job: dict, script: str = __file__) -> dict:
    """Run one worker of ``script`` (this file, or another benchmark's that keeps its workers
    the same way) in a fresh ``python`` process; its result, or ``{"error": ...}``."""
    env = None
    if python == sys.executable:  # holorender's side
        compile_bytecode()
        env = {**os.environ, "PYTHONPATH": str(ROOT)}
    done = subprocess.run([python, script, "--worker", json.dumps(job)], capture_output=True,
                          text=True, check=False, env=env)
    for line in done.stdout.splitlines():
        if line.startswith("RESULT "):
            return json.loads(line[len("RESULT "):])
    tail = (done.stderr.strip().splitlines() or ["(no output)"])[-1]
    return {"error": f"exit status {done.returncode}: {tail}"}


# --------------------------------------------------------------------------- the report
def measure_reads(args, dumps) -> None:
    print(f"read one frame, seconds (cold = first in the process; warm = best of "
          f"{args.repeats} more); peak RSS MB")
    print(f"{'atoms':>9} {'MB':>6} | {'holorender cold':>15} {'warm':>6} {'RSS':>6} | "
          f"{'OVITO cold':>10} {'warm':>6} {'RSS':>6} | {'warm ratio':>10}")
    for n, path in dumps:
        job = {"path": str(path), "repeats": args.repeats}
        ours = run(sys.executable, {**job, "worker": "holorender_read"})
        theirs = run(args.ovito, {**job, "worker": "ovito_read"}) if args.ovito else None
        line = f"{n:>9,} {path.stat().st_size / 1e6:>6.1f} | " + cells(ours, 15)
        if theirs is not None:
            line += " | " + cells(theirs, 10)
            if "error" not in ours and "error" not in theirs:
                line += f" | {ours['warm'] / theirs['warm']:>9.2f}x"
        print(line, flush=True)


def cells(result: dict, width: int) -> str:
    if "error" in result:
        return result["error"]
    return f"{result['cold']:>{width}.3f} {result['warm']:>6.3f} {result['peak_mb']:>6.0f}"


def measure_stills(args, dumps) -> None:
    import numpy as np
    from PIL import Image

    from holorender.renderer.film import subject_brightness

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    print(f"\n{WIDTH}x{HEIGHT} still at {SPP} spp, end to end (read included): seconds, "
          "peak RSS MB")
    sides = [("holorender", sys.executable, {"worker": "holorender_still"}),
             ("holorender (studio)", sys.executable,
              {"worker": "holorender_still", "look": STUDIO_LOOK})]
    if args.ovito:
        sides += [(f"OVITO {r}", args.ovito, {"worker": "ovito_still", "renderer": r})
                  for r in ("tachyon", "ospray")]
    for n, path in dumps:
        images, cells_, legible = [], [], []
        for label, python, job in sides:
            image = out / f"{re.sub(r'[^a-z]+', '_', label.lower()).strip('_')}_{n}.png"
            image.unlink(missing_ok=True)  # (a failed side leaves no old image behind)
            result = run(python, {**job, "path": str(path), "image": str(image)})
            cells_.append(f"{label} {result['error']}" if "error" in result else
                          f"{label} {result['seconds']:.2f} s {result['peak_mb']:.0f} MB")
            if image.exists():
                rgb = Image.open(image).convert("RGB")
                luminance, fill = subject_brightness(np.asarray(rgb) / 255.0)
                legible.append(f"{label} {luminance:.3f} {100 * fill:.1f} %")
                if label != "holorender (studio)":  # (the figure shows today's look)
                    images.append(rgb)
        print(f"{n:>9,}: " + " | ".join(cells_), flush=True)
        print(f"{'':>9}  mean luminance, fill: " + " | ".join(legible), flush=True)
        if images:
            row = Image.new("RGB", (sum(i.width for i in images), max(i.height for i in images)))
            for k, image in enumerate(images):
                row.paste(image, (sum(i.width for i in images[:k]), 0))
            row.save(out / f"stills_{n}.png")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[100_000, 1_000_000])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--ovito", default=os.environ.get("HOLORENDER_OVITO"),
                        help="Python of a virtual environment with ovito")
    parser.add_argument("--render", action="store_true",
                        help="also the 640x480 stills at 16 spp and their peak memory")
    parser.add_argument("--cache", default=os.path.join(tempfile.gettempdir(),
                                                        "holorender_bench_science"),
                        help="folder the dumps are made in once and kept")
    parser.add_argument("--out", help="folder for the stills (default: the cache)")
    parser.add_argument("--worker", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.worker:
        return answer(args.worker, WORKERS)
    sys.path.insert(0, str(ROOT))
    cache = Path(args.cache)
    cache.mkdir(parents=True, exist_ok=True)
    args.out = args.out or str(cache)
    dumps = [(n, make_dump(cache / f"random_{n}.dump", n)) for n in args.sizes]
    measure_reads(args, dumps)
    if args.render:
        measure_stills(args, dumps)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
