"""The manual's code blocks run as they are shown (README.md and docs/*.md), so the manual
cannot drift from the program.

- ``sh`` blocks: every ``holorender ...`` line runs, through the command's own ``main`` (what
  ``python -m holorender`` calls), page by page in a folder of its own that holds
  ``scenes/`` and ``golden/`` as the repository's root does, one line after the other (a
  ``video`` line takes the frames of the ``turntable`` line before it), and must exit 0.
  Each runs small: ``--width 64 --height 48 --spp 16`` is added to every line whose command
  takes them (:data:`SMALL`); ``holorender view`` is started with ``--no-browser --port 0``
  and stopped once it serves its page. Examples of films are alternatives: a ``turntable``
  or ``animate`` line of another source than the one that filled its folder before starts in
  it emptied (one of the same source, a ``--resume`` or a ``--frames-range``, goes on). The files the examples name but the repository
  lacks (``chair.npy``, ``scan.las``, ``traj.dump``...) are made first (:data:`STAND_INS`).
  A line with ``--scheduler`` (it needs a cluster), a line another test runs already
  (:data:`ELSEWHERE`) and every line of a block whose first line is ``# not run by the
  tests: REASON`` is parsed by the command's parser, not run.
  Other programs' lines (an install, the test suite, Dask, OpenSSL) are not run; a
  ``python benchmarks/X.py`` line's script must exist and take the flags it is shown with
  (its argparse calls name them).
- ``python`` blocks are executed, a page's blocks in one namespace, in the same folder;
- ``toml`` blocks are scene files: loaded beside the catalogue's sources, their spheres made
  (a block with no ``source``, a table alone, is checked as a table of a scene file of the
  source of the first ``holorender`` line of the shell block before it: its keys and values);
- ``scf`` and ``tfo`` blocks are read as those files; ``text`` blocks are output or trees.
"""

from __future__ import annotations

import os
import re
import shlex
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import holorender as hr
from holorender.cli import main
from holorender.cli.parser import build_parser

ROOT = Path(__file__).resolve().parent.parent
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
LANGUAGES = {"sh", "bash", "python", "toml", "scf", "tfo", "text"}
NOT_RUN = "# not run by the tests:"
SMALL = {"--width": "64", "--height": "48", "--spp": "16"}
# lines another test runs already, parsed here (the whole catalogue's check takes a minute)
ELSEWHERE = {"golden check": "tests/test_golden.py checks the catalogue against its goldens"}
# the lines of other programs a shell block may show, never run
OTHERS = ("apt-get ", "pip ", "python -m pytest", "python3 -m venv ", "dask ", "openssl ",
          "for ", "done", "python benchmarks/", "python3 benchmarks/")
BLOCK = re.compile(r"^```(\w*)\n(.*?)^```", re.MULTILINE | re.DOTALL)


def blocks(page: Path) -> list[tuple[int, str, str]]:
    """``(line, language, text)`` of each fenced block of a page."""
    text = page.read_text()
    return [(text.count("\n", 0, m.start()) + 1, m.group(1), m.group(2)) for m in BLOCK.finditer(text)]


def shell_lines(text: str) -> list[str]:
    """A shell block's lines, those continued with ``\\`` joined, comments and blanks gone."""
    joined = text.replace("\\\n", " ")
    return [line.strip() for line in joined.split("\n") if line.strip() and not line.strip().startswith("#")]


def where(page, line):
    return f"{page.relative_to(ROOT)}:{line}"


# --------------------------------------------------------------------------- every block
def test_every_block_is_of_a_kind_the_test_knows():
    for page in PAGES:
        for line, language, text in blocks(page):
            assert language in LANGUAGES, f"{where(page, line)}: a ```{language} block (say which: {LANGUAGES})"
            if language in ("sh", "bash"):
                lines = shell_lines(text)
                commands = [c for c in lines if c.startswith("holorender ")]
                others = [c for c in lines if not c.startswith("holorender ")]
                for other in others:
                    assert other.startswith(OTHERS), f"{where(page, line)}: {other!r} is not a holorender command"
                if not commands:
                    assert text.startswith(NOT_RUN), \
                        f"{where(page, line)}: a block with no holorender line says why it is not run ({NOT_RUN} ...)"
                if text.startswith(NOT_RUN):
                    assert len(text.split("\n", 1)[0]) > len(NOT_RUN) + 3, f"{where(page, line)}: give the reason"


def test_every_public_name_is_in_the_reference():
    reference = (ROOT / "docs" / "reference" / "holorender.md").read_text()
    from holorender import _EXPORTS
    for name, module in _EXPORTS.items():
        assert f"::: holorender.{module}.{name}\n" in reference, f"hr.{name} is missing from the reference"


# --------------------------------------------------------------------------- stand-ins
def _copy(source):
    return lambda path: shutil.copy(ROOT / "scenes" / source, path)


def _cloud(path):
    rng = np.random.default_rng(0)
    np.save(path, rng.normal(size=(2000, 3)).astype(np.float32))


def _clouds(path):
    rng = np.random.default_rng(1)
    np.save(path, rng.normal(size=(3, 500, 3)).astype(np.float32))


def _spheres_ply(path):
    rng = np.random.default_rng(2)
    hr.save_spheres(path, hr.SphereSet(rng.normal(size=(200, 3)), np.full(200, 0.1), rng.random((200, 3))))


def _las(path):
    import laspy
    rng = np.random.default_rng(3)
    las = laspy.LasData(laspy.LasHeader(point_format=3, version="1.2"))
    xyz = rng.random((3000, 3)) * [20, 20, 5]
    las.x, las.y, las.z = xyz.T
    las.write(path)


def _gsd(path):
    import gsd.hoomd
    rng = np.random.default_rng(4)
    with gsd.hoomd.open(path, "w") as f:
        for step in range(3):
            frame = gsd.hoomd.Frame()
            frame.configuration.step = step
            frame.configuration.box = [8, 8, 8, 0, 0, 0]
            frame.particles.N = 200
            frame.particles.types = ["A", "B"]
            frame.particles.typeid = np.arange(200) % 2
            frame.particles.position = rng.uniform(-4, 4, (200, 3)).astype(np.float32)
            frame.particles.charge = rng.normal(size=200).astype(np.float32)
            f.append(frame)


#: the files the manual's examples name that the repository does not hold, made for them
STAND_INS = {
    "a.scf": _copy("palm.scf"), "b.scf": _copy("atoms.scf"), "c.ply": _spheres_ply,
    "model.off": _copy("L.off"), "cloud.ply": _copy("knot.ply"), "chair.npy": _cloud,
    "clouds.npy": _clouds, "scan.las": _las, "traj.dump": _copy("lj.dump"),
    "traj.gsd": _gsd,
}


@pytest.fixture
def page_folder(tmp_path, monkeypatch):
    """A folder laid as the repository's root is, for one page's examples."""
    os.symlink(ROOT / "scenes", tmp_path / "scenes")
    shutil.copytree(ROOT / "golden", tmp_path / "golden")  # `golden update` writes there
    monkeypatch.chdir(tmp_path)
    return tmp_path


# --------------------------------------------------------------------------- shell blocks
def _options(command: str) -> set[str]:
    sub = build_parser()._subparsers._group_actions[0].choices[command]
    return set(sub._option_string_actions)


def small(argv: list[str]) -> list[str]:
    """The documented way the test shrinks a line: :data:`SMALL` added where the command
    takes it (a flag given twice: the last wins)."""
    known = _options(argv[0])
    return argv + [x for flag, value in SMALL.items() if flag in known for x in (flag, value)]


def parses(argv, place):
    try:
        build_parser().parse_args(argv)
    except SystemExit as exc:
        pytest.fail(f"{place}: holorender {shlex.join(argv)} does not parse (exit {exc.code})")


def serve(argv, place):
    """``holorender view``: started, its page fetched once it is served, stopped by Ctrl-C."""
    import urllib.request
    proc = subprocess.Popen([sys.executable, "-m", "holorender", *argv, "--no-browser", "--port", "0"],
                            stderr=subprocess.PIPE, text=True,
                            env={**os.environ, "PYTHONPATH": str(ROOT)})
    try:
        deadline = time.monotonic() + 120
        url = None
        while url is None and time.monotonic() < deadline:
            line = proc.stderr.readline()
            if not line and proc.poll() is not None:
                break
            found = re.search(r"holorender view: (http://\S+)", line)
            url = found and found.group(1)
        assert url, f"{place}: holorender {shlex.join(argv)} served no page (exit {proc.poll()})"
        with urllib.request.urlopen(url, timeout=30) as page:
            assert page.status == 200
    finally:
        proc.send_signal(signal.SIGINT)
        proc.wait(timeout=30)
    assert proc.returncode == 0, f"{place}: holorender {shlex.join(argv)} ended with {proc.returncode}"


def benchmark(line, place):
    """A ``python benchmarks/X.py`` line: the script is there and takes the flags shown (read
    from its argparse calls: running it, even with ``--help``, may run the benchmark)."""
    script, *args = shlex.split(line, comments=True)[1:]
    path = ROOT / script
    assert path.is_file(), f"{place}: {script} is not in the repository"
    source = path.read_text()
    for flag in (a.split("=")[0] for a in args if a.startswith("--")):
        assert f'"{flag}"' in source, f"{place}: {script} takes no {flag}"


SHELL_PAGES = [p for p in PAGES if any(lang in ("sh", "bash") for _, lang, _ in blocks(p))]


def film_folder(argv, films: dict, folder: Path):
    """Empty the folder a film line writes if another source's frames are in it."""
    if argv[0] not in ("turntable", "animate"):
        return
    out = next(argv[i + 1] for i, a in enumerate(argv) if a in ("-o", "--out"))
    if films.get(out, argv[1]) != argv[1]:
        shutil.rmtree(folder / out)
    films[out] = argv[1]


@pytest.mark.parametrize("page", SHELL_PAGES, ids=lambda p: p.name)
def test_the_pages_command_lines_run(page, page_folder, capsys):
    done, films = set(), {}
    text = page.read_text()
    for name, make in STAND_INS.items():
        if re.search(rf"(?<![\w/.]){re.escape(name)}\b", text):
            make(page_folder / name)
    for line, language, block in blocks(page):
        if language not in ("sh", "bash"):
            continue
        shown = block.startswith(NOT_RUN)
        for command in shell_lines(block):
            place = where(page, line)
            if command.startswith(("python benchmarks/", "python3 benchmarks/")):
                benchmark(command, place)
                continue
            if not command.startswith("holorender "):
                continue
            argv = shlex.split(command, comments=True)[1:]
            if shlex.join(argv) in done:
                continue
            done.add(shlex.join(argv))
            if shown or "--scheduler" in argv or shlex.join(argv) in ELSEWHERE:
                parses(argv, place)
            elif argv[0] == "view":
                serve(small(argv), place)
            else:
                film_folder(argv, films, page_folder)
                status = main(small(argv))
                out = capsys.readouterr()
                assert status == 0, f"{place}: holorender {shlex.join(argv)} exited {status}:\n{out.err[-2000:]}"


# --------------------------------------------------------------------------- other blocks
PYTHON_PAGES = [p for p in PAGES if any(lang == "python" for _, lang, _ in blocks(p))]


# what a page's Python says it writes
WRITES = {"python-api.md": {"palm.exr", "palm.png", "tetrahedron.scf", "tetrahedron.png", "cloud.png",
                            "figure.png", "cristobalite.png", "atoms.gif", "lj.gif", "palm-view.toml",
                            "salt-view.toml", "salt-view.ply", "frame_0003.png"}}


@pytest.mark.parametrize("page", PYTHON_PAGES, ids=lambda p: p.name)
def test_the_pages_python_runs(page, page_folder):
    namespace = {}
    for line, language, code in blocks(page):
        if language == "python" and not code.startswith(NOT_RUN):
            # the page's line numbers in a traceback
            exec(compile("\n" * line + code, str(page.relative_to(ROOT)), "exec"), namespace)  # noqa: S102
    written = {p.name for p in page_folder.rglob("*") if p.is_file() and "golden" not in p.parts}
    assert WRITES.get(page.name, set()) <= written


def test_the_pages_scene_files_load(tmp_path):
    for source in (ROOT / "scenes").iterdir():
        os.symlink(source, tmp_path / source.name)
    count = 0
    for page in PAGES:
        source = None  # a table alone is of the source of the last shell block's first line
        for line, language, text in blocks(page):
            if language in ("sh", "bash"):
                commands = [c for c in shell_lines(text) if c.startswith("holorender ")]
                source = shlex.split(commands[0], comments=True)[2] if commands else source
            if language == "toml":
                path = tmp_path / f"{page.stem}-{line}.toml"
                alone = not re.search(r"^source\s*=", text, re.MULTILINE)
                if alone:
                    assert source, f"{where(page, line)}: a scene file's table, but of which source?"
                    text = f"source = {Path(source).name!r}\n" + text
                path.write_text(text)
                scene = hr.load_scene(path)  # checks every key and value
                assert alone or len(scene.spheres().radii) > 0, where(page, line)
                count += 1
    assert count >= 5


def test_the_pages_sphere_and_object_files_read(tmp_path):
    from holorender import formats
    count = 0
    for page in PAGES:
        for line, language, text in blocks(page):
            if language in ("scf", "tfo"):
                path = tmp_path / f"{page.stem}-{line}.{language}"
                path.write_text(text)
                kind, data = formats.read(path)
                assert kind == {"scf": "spheres", "tfo": "primitives"}[language], where(page, line)
                assert len(data) > 0, where(page, line)
                count += 1
    assert count >= 3
