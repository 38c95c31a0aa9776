"""Shared pytest configuration and fixtures for holorender's tests.

* the ``slow`` marker: the heaviest renders (they still run by default; deselect them with
  ``-m "not slow"``);
* sphere scenes used by more than one test, built once per session;
* ``browser``: headless Chromium through Playwright (skipped, saying why, without either).
"""

import shutil
from pathlib import Path

import numpy as np
import pytest

from holorender.core.spheres import SphereSet
from holorender.formats import save_spheres

# Debian's Chromium, driven by Playwright, for the viewer's page and the notebook widget
CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
CHROMIUM_ARGS = ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update",
                 "--disable-sync", "--host-resolver-rules=MAP evil.example 127.0.0.1"]


def pytest_configure(config):
    config.addinivalue_line(
        "markers", "slow: a heavy render (still runs by default; deselect with -m 'not slow')")


# Five distinct linear-RGB colors, light enough that light survives a few glass spheres
PALETTE = np.array([[0.85, 0.25, 0.20],   # red
                    [0.30, 0.75, 0.35],   # green
                    [0.30, 0.40, 0.90],   # blue
                    [0.90, 0.90, 0.90],   # white
                    [0.95, 0.80, 0.30]],  # yellow
                   dtype=np.float32)


def sphere_pile(n: int = 300, seed: int = 7) -> SphereSet:
    """``n`` overlapping spheres of four sizes and five colors heaped on the plane y = 0.

    Every sphere rests on or floats above the floor (center y >= radius); the lowest ones
    touch it, so a floor placed at the spheres' lowest point is the plane y = 0.
    """
    rng = np.random.default_rng(seed)
    radii = rng.choice([0.08, 0.14, 0.22, 0.32], n, p=[0.4, 0.3, 0.2, 0.1])
    xz = rng.uniform(-1, 1, (n, 2))
    y = radii + rng.uniform(0, 1.2, n)
    centers = np.stack([xz[:, 0], y, xz[:, 1]], axis=1)
    colors = PALETTE[rng.integers(0, len(PALETTE), n)]
    return SphereSet(centers, radii, colors)


@pytest.fixture(scope="session")
def pile() -> SphereSet:
    """300 overlapping spheres, 4 sizes (r 0.08 .. 0.32), 5 colors, resting on y = 0."""
    return sphere_pile()


@pytest.fixture(scope="session")
def pile_file(tmp_path_factory, pile):
    """The pile as a sphere file (``.scf``), for the viewer and the widget."""
    path = tmp_path_factory.mktemp("pile") / "pile.scf"
    save_spheres(path, pile)
    return path


@pytest.fixture(scope="session")
def four_spheres() -> SphereSet:
    """Four large, well-separated spheres of known colors around the origin, in the plane
    z = 0 (left, right, top, bottom as seen from +z): (centers, radius 1.2, colors)."""
    centers = np.array([[-3, 0, 0], [3, 0, 0], [0, 3, 0], [0, -3, 0]], dtype=np.float32)
    colors = np.array([[0.9, 0.1, 0.1], [0.1, 0.8, 0.2], [0.2, 0.3, 0.9], [0.7, 0.7, 0.2]],
                      dtype=np.float32)
    return SphereSet(centers, np.full(4, 1.2, np.float32), colors)


@pytest.fixture
def browser():
    """Debian's Chromium, headless, through Playwright (``.ci/run`` installs both)."""
    sync_api = pytest.importorskip("playwright.sync_api", reason="Playwright is not installed")
    if not Path(CHROMIUM).exists():
        pytest.skip("Debian's chromium is not installed (.ci/run installs it)")
    with sync_api.sync_playwright() as playwright:
        launched = playwright.chromium.launch(executable_path=CHROMIUM, headless=True,
                                              args=CHROMIUM_ARGS)
        yield launched
        launched.close()
