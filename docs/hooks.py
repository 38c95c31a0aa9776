"""MkDocs hooks (``mkdocs.yml`` loads them): the README is the site's home page, and the
images a page shows from outside docs/ (``../benchmarks/ch5/fig12.png``) are copied in.

The pages are written to read on a code host as they stand: the README links into
``docs/``, a page links to ``../benchmarks/...``. The site keeps those links working."""

from __future__ import annotations

import logging
import posixpath
import re
from pathlib import Path

from mkdocs.structure.files import File

_log = logging.getLogger("mkdocs.plugins.holorender.hooks")

ROOT = Path(__file__).resolve().parent.parent
LINK = re.compile(r"\]\(([^)#\s:]+)(#[^)\s]*)?\)")  # a relative link, its anchor apart
REPO = "repo/"  # where the site keeps the repository's files that pages show


def home_page(readme: str) -> str:
    """The README as the site's ``index.md``: its links into docs/ made the site's own."""
    readme = readme.replace("](docs/)", "](#the-manual)")
    return re.sub(r"\]\(docs/", "](", readme)


def outside(page_uri: str, target: str) -> str | None:
    """The repository path a page's link points to when it leads out of docs/, else None."""
    path = posixpath.normpath(posixpath.join(posixpath.dirname(page_uri), target))
    return path[3:] if path.startswith("../") else None


def on_files(files, config):
    files.append(File.generated(config, "index.md", content=home_page((ROOT / "README.md").read_text())))
    wanted = set()
    for page in files.documentation_pages():
        if page.abs_src_path:
            text = Path(page.abs_src_path).read_text()
            wanted |= {p for t, _ in LINK.findall(text) if (p := outside(page.src_uri, t))}
    for path in sorted(wanted):
        if (ROOT / path).is_file():
            files.append(File.generated(config, REPO + path, abs_src_path=str(ROOT / path)))
        else:
            _log.warning("a page links to %s, which is not a file of the repository", path)
    return files


def on_page_markdown(markdown, page, config, files):
    def inside(match):
        path = outside(page.file.src_uri, match.group(1))
        if path is None:
            return match.group(0)
        here = posixpath.dirname(page.file.src_uri) or "."
        return f"]({posixpath.relpath(REPO + path, here)}{match.group(2) or ''})"
    return LINK.sub(inside, markdown)
