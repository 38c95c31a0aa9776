"""Which Mitsuba variant renders, and the LLVM check that keeps the process from aborting.

The fast path needs ``llvm_ad_rgb``, and that needs a system ``libLLVM`` that Dr.Jit can
compile for: LLVM 14-16 *abort* the process on Dr.Jit 1.5's code (``LLVM ERROR: Cannot
select ... fmaximum``), they do not raise. ``drjit.detail.llvm_version()`` answers once the
variant is selected and before any kernel compiles, so the check happens there; below
:data:`MIN_LLVM` holorender falls back to ``scalar_rgb`` and the reference path, and says
once how to get the fast path.

While it renders, NumPy's BLAS runs on one thread (:func:`one_blas_thread`): Dr.Jit's and
Embree's threads take every core already.

holorender's Python plugins (the ``sphere_color`` texture and the ``holorender_path``
integrator) are classes of the fast variant, defined at module level in :mod:`.texture` and
:mod:`.integrator` and registered there by name, as Mitsuba's own Python integrators are: like
Mitsuba's, those modules are (re)imported whenever the fast variant is selected (a variant
callback), since their base classes exist only then.
"""

from __future__ import annotations

import functools
import importlib
import sys

import drjit as dr
import mitsuba as mi
import threadpoolctl

from ..errors import to_stderr

FAST_VARIANT = "llvm_ad_rgb"
REFERENCE_VARIANT = "scalar_rgb"
MIN_LLVM = (17, 0, 0)
PLUGIN_MODULES = ("texture", "integrator")  # in this package, for the fast variant
TEXTURE_PLUGIN = "sphere_color"
SURFACE_TEXTURE_PLUGIN = "surface_color"
VALUE_TEXTURE_PLUGIN = "sphere_value"
INTEGRATOR_PLUGIN = "holorender_path"

FALLBACK_HINT = ("install Debian's libllvm19 (apt-get install -y libllvm19) or point "
                 "DRJIT_LIBLLVM_PATH at libLLVM 17 or newer to get the fast path")


@functools.lru_cache(maxsize=None)
def llvm_status() -> tuple[bool, str]:
    """``(usable, description)`` of the LLVM that Dr.Jit found; probed once per process."""
    if not dr.has_backend(dr.JitBackend.LLVM):
        return False, "no libLLVM found"
    mi.set_variant(FAST_VARIANT)
    version = tuple(dr.detail.llvm_version())
    text = "LLVM " + ".".join(str(v) for v in version)
    if version < MIN_LLVM:
        return False, f"{text} is too old (Dr.Jit's code needs LLVM 17 or newer)"
    return True, text


def resolve_backend(backend: str, announce=None) -> str:
    """The backend that will render: ``"fast"`` or ``"reference"``.

    A request for ``"fast"`` without a usable LLVM becomes ``"reference"``, announced
    once per process through ``announce`` (default: a line on stderr).
    """
    if backend == "fast":
        usable, why = llvm_status()
        if not usable:
            _announce_fallback(why, announce)
            return "reference"
    return backend


@functools.lru_cache(maxsize=None)
def _announce_fallback(why: str, announce) -> None:
    message = f"holorender: {why}: rendering with the slow reference path; {FALLBACK_HINT}"
    (announce or to_stderr)(message)


def one_blas_thread(method):
    """Decorate ``method`` to run with NumPy's BLAS (OpenBLAS) on one thread, restored after.

    OpenBLAS's helper threads busy-wait for a while after every call, on the cores Dr.Jit's
    and Embree's threads render on: a pass's one (P, 3) @ (3,) product cost 6-12 % of the
    passes at 1M spheres on 2 cores (measured). holorender's products, (N, 3) by (3, 3), are
    bound by memory bandwidth: one thread loses nothing."""
    @functools.wraps(method)
    def limited(*args, **kwargs):
        with threadpoolctl.threadpool_limits(limits=1, user_api="blas"):
            return method(*args, **kwargs)
    return limited


def use_variant(backend: str) -> str:
    """Select the Mitsuba variant for a resolved backend and return its name."""
    variant = FAST_VARIANT if backend == "fast" else REFERENCE_VARIANT
    if mi.variant() != variant:
        mi.set_variant(variant)
    return variant


def _load_plugins(old, new) -> None:
    """Variant callback: (re)import the plugin modules for the fast variant."""
    if new != FAST_VARIANT:
        return
    for name in PLUGIN_MODULES:
        module = f"{__package__}.{name}"
        if module in sys.modules:
            importlib.reload(sys.modules[module])
        else:
            importlib.import_module(module)


mi.detail.add_variant_callback(_load_plugins)
if mi.variant() == FAST_VARIANT:  # selected before holorender was imported
    _load_plugins(None, FAST_VARIANT)
