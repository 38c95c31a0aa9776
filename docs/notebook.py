"""The manual's notebook images: ``python docs/notebook.py`` runs the cells of the Python API
page's notebook section (``docs/python-api.md``) as a notebook would, in one namespace from
the repository's root, and writes what each cell followed by an image shows -- its last
line's ``RenderResult``, as JupyterLab displays it (``_repr_png_``) -- as that image
(``docs/notebook-ase.png`` ...). Run from the repository's root (the cells name
``scenes/...``); the films and views they write go into a scratch folder.
"""

import ast
import os
import re
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SECTION = "## In a notebook"
# a cell, and the image shown under it
CELL = re.compile(r"```python\n((?:(?!```).)*)```\s*\n!\[[^\]]*\]\((notebook-[\w-]+\.png)\)", re.S)


def main() -> None:
    text = (ROOT / "docs" / "python-api.md").read_text()
    section = text[text.index(SECTION):]
    section = section[:section.find("\n## ", 1) if "\n## " in section[1:] else None]
    namespace = {}
    with tempfile.TemporaryDirectory() as scratch:
        os.symlink(ROOT / "scenes", Path(scratch) / "scenes")
        os.chdir(scratch)
        for code, image in CELL.findall(section):
            cell = ast.parse(code)
            last = ast.Expression(cell.body.pop().value)
            exec(compile(cell, image, "exec"), namespace)  # noqa: S102 -- our own manual
            shown = eval(compile(last, image, "eval"), namespace)  # noqa: S307
            (ROOT / "docs" / image).write_bytes(shown._repr_png_())
            print(f"docs/{image}")


if __name__ == "__main__":
    main()
