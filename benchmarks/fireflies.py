"""Count fireflies: isolated bright pixels on flat parts of an image (issue 20).

Run it from the repository root::

    python benchmarks/fireflies.py                                  # palm.toml as it ships
    python benchmarks/fireflies.py scenes/*.toml --width 320 --height 240
    python benchmarks/fireflies.py scenes/palm.toml --max-depth 2 --clamp 0
    python benchmarks/fireflies.py scenes/*.toml --scale 0.5 --save refs/     # the catalogue
    python benchmarks/fireflies.py scenes/*.toml --scale 0.5 --reference-from refs/  # again,
                                                          # other code against those references

For each scene it renders the image at the scene's own samples (``--spp`` to change) and a
reference at ``--ref-factor`` times as many (4: palm's 64 against 256) with another seed,
both as the PNG holds them (8-bit sRGB, exposure applied), and measures:

* **flat**: the pixels where the reference varies by less than ``FLAT_RANGE`` levels over
  the ``FLAT_SIZE`` x ``FLAT_SIZE`` pixels around them (every channel) -- flat sand, sky,
  a matte wall: where a bright pixel cannot be detail;
* **> 10 / > 15**: the flat pixels of the image that stand more than 10 (15) levels above
  the median of the ``MEDIAN_SIZE`` x ``MEDIAN_SIZE`` pixels around them (their largest
  channel's excess);
* **noise**: the standard deviation, in levels, of the image minus the reference over the
  flat pixels (the ordinary noise those outliers are measured against);
* the same two counts for the reference itself (on its own flat pixels).

It prints one row per scene, a Markdown table; it asserts nothing.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
from PIL import Image
from scipy.ndimage import maximum_filter, median_filter, minimum_filter

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

FLAT_SIZE = 7      # pixels a side of the window the reference must be flat over
FLAT_RANGE = 4     # levels: flat where the reference's range over that window is below this
MEDIAN_SIZE = 5    # pixels a side of the window whose median an outlier stands above
THRESHOLDS = (10, 15)  # levels above that median


def srgb8(result) -> np.ndarray:
    """The 8-bit sRGB color (H, W, 3) of a render as its PNG holds it (int16, for
    differences)."""
    from holorender.renderer.film import display_image
    image = np.asarray(display_image(result.rgb, result.alpha, result.exposure))
    return image[..., :3].astype(np.int16)


def flat_mask(reference: np.ndarray, size: int = FLAT_SIZE, below: int = FLAT_RANGE):
    """Pixels where every channel of ``reference`` (H, W, 3) ranges less than ``below``
    over the ``size`` x ``size`` window around them (bool (H, W))."""
    window = (size, size, 1)
    spread = maximum_filter(reference, window, mode="nearest") - minimum_filter(
        reference, window, mode="nearest")
    return spread.max(axis=2) < below


def excess(image: np.ndarray, size: int = MEDIAN_SIZE) -> np.ndarray:
    """How far each pixel of ``image`` (H, W, 3) stands above the median of the ``size`` x
    ``size`` pixels around it, in levels: its largest channel's excess (int (H, W))."""
    return (image - median_filter(image, (size, size, 1), mode="nearest")).max(axis=2)


def count_outliers(image: np.ndarray, flat: np.ndarray, thresholds=THRESHOLDS) -> list[int]:
    """The flat pixels of ``image`` more than each of ``thresholds`` levels above their
    median."""
    above = excess(image)[flat]
    return [int((above > t).sum()) for t in thresholds]


def measure(image: np.ndarray, reference: np.ndarray) -> dict:
    """Figures of an 8-bit ``image`` against its ``reference`` (see the module)."""
    flat = flat_mask(reference)
    noise = float(np.std((image - reference)[flat])) if flat.any() else float("nan")
    return {"flat": int(flat.sum()), "pixels": flat.size, "image": count_outliers(image, flat),
            "noise": noise, "reference": count_outliers(reference, flat_mask(reference))}


def render8(source: str, spp: int, seed: int, overrides: dict) -> np.ndarray:
    """``source`` rendered at ``spp`` with ``seed`` (and the overrides), as 8-bit sRGB."""
    from holorender.app.stills import render
    return srgb8(render(source, progress=False, aovs=False, spp=spp, seed=seed, **overrides))


def save_pngs(folder: Path, name: str, image: np.ndarray, reference: np.ndarray) -> None:
    """The image, its reference and a map of its outliers (> the first threshold) as PNGs."""
    folder.mkdir(parents=True, exist_ok=True)
    Image.fromarray(image.astype(np.uint8)).save(folder / f"{name}.png")
    Image.fromarray(reference.astype(np.uint8)).save(folder / f"{name}-ref.png")
    hits = flat_mask(reference) & (excess(image) > THRESHOLDS[0])
    Image.fromarray((hits * 255).astype(np.uint8)).save(folder / f"{name}-outliers.png")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("scenes", nargs="*", default=[str(ROOT / "scenes" / "palm.toml")])
    parser.add_argument("--width", type=int, help="image width (default: the scene's)")
    parser.add_argument("--height", type=int, help="image height (default: the scene's)")
    parser.add_argument("--scale", type=float, help="each scene's own size times this")
    parser.add_argument("--spp", type=int, help="samples of the image (default: the scene's)")
    parser.add_argument("--ref-factor", type=int, default=4,
                        help="the reference's samples over the image's (default 4)")
    parser.add_argument("--seed", type=int, default=0, help="the image's seed (the "
                        "reference's is one more)")
    parser.add_argument("--max-depth", type=int, help="longest path (default: the scene's)")
    parser.add_argument("--clamp", type=float, help="the indirect clamp (default: the scene's)")
    parser.add_argument("--lighting", help="a lighting preset (default: the scene's)")
    parser.add_argument("--reference-from", metavar="DIR", help="take the references from "
                        "the NAME-ref.png files of an earlier --save there (no reference "
                        "render)")
    parser.add_argument("--save", metavar="DIR", help="also write NAME.png, NAME-ref.png and "
                        "NAME-outliers.png (the flat pixels > 10 levels up, white) there")
    args = parser.parse_args()

    from holorender.app.scene import load_scene
    overrides = {k: v for k, v in (("width", args.width), ("height", args.height),
                                   ("max_depth", args.max_depth), ("clamp", args.clamp),
                                   ("lighting", args.lighting)) if v is not None}
    print(f"flat: the {FLAT_SIZE}x{FLAT_SIZE} range of the reference < {FLAT_RANGE} levels; "
          f"outliers: above the {MEDIAN_SIZE}x{MEDIAN_SIZE} median by > "
          f"{' / > '.join(map(str, THRESHOLDS))} levels (8-bit sRGB)", flush=True)
    print("| scene | size | spp | flat pixels | > 10 | > 15 | noise (levels) | "
          "reference spp | its > 10 | > 15 | s |")
    print("| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
    for source in args.scenes:
        settings = load_scene(source, **overrides).settings
        sized = dict(overrides)
        if args.scale:
            sized.update(width=max(1, round(settings.width * args.scale)),
                         height=max(1, round(settings.height * args.scale)))
            settings = settings.replace(**sized)
        spp = args.spp or settings.spp
        start = time.perf_counter()
        image = render8(source, spp, args.seed, sized)
        if args.reference_from:
            reference = np.asarray(Image.open(Path(args.reference_from) /
                                              f"{Path(source).stem}-ref.png"), np.int16)
        else:
            reference = render8(source, spp * args.ref_factor, args.seed + 1, sized)
        m = measure(image, reference)
        if args.save:
            save_pngs(Path(args.save), Path(source).stem, image, reference)
        print(f"| {Path(source).stem} | {settings.width}x{settings.height} | {spp} | "
              f"{m['flat']} ({100 * m['flat'] / m['pixels']:.0f} %) | {m['image'][0]} | "
              f"{m['image'][1]} | {m['noise']:.2f} | {spp * args.ref_factor} | "
              f"{m['reference'][0]} | {m['reference'][1]} | "
              f"{time.perf_counter() - start:.0f} |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
