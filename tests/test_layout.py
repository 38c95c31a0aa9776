"""The package's layout: module paths from before it still import, as the same modules."""

import importlib
import subprocess
import sys

import pytest

from holorender import _moved


@pytest.mark.parametrize("old, new", sorted(_moved.MOVED.items()))
def test_old_path_is_the_moved_module_with_a_warning(old, new, monkeypatch):
    monkeypatch.delitem(sys.modules, f"holorender.{old}", raising=False)  # warn afresh
    with pytest.warns(FutureWarning, match=f"holorender.{old} has moved to holorender.{new}"):
        module = importlib.import_module(f"holorender.{old}")
    assert module is importlib.import_module(f"holorender.{new}")


def test_submodule_of_a_moved_package_is_not_loaded_twice():
    # a fresh interpreter: the old path is looked up before the new one was ever imported
    code = ("import sys, warnings; warnings.simplefilter('ignore');"
            "from holorender.atoms.style import AtomOptions;"
            "import holorender.sources.atoms.style as style;"
            "assert AtomOptions is style.AtomOptions;"
            "assert sys.modules['holorender.atoms.style'] is style;"
            "print(AtomOptions.__module__)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "holorender.sources.atoms.style"


def test_unknown_module_is_still_an_import_error():
    with pytest.raises(ModuleNotFoundError):
        importlib.import_module("holorender.no_such_module")
