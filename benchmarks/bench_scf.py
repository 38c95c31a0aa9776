"""How fast holorender reads and writes sphere files, against ``numpy.loadtxt``.

Run from the repository root::

    python benchmarks/bench_scf.py            # 1,000,000 spheres
    python benchmarks/bench_scf.py 200000     # another count

It writes a random scene to a temporary folder as .scf (text) and .ply (binary), times
``read_scf`` with the compiled parser (``holorender.formats._scfparse``, built by
``pip install -e .``) and with the NumPy fallback side by side with ``numpy.loadtxt`` on the
same file, and times the compiled parser alone (the file mapped and parsed to float32, no
checks, no SphereSet), ``write_scf`` and the PLY reader and writer; best of 3 each. It prints
a table and asserts nothing: timings depend on the machine (and on what else runs on it). The
speed-up column compares each reader with ``loadtxt`` reading the same scene from the .scf
file.
"""

from __future__ import annotations

import os
import sys
import tempfile
import time

import numpy as np

from holorender.formats import scf as scf_module
from holorender.formats.ply import read_ply_spheres, write_ply_spheres
from holorender.formats.scf import read_scf, write_scf
from holorender.spheres import SphereSet


def random_scene(n: int, seed: int = 0) -> SphereSet:
    """``n`` random spheres: centers in a 200-unit cloud, radii in [0.01, 1), random colors."""
    rng = np.random.default_rng(seed)
    return SphereSet(rng.normal(size=(n, 3)) * 100, rng.uniform(0.01, 1, n),
                     rng.uniform(0, 1, (n, 3)))


def best_time(fn, runs: int) -> float:
    """The fastest of ``runs`` calls of ``fn()``, in seconds."""
    times = []
    for _ in range(runs):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def main(argv: list[str] | None = None) -> None:
    argv = sys.argv[1:] if argv is None else argv
    n = int(argv[0]) if argv else 1_000_000
    spheres = random_scene(n)
    with tempfile.TemporaryDirectory() as folder:
        scf = os.path.join(folder, "bench.scf")
        ply = os.path.join(folder, "bench.ply")
        compiled = scf_module._scfparse
        rows = [("write_scf", scf, best_time(lambda: write_scf(scf, spheres), 1)),
                ("numpy.loadtxt", scf, best_time(lambda: np.loadtxt(scf), 3))]
        if compiled is not None:
            rows.append(("read_scf (C)", scf, best_time(lambda: read_scf(scf), 3)))
            rows.append(("  parse only (C)", scf, best_time(lambda: parse_only(scf), 3)))
        scf_module._scfparse = None
        try:
            rows.append(("read_scf (NumPy)", scf, best_time(lambda: read_scf(scf), 3)))
        finally:
            scf_module._scfparse = compiled
        rows += [("write_ply_spheres", ply, best_time(lambda: write_ply_spheres(ply, spheres), 3)),
                 ("read_ply_spheres", ply, best_time(lambda: read_ply_spheres(ply), 3))]
        loadtxt = rows[1][2]
        print(f"{'':18} {'spheres':>9} {'MB':>7} {'seconds':>8} {'M spheres/s':>11} "
              f"{'vs loadtxt':>10}")
        for label, path, seconds in rows:
            # a speed-up only means something for the readers: same scene, loaded into memory
            reader = "read" in label or "parse" in label or "loadtxt" in label
            speedup = f"{loadtxt / seconds:9.1f}x" if reader else f"{'-':>10}"
            print(f"{label:18} {n:9d} {os.path.getsize(path) / 1e6:7.1f} {seconds:8.3f} "
                  f"{n / seconds / 1e6:11.2f} {speedup}")
        if compiled is None:
            print("(holorender.formats._scfparse is not built: pip install -e . builds it)")


def parse_only(path) -> np.ndarray:
    """The compiled parser's part of read_scf: the file mapped and parsed to float32."""
    with scf_module._file_contents(path) as data, memoryview(data) as view:
        raw, bad = scf_module._scfparse.parse(view, float32=True)
    assert bad is None
    return np.frombuffer(raw, dtype=np.float32)


if __name__ == "__main__":
    main()
