"""How fast holorender reads and writes sphere files, beside baselines measured in the same run.

Run from the repository root::

    python benchmarks/bench_scf.py            # 1,000,000 spheres
    python benchmarks/bench_scf.py 200000     # another count

It writes a random scene to a temporary folder as .scf (text) and .ply (binary) and times,
best of 3 each:

* ``read_scf`` against ``numpy.loadtxt`` reading the same file (the baseline of a reader);
* ``write_scf`` (shortest round-trip decimals through orjson) against writing the same rows
  with Python's ``%.9g`` formatting (holorender's writer before, the baseline of a writer);
* the binary PLY reader and writer.

It prints a table and asserts nothing: timings depend on the machine (and on what else runs
on it). The last line says whether writing is as fast as reading.
"""

from __future__ import annotations

import os
import sys
import tempfile
import time

import numpy as np

from holorender.core.spheres import SphereSet
from holorender.formats.ply import read_ply_spheres, write_ply_spheres
from holorender.formats.scf import HEADER, read_scf, write_scf


def random_scene(n: int, seed: int = 0) -> SphereSet:
    """``n`` random spheres: centers in a 200-unit cloud, radii in [0.01, 1), random colors."""
    rng = np.random.default_rng(seed)
    return SphereSet(rng.normal(size=(n, 3)) * 100, rng.uniform(0.01, 1, n),
                     rng.uniform(0, 1, (n, 3)))


def best_time(fn, runs: int = 3) -> float:
    """The fastest of ``runs`` calls of ``fn()``, in seconds."""
    times = []
    for _ in range(runs):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def write_percent(path, spheres: SphereSet) -> None:
    """The baseline writer: ``%.9g`` per number, 65,536 rows per Python ``%`` call."""
    records = np.column_stack([spheres.centers, spheres.radii, spheres.colors])
    row = " ".join(["%.9g"] * 7) + "\n"
    with open(path, "wb") as f:
        f.write(HEADER)
        for start in range(0, len(records), 65536):
            block = records[start:start + 65536]
            f.write(((row * len(block)) % tuple(block.ravel().tolist())).encode("ascii"))


def main(argv: list[str] | None = None) -> None:
    argv = sys.argv[1:] if argv is None else argv
    n = int(argv[0]) if argv else 1_000_000
    spheres = random_scene(n)
    with tempfile.TemporaryDirectory() as folder:
        scf, old, ply = (os.path.join(folder, name) for name in ("a.scf", "b.scf", "c.ply"))
        rows = [("write_scf", scf, best_time(lambda: write_scf(scf, spheres))),
                ("  baseline: %.9g", old, best_time(lambda: write_percent(old, spheres))),
                ("read_scf", scf, best_time(lambda: read_scf(scf))),
                ("  baseline: loadtxt", scf, best_time(lambda: np.loadtxt(scf))),
                ("write_ply_spheres", ply, best_time(lambda: write_ply_spheres(ply, spheres))),
                ("read_ply_spheres", ply, best_time(lambda: read_ply_spheres(ply)))]
        times = {label.strip(): seconds for label, _, seconds in rows}
        print(f"{n:,} spheres, {os.cpu_count()} cores, NumPy {np.__version__}")
        print(f"{'':20} {'MB':>7} {'seconds':>8} {'M spheres/s':>11}")
        for label, path, seconds in rows:
            print(f"{label:20} {os.path.getsize(path) / 1e6:7.1f} {seconds:8.3f} "
                  f"{n / seconds / 1e6:11.2f}")
        write, read = times["write_scf"], times["read_scf"]
        print(f"write_scf is {times['baseline: %.9g'] / write:.1f}x the %.9g writer; "
              f"read_scf {times['baseline: loadtxt'] / read:.1f}x loadtxt; writing takes "
              f"{write / read:.2f} of reading ({'PASS' if write <= read else 'MISS'}: "
              "target <= 1)")


if __name__ == "__main__":
    main()
