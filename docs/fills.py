"""The manual's figure of the two fills: ``python docs/fills.py`` writes ``docs/fills.png``.

The bunny at the default radius, filled the thesis' way (FilledTriangle3) and by the default
fill, at quality 1 and 1.2, each under the same camera and light.
"""

from pathlib import Path

import holorender as hr
from holorender.app.figure import save_grid
from holorender.renderer.film import display_image

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    tiles, labels = [], []
    for fill in ("thesis", "filled"):
        for quality in (1.0, 1.2):
            result = hr.render(ROOT / "scenes" / "bunny_adaptive.off", fill=fill,
                               quality=quality, width=400, height=300, spp=64, aovs=False,
                               progress=False, announce=lambda message: None)
            tiles.append(display_image(result.rgb, result.alpha, 0.0))
            labels.append(f"--fill {fill} --quality {quality:g}")
    print(save_grid(ROOT / "docs" / "fills.png", tiles, columns=2, labels=labels))


if __name__ == "__main__":
    main()
