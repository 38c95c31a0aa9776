"""JupyterLab for the widget's tests (``tests/test_widget.py``) and its screenshot
(``docs/widget.py``): a server started headless on loopback and a notebook opened in it.

``running_lab(root)`` starts ``jupyter lab`` on a free port of 127.0.0.1 with a token of its
own, no browser, ``root`` its root folder (its config, runtime and workspace folders in
there too, so nothing of the user's is read or written; news and update checks off: the
tests run offline), the kernel importing this checkout's holorender; it yields the URL
and the token and stops the server (and its kernels) afterwards. ``open_notebook`` opens
a notebook of ``root`` in a Playwright page once its kernel is idle; ``run_cell`` runs one
of its cells (the app is exposed as ``window.jupyterapp``).
"""

from __future__ import annotations

import contextlib
import json
import os
import secrets
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
START_TIMEOUT = 120  # seconds for the server, and for the page and its kernel, on 2 busy cores


def notebook(path: Path, *cells: str) -> Path:
    """Write a notebook of these code cells at ``path``, for the python3 kernel."""
    path.write_text(json.dumps({
        "cells": [{"cell_type": "code", "id": f"cell{i}", "metadata": {},
                   "execution_count": None, "outputs": [], "source": source}
                  for i, source in enumerate(cells)],
        "metadata": {"kernelspec": {"name": "python3", "display_name": "Python 3",
                                    "language": "python"}},
        "nbformat": 4, "nbformat_minor": 5}))
    return path


@contextlib.contextmanager
def running_lab(root: Path):
    """``(url, token)`` of a JupyterLab serving ``root`` (see the module docstring)."""
    with socket.socket() as sock:  # a free port (taken again at once: port_retries=0 says so)
        sock.bind(("127.0.0.1", 0))
        port = sock.getsockname()[1]
    token = secrets.token_hex(24)
    config = root / ".jupyter"
    (config / "labconfig").mkdir(parents=True, exist_ok=True)
    # no "notified about news?" prompt over the notebook
    (config / "labconfig" / "page_config.json").write_text(json.dumps(
        {"disabledExtensions": {"@jupyterlab/apputils-extension:announcements": True}}))
    env = {**os.environ, "JUPYTER_CONFIG_DIR": str(config),
           "JUPYTER_RUNTIME_DIR": str(root / ".jupyter-runtime"),
           "PYTHONPATH": os.pathsep.join(filter(None, [str(ROOT),
                                                        os.environ.get("PYTHONPATH")]))}
    command = [sys.executable, "-m", "jupyterlab", "--no-browser", "--allow-root",
               "--ServerApp.ip=127.0.0.1", f"--ServerApp.port={port}",
               "--ServerApp.port_retries=0", f"--IdentityProvider.token={token}",
               f"--ServerApp.root_dir={root}", f"--LabApp.workspaces_dir={root / '.ws'}",
               "--LabApp.expose_app_in_browser=True", "--LabApp.news_url=",
               "--LabApp.check_for_updates_class="
               "jupyterlab.handlers.announcements.NeverCheckForUpdate",
               "--LabApp.extension_manager=readonly"]
    log = (root / "jupyter-lab.log").open("w")
    process = subprocess.Popen(command, env=env, stdout=log, stderr=subprocess.STDOUT)
    url = f"http://127.0.0.1:{port}"
    try:
        deadline = time.monotonic() + START_TIMEOUT
        while True:
            try:
                with urllib.request.urlopen(f"{url}/api/status?token={token}", timeout=5):
                    break
            except OSError:
                if process.poll() is not None or time.monotonic() > deadline:
                    raise RuntimeError("JupyterLab did not start: "
                                       + (root / "jupyter-lab.log").read_text()[-2000:])
                time.sleep(0.2)
        yield url, token
    finally:
        process.terminate()  # (the server shuts its kernels down)
        try:
            process.wait(30)
        except subprocess.TimeoutExpired:
            process.kill()
        log.close()


def open_notebook(browser, url: str, token: str, name: str, viewport=(1100, 800)):
    """``(page, errors)``: notebook ``name`` opened in a new page, its kernel idle; the
    page's script errors go to ``errors``."""
    page = browser.new_page(viewport={"width": viewport[0], "height": viewport[1]})
    errors = []
    page.on("pageerror", lambda error: errors.append(str(error)))
    page.goto(f"{url}/lab/tree/{name}?token={token}&reset")
    page.wait_for_function("""() => {
        const panel = window.jupyterapp && window.jupyterapp.shell.currentWidget;
        const kernel = panel && panel.sessionContext && panel.sessionContext.session &&
            panel.sessionContext.session.kernel;
        return kernel && kernel.status === "idle" && panel.content.activeCell;
    }""", timeout=START_TIMEOUT * 1000)
    return page, errors


def run_cell(page, index: int) -> None:
    """Run cell ``index`` of the notebook (a click in a cell's output makes that cell the
    active one: the cell is chosen, not the one after the active)."""
    page.evaluate(f"""() => {{
        window.jupyterapp.shell.currentWidget.content.activeCellIndex = {index};
        return window.jupyterapp.commands.execute("notebook:run-cell");
    }}""")
