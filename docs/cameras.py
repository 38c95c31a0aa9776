"""The manual's figure of the cameras: ``python docs/cameras.py`` writes ``docs/cameras.png``.

The lattice of ``scenes/atoms.scf`` from the front in perspective and orthographically (its
back rows hide behind the front one), along its diagonal orthographically (the catalogue's
``ortho-figure.toml``), and the catalogue's ``dof.toml``: a lens focused on the nearest
atoms, beside the same view through a pinhole.
"""

from pathlib import Path

import holorender as hr
from holorender.app.figure import save_grid
from holorender.renderer.film import display_image

ROOT = Path(__file__).resolve().parents[1]
SCENES = ROOT / "scenes"


def main() -> None:
    panels = [("atoms.toml", dict(standard_view="front", material="plastic"),
               "--standard-view front"),
              ("atoms.toml", dict(standard_view="front", material="plastic",
                                  projection="orthographic"),
               "--standard-view front --projection orthographic"),
              ("ortho-figure.toml", {}, "ortho-figure.toml: orthographic, iso"),
              ("dof.toml", dict(aperture=0.0), "dof.toml with --aperture 0"),
              ("dof.toml", {}, "dof.toml: --aperture 0.2 --focus auto")]
    tiles = []
    for scene, settings, _ in panels:
        result = hr.render(SCENES / scene, width=320, height=240, spp=128, aovs=False,
                           progress=False, **settings)
        tiles.append(display_image(result.rgb, result.alpha, 0.0))
    print(save_grid(ROOT / "docs" / "cameras.png", tiles, columns=3,
                    labels=[label for _, _, label in panels]))


if __name__ == "__main__":
    main()
