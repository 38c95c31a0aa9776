"""The manual's screenshot of the notebook widget: ``python docs/widget.py`` writes
``docs/widget.png``.

JupyterLab started headless on loopback (as ``tests/test_widget.py`` starts it), a notebook
whose cell shows the protein of ``scenes/4e43.pdb.gz`` with ``hr.show`` (480x360, its
default), opened in Debian's Chromium through Playwright; once the view has refined to its
64 samples per pixel, the cell (its code and the widget) is captured.
"""

import shutil
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

from jupyter_lab import notebook, open_notebook, run_cell, running_lab  # noqa: E402

CELL = 'import holorender as hr\n\nw = hr.show("4e43.pdb.gz", spp=64)\nw'


def main() -> None:
    from playwright.sync_api import sync_playwright

    with tempfile.TemporaryDirectory(prefix="widget_shot_") as folder:
        root = Path(folder)
        shutil.copy(ROOT / "scenes" / "4e43.pdb.gz", root)
        notebook(root / "protein.ipynb", CELL)
        with running_lab(root) as (url, token), sync_playwright() as playwright:
            browser = playwright.chromium.launch(
                executable_path=shutil.which("chromium") or "/usr/bin/chromium",
                headless=True, args=["--no-sandbox", "--disable-gpu"])
            page, errors = open_notebook(browser, url, token, "protein.ipynb",
                                         viewport=(900, 760))
            run_cell(page, 0)
            page.wait_for_function("(() => { const f = document.querySelector("
                                   "'.holorender-view img'); return f && f.dataset.spp === "
                                   "'64'; })()", timeout=600_000)
            page.evaluate("document.activeElement && document.activeElement.blur()")
            page.locator(".jp-Notebook .jp-Cell").first.screenshot(
                path=str(ROOT / "docs" / "widget.png"))
            browser.close()
            if errors:
                raise SystemExit(f"the page's script failed: {errors}")


if __name__ == "__main__":
    main()
