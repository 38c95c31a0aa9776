"""Module paths from before the package's folders named the pipeline's stages (2026-12).

``import holorender.objects`` (or ``from holorender.atoms.style import AtomOptions``) still
works: it is the module at its new path, with a :class:`FutureWarning` that names that
path. Nothing is copied; the old name is an alias of the one module.
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.util
import sys
import warnings

# old path -> new path, under the package (a package's submodules follow it)
MOVED = {
    "spheres": "core.spheres",
    "config": "core.config",
    "colors": "core.colors",
    "progress": "core.progress",
    "atomic": "core.atomic",
    "objects": "sources.objects",
    "shading": "sources.shading",
    "mesh": "sources.mesh",
    "pointcloud": "sources.pointcloud",
    "material_groups": "sources.material_groups",
    "geometry": "sources.geometry",
    "atoms": "sources.atoms",
    "golden": "app.golden",
    "cluster": "app.cluster",
    "app.view": "view.viewer",
}


class _Alias(importlib.abc.Loader):
    def __init__(self, target: str):
        self.target = target

    def create_module(self, spec):
        return importlib.import_module(self.target)  # the module itself, not a copy

    def exec_module(self, module):
        pass


class MovedModuleFinder(importlib.abc.MetaPathFinder):
    """Finds ``<package>.<old path>[.sub]`` as an alias of ``<package>.<new path>[.sub]``."""

    def __init__(self, package: str):
        self.moved = {f"{package}.{old}": f"{package}.{new}" for old, new in MOVED.items()}

    def find_spec(self, fullname, path=None, target=None):
        for old, new in self.moved.items():
            if fullname == old or fullname.startswith(old + "."):
                moved_to = new + fullname[len(old):]
                # a FutureWarning, which Python shows by default: the README named these paths
                warnings.warn(f"{fullname} has moved to {moved_to}", FutureWarning, stacklevel=2)
                return importlib.util.spec_from_loader(fullname, _Alias(moved_to))
        return None


def install(package: str) -> None:
    """Put the finder first on ``sys.meta_path`` (once): before the path finder, which would
    otherwise load a second copy of a moved package's submodule under its old name."""
    if not any(isinstance(f, MovedModuleFinder) for f in sys.meta_path):
        sys.meta_path.insert(0, MovedModuleFinder(package))
