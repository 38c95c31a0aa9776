"""Build step for the optional C parser of .scf files; the metadata lives in pyproject.toml.

``holorender.formats._scfparse`` is optional: without a C compiler the install still
succeeds and :mod:`holorender.formats.scf` reads files with NumPy instead (about 5x slower).
"""

from setuptools import Extension, setup

setup(
    ext_modules=[
        Extension(
            "holorender.formats._scfparse",
            ["holorender/formats/_scfparse.c"],
            extra_compile_args=["-O3"],
            optional=True,  # a failed compile is a warning, not a failed install
        )
    ],
)
