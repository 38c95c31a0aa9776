"""The ``holorender`` command's flags: every subcommand, with an example in its ``--help``.

The flags of the settings -- render settings, spherizing, point clouds, atoms -- are made from the
option classes' fields (:mod:`holorender.core.config`): their help text and default come from
there, and so does the check of a flag's text, so ``--spp 0`` and ``--spp high`` are refused
as ``--spp: must be a whole number >= 1, got ...``. Any error in the command line is one line
and a hint to ``--help`` (:class:`UsageError`).
"""

from __future__ import annotations

import argparse
import difflib
import textwrap

from .. import __version__
from ..anim.frames import FRAME_TYPES
from ..anim.video import DEFAULT_FPS, FPS
from ..sources.atoms.style import AtomOptions
from ..app.stills import FORMATS
from ..anim.trajectory import FRAME_ON, SEEDS
from ..app.film import ORBIT
from ..app.turntable import DEGREES, FRAMES
from ..core.config import CORNERS, Boolean, Choice, Invalid, Number, Optional, OverlayOptions, \
    RenderSettings, Whole
from ..sources.objects import SpherizeOptions
from ..sources.pointcloud import CloudOptions
from ..view.security import TOKEN, TOKEN_RULE

GROUP_TITLES = {
    "image": "image",
    "camera": "camera (default: framed on the spheres)",
    "scene": "scene",
    "spherize": "spherizing objects (meshes, .iof, .tfo)",
    "cloud": "point clouds (.ply without radius, .npy .npz .xyz .txt .csv .las)",
    "atoms": "molecules, crystals and simulations (PDB, mmCIF, CIF, extended XYZ, POSCAR, "
             "LAMMPS dumps, GSD; a NAME is an element, or a type in a file of types)",
    "overlays": "overlays, drawn over a PNG, an EXR's layer of their own (a CORNER is "
                + ", ".join(CORNERS) + "; sizes are shares of the image height)",
}
SCENE_OPTIONS = (RenderSettings, SpherizeOptions, CloudOptions, AtomOptions, OverlayOptions)
# the viewer draws no overlays: its flags are the rest
VIEW_OPTIONS = (RenderSettings, SpherizeOptions, CloudOptions, AtomOptions)
SOURCE_HELP = ("sphere file (.scf, .ply), object file to spherize on the way (mesh, .iof, "
               ".tfo), point cloud, molecule, crystal or simulation (one frame: --frame), or "
               "scene file (.toml naming its source)")


class UsageError(Exception):
    """A command line that cannot be parsed: ``(prog, message)``."""


class HelpFormatter(argparse.HelpFormatter):
    """Wraps the description's lines to the terminal; keeps the examples' lines (indented)
    as they are."""

    def _fill_text(self, text, width, indent):
        return "\n".join(line if line.startswith("  ") or not line else
                         textwrap.fill(line, width, initial_indent=indent, subsequent_indent=indent)
                         for line in text.splitlines())


class Parser(argparse.ArgumentParser):
    """An argparse parser whose errors are raised (:class:`UsageError`), not printed with
    the whole usage."""

    def __init__(self, *args, **kwargs):
        kwargs.setdefault("formatter_class", HelpFormatter)
        super().__init__(*args, **kwargs)

    def error(self, message):
        raise UsageError(self.prog, message)


def flag(key: str) -> str:
    """The flag of a setting: ``max_depth`` -> ``--max-depth``."""
    return "--" + key.replace("_", "-")


def text_type(check):
    """An argparse ``type`` that checks a flag's text with an option's check."""
    def parse(text):
        try:
            return check.parse(text)
        except Invalid as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None
    return parse


def token_type(text: str) -> str:
    """``--token``'s check; its error does not repeat the secret."""
    if not TOKEN.fullmatch(text):
        raise argparse.ArgumentTypeError(f"must be {TOKEN_RULE} (it goes in the URL as it is)")
    return text


def shown_default(f) -> str:
    spec = f.metadata["spec"]
    if spec.shown is not None:
        return spec.shown
    value = f.default
    if isinstance(value, bool):
        return "on" if value else "off"
    if isinstance(value, tuple):
        return ",".join(f"{v:g}" for v in value)
    if isinstance(value, float):
        return f"{value:g}"
    return str(value)


def add_option_flags(cmd, groups=SCENE_OPTIONS) -> None:
    """A flag for every field (with ``flag``) of the option classes ``groups``; a key two
    classes share (``color``, ``seed``) has one flag, which sets both."""
    seen, argument_groups = set(), {}
    for group in groups:
        for key, f in group.fields().items():
            spec = f.metadata["spec"]
            if not spec.flag or key in seen:
                continue
            seen.add(key)
            g = argument_groups.get(spec.group)
            if g is None:
                g = argument_groups[spec.group] = cmd.add_argument_group(GROUP_TITLES[spec.group])
            help_ = f"{spec.help} (default {shown_default(f)})".replace("%", "%%")
            check = spec.check.inner if isinstance(spec.check, Optional) else spec.check
            if isinstance(check, Boolean):  # --ground/--no-ground; --normalize
                action = argparse.BooleanOptionalAction if f.default is None else "store_true"
                g.add_argument(flag(key), dest=key, action=action, default=None, help=help_)
                continue
            metavar = spec.metavar or ("{" + ",".join(check.options) + "}"
                                       if isinstance(check, Choice) else None)
            # (a repeatable setting, --slice: each flag given adds one)
            action = "append" if getattr(check, "repeatable", False) else "store"
            g.add_argument(flag(key), dest=key, type=text_type(spec.check), metavar=metavar,
                           default=None, action=action, help=help_)


def add_sources(cmd, many: bool = True) -> None:
    cmd.add_argument("sources", nargs="+" if many else 1, metavar="SOURCE", help=SOURCE_HELP)


def add_quiet(cmd) -> None:
    cmd.add_argument("-q", "--quiet", action="store_true", help="print nothing but errors")


def add_outputs(cmd) -> None:
    out = cmd.add_mutually_exclusive_group()
    out.add_argument("-o", "--output", metavar="IMAGE",
                     help="output image, .png or .exr (one SOURCE; default: SOURCE's name as .png)")
    out.add_argument("--out-dir", metavar="DIR",
                     help="folder for the images of many sources (created if missing)")
    cmd.add_argument("--format", choices=FORMATS, default="png",
                     help="image type with --out-dir or without -o (default: png)")


def add_scheduler(cmd, what: str) -> None:
    """``--scheduler`` and the TLS files for a ``tls://`` one, in a group of their own."""
    g = cmd.add_argument_group(
        "cluster", "A plain tcp:// scheduler runs pickled work from anyone who can reach its "
                   "port: keep it on loopback or a private network, or use tls:// with the "
                   "cluster's CA and a client certificate signed by it:\n"
                   "    --scheduler tls://HOST:8786 --tls-ca-file ca.pem --tls-cert me.pem "
                   "--tls-key me-key.pem")
    g.add_argument("--scheduler", metavar="ADDRESS",
                   help=f"render {what} on the Dask distributed cluster whose scheduler is at "
                        "ADDRESS (tcp://host:8786, or tls://host:8786 with the --tls-* files); "
                        "the files are written here")
    g.add_argument("--tls-ca-file", metavar="PEM",
                   help="with a tls:// --scheduler: the cluster's CA certificate, which signed "
                        "the scheduler's certificate and this client's")
    g.add_argument("--tls-cert", metavar="PEM",
                   help="with a tls:// --scheduler: this client's certificate (the scheduler "
                        "lets in only clients with one signed by the CA)")
    g.add_argument("--tls-key", metavar="PEM",
                   help="with a tls:// --scheduler: the unencrypted private key of the "
                        "certificate (leave out if the --tls-cert file holds it)")


def build_parser() -> Parser:
    """The whole parser; each subcommand's ``run`` names its function in
    :mod:`holorender.cli.commands`."""
    parser = Parser(prog="holorender", description="Path-traced images made solely of spheres.",
                    epilog="Run 'holorender COMMAND --help' for a command's flags and an example.")
    parser.add_argument("--version", action="version", version=f"holorender {__version__}")
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND",
                                     parser_class=Parser)

    cmd = commands.add_parser(
        "render", help="path-trace sources into PNG or EXR stills",
        description="Path-trace sphere files (.scf, .ply), objects (meshes, .iof, .tfo), point "
                    "clouds or scene files (.toml) into stills. The output type follows the "
                    "extension: .png (sRGB, 8 bit) or .exr (linear float, with albedo, normal, "
                    "depth, variance and samples-per-pixel layers).",
        epilog="examples:\n"
               "  holorender render scenes/palm.scf -o palm.png\n"
               "  holorender render scenes/palm.toml --spp 256 --material plastic -o palm.exr\n"
               "  holorender render scenes/palm.toml --spp 1024 --noise-threshold 0.02\n"
               "  holorender render scenes/palm.toml --spp 4096 --time-limit 60\n"
               "  holorender render a.scf b.scf c.ply --out-dir stills/ --format exr\n"
               "  holorender render a.ply b.ply c.ply --out-dir figs/ --look paper "
               "--grid grid.png --labels\n"
               "  holorender render big.toml -o big.exr --scheduler tcp://HOST:8786\n"
               "  holorender render big.toml -o big.exr --scheduler tls://HOST:8786 "
               "--tls-ca-file ca.pem --tls-cert me.pem --tls-key me-key.pem\n"
               "  holorender render scenes/fig15-mesh-filled.toml --as-mesh -o mesh.png\n"
               "  holorender render scenes/fig15-mesh-filled.toml --compare -o fig15.png\n"
               "  holorender render scenes/molecule.toml -o molecule.png\n"
               "  holorender render scenes/atoms.toml --projection orthographic "
               "--standard-view front -o front.png\n"
               "  holorender render scenes/palm.toml --aperture 0.15 --focus auto -o dof.png\n"
               "  holorender render scenes/4e43.pdb.gz --hide water --atom-color-by chain "
               "-o 4e43.png\n"
               "  holorender render scenes/cristobalite.cif --atom-style ball-and-stick "
               "--repeat 2,2,2 -o sio2.png\n"
               "  holorender render scenes/lj.dump --frame -1 --atom-colors 1=0.9,0.5,0.1 "
               "-o lj.png\n"
               "  holorender render scenes/4e43.pdb.gz --hide water --atom-color-by b_factor "
               "--legend --tripod -o 4e43-b.png\n"
               "  holorender render scenes/lj.dump --frame 2 --label 'step {timestep}' "
               "--projection orthographic --scale-bar --scale-bar-unit σ -o lj.png\n"
               "  holorender render scan.ply --map emission=temperature --emission-colormap "
               "inferno -o scan.png")
    add_sources(cmd)
    add_outputs(cmd)
    add_quiet(cmd)
    add_scheduler(cmd, "the images (one image: its passes shared out over the workers)")
    cmd.add_argument("--grid", metavar="PNG",
                     help="after rendering, tile the images into this one figure (.png); the "
                          "sources then share one camera (the same scale and view) and their "
                          "clouds one point radius")
    cmd.add_argument("--labels", action="store_true",
                     help="with --grid: write each source's name under its image")
    cmd.add_argument("--compare", action="store_true",
                     help="a mesh source as itself and as its spheres, side by side in one "
                          "figure (-o, default SOURCE-compare.png): the thesis' Figure 15")
    add_option_flags(cmd)
    cmd.set_defaults(run="render", preview=False)

    cmd = commands.add_parser(
        "preview", help="a quick low-sample look at a source",
        description="Render a quick look: 4 samples per pixel, half resolution, at most 3 "
                    "bounces, unless flags say otherwise. Writes SOURCE-preview.png unless -o "
                    "says where.",
        epilog="example:\n  holorender preview scenes/palm.scf")
    add_sources(cmd)
    add_outputs(cmd)
    add_quiet(cmd)
    add_option_flags(cmd)
    cmd.set_defaults(run="render", preview=True, scheduler=None, tls_ca_file=None,
                     tls_cert=None, tls_key=None, grid=None, labels=False, compare=False)

    cmd = commands.add_parser(
        "spherize", help="turn a mesh, .iof, .tfo or atoms into a sphere scene file",
        description="Build objects of spheres (the thesis' CreateSceneFile): a mesh (.off .obj "
                    ".ply .stl .glb), an .iof or a .tfo file becomes spheres, each "
                    "Phong-shaded, written as .scf (or a .ply of spheres); a molecule, "
                    "crystal or simulation file becomes its atoms' (and bonds') spheres.",
        epilog="examples:\n"
               "  holorender spherize scenes/bunny_adaptive.off -o bunny.scf --quality 3 --radius 0.002\n"
               "  holorender spherize scenes/tetrahedron-solid.tfo -o tet.scf --quality 2\n"
               "  holorender spherize scenes/chamfer-cube.off -o cube.scf --fill thesis   # FilledTriangle3\n"
               "  holorender spherize model.off -o model.scf --fill frame --shading flat --color 0.9,0.5,0.1\n"
               "  holorender spherize scenes/2juy.pdb.gz -o 2juy.scf --atom-style ball-and-stick")
    cmd.add_argument("source", metavar="SOURCE",
                     help="mesh, .iof or .tfo file, or a molecule, crystal or simulation")
    cmd.add_argument("-o", "--output", required=True, metavar="SPHERES",
                     help="sphere file to write, .scf or .ply")
    add_quiet(cmd)
    add_option_flags(cmd, (SpherizeOptions, AtomOptions))
    cmd.set_defaults(run="spherize")

    cmd = commands.add_parser(
        "convert", help="write a mesh's triangles with vertex normals as .iof",
        description="The thesis' OFFConverter: read a mesh, triangulate its faces (non-convex "
                    "ones correctly), compute area-weighted vertex normals, write .iof (three "
                    "lines a triangle, 'x y z nx ny nz' each).",
        epilog="example:\n  holorender convert scenes/L.off -o L.iof")
    cmd.add_argument("source", metavar="MESH", help="mesh file (.off .obj .ply .stl .glb)")
    cmd.add_argument("-o", "--output", required=True, metavar="IOF", help=".iof file to write")
    add_quiet(cmd)
    cmd.set_defaults(run="convert")

    cmd = commands.add_parser(
        "turntable", help="frames of the camera circling the spheres, and a video of them",
        description="Render an orbit: the camera circles the spheres' center at the framing "
                    "distance (or --distance, --elevation, --fov; --azimuth is the start) in "
                    "--frames steps over --degrees, or --spin turns the spheres in front of a "
                    "still camera. Frames are written as OUT/frame_0000.png ... (atomically); "
                    "--video makes an MP4 (H.264) or a looping GIF of them. Every setting of "
                    "'render' applies. The first Ctrl-C finishes the current frame and stops; "
                    "--resume then renders only the frames that are missing.",
        epilog="examples:\n"
               "  holorender turntable scenes/palm.scf --frames 120 --out frames/ --video palm.mp4\n"
               "  holorender turntable scenes/palm.toml --frames 60 --out frames/ --spin --video palm.gif --fps 20\n"
               "  holorender turntable scenes/palm.scf --frames 120 --out frames/ --frames-range 0:60\n"
               "  holorender turntable scenes/palm.scf --frames 120 --out frames/ --resume --video palm.mp4\n"
               "  holorender turntable scenes/atoms.toml --frames 60 --out frames/ "
               "--projection orthographic\n"
               "  holorender turntable scenes/crystal.toml --frames 60 --out frames/ --tripod "
               "--legend --video crystal.mp4\n"
               "  holorender turntable scenes/palm.toml --frames 120 --out frames/ "
               "--scheduler tls://HOST:8786 --tls-ca-file ca.pem --tls-cert me.pem "
               "--tls-key me-key.pem")
    add_sources(cmd, many=False)
    g = cmd.add_argument_group("turntable")
    g.add_argument("--frames", type=text_type(FRAMES), default=120, metavar="N",
                   help="frames in the whole orbit (default 120)")
    g.add_argument("--out", required=True, metavar="DIR",
                   help="folder for the frames (created if missing)")
    g.add_argument("--video", metavar="FILE", help="also write a video of all frames: .mp4 or .gif")
    g.add_argument("--degrees", type=text_type(DEGREES), default=360.0,
                   help="angle the orbit covers (default 360: the last frame is one step "
                        "before the first, so the video loops)")
    g.add_argument("--spin", action="store_true",
                   help="turn the spheres instead of the camera (the lights stay put)")
    g.add_argument("--fps", type=text_type(FPS), default=DEFAULT_FPS,
                   help="video frame rate (default 30)")
    g.add_argument("--format", choices=FRAME_TYPES, default="png", help="frame type (default png)")
    g.add_argument("--resume", action="store_true",
                   help="keep the frames already complete in DIR, render the rest")
    g.add_argument("--frames-range", metavar="A:B",
                   help="render only frames A..B-1 of the orbit (a Python slice: 0:60, 60:, "
                        "--frames-range=-10: for the last ten)")
    add_quiet(g)
    add_scheduler(cmd, "the frames")
    add_option_flags(cmd)
    cmd.set_defaults(run="turntable")

    cmd = commands.add_parser(
        "animate", help="a film of a simulation: one frame per timestep, and a video",
        description="Render a film of a trajectory: each frame of a LAMMPS dump, GSD file, "
                    "multi-frame extended XYZ or multi-model PDB (or of a topology's "
                    "--trajectory: DCD, XTC, TRR, through MDAnalysis, pip install "
                    "'holorender[md]') one image, OUT/frame_0000.png ... (atomically), under "
                    "one camera framed on every frame's atoms, colors by a property over one "
                    "range for the whole film; --video makes an MP4 or a looping GIF. The "
                    "scene is built once and the spheres moved between frames. Every setting "
                    "of 'render' applies. The first Ctrl-C finishes the current frame and "
                    "stops; --resume then renders only the frames that are missing.",
        epilog="examples:\n"
               "  holorender animate scenes/lj.dump -o frames/ --video lj.mp4\n"
               "  holorender animate scenes/lj-film.toml -o frames/ --label "
               "'step {timestep} ({frame} of {frames})' --video lj.gif\n"
               "  holorender animate scenes/tip125_tric_C36.psf --trajectory "
               "scenes/tip125_tric_C36.dcd -o frames/ --orbit 90 --video water.gif --fps 10\n"
               "  holorender animate traj.gsd -o frames/ --frames 0:1000:10 --atom-color-by "
               "charge --video traj.mp4\n"
               "  holorender animate scenes/water-film.toml -o frames/ --resume --video water.mp4\n"
               "  holorender animate traj.dump -o frames/ --scheduler tcp://HOST:8786")
    add_sources(cmd, many=False)
    g = cmd.add_argument_group("film")
    g.add_argument("-o", "--out", required=True, metavar="DIR",
                   help="folder for the frames (created if missing)")
    g.add_argument("--frames", metavar="START:STOP:STEP",
                   help="the trajectory's frames to show, a Python slice (0:100:2, ::10, "
                        "--frames=-50: for the last fifty; default: all)")
    g.add_argument("--video", metavar="FILE", help="also write a video of the film: .mp4 or .gif")
    g.add_argument("--fps", type=text_type(FPS), default=DEFAULT_FPS,
                   help="video frame rate (default 30)")
    g.add_argument("--orbit", type=text_type(ORBIT), default=0.0, metavar="DEGREES",
                   help="the camera turns this far about the scene while time runs (default 0: "
                        "it holds still); the lights stay with the scene")
    g.add_argument("--lights-follow", action="store_true",
                   help="with --orbit: the lights turn with the camera (the spheres turn in "
                        "front of a still camera and lights)")
    g.add_argument("--frame-on", choices=FRAME_ON, default="all",
                   help="frame the camera on the bounds of all frames (default; reads every "
                        "frame once first) or of the first")
    g.add_argument("--seeds", choices=SEEDS, default="auto",
                   help="the frames' samples: same (one seed for every frame: what does not "
                        "move does not shimmer), fresh (a seed per frame), auto (same, fresh "
                        "with --orbit; default)")
    g.add_argument("--format", choices=FRAME_TYPES, default="png", help="frame type (default png)")
    g.add_argument("--resume", action="store_true",
                   help="keep the frames already complete in DIR, render the rest")
    add_quiet(g)
    add_scheduler(cmd, "the frames (the trajectory is read on the workers, at the same path)")
    add_option_flags(cmd)
    cmd.set_defaults(run="animate")

    cmd = commands.add_parser(
        "view", help="an interactive, path-traced viewer in the browser",
        description="Serve a page on 127.0.0.1 that shows the source path-traced by the fast "
                    "path and follows the mouse: drag to orbit, shift-drag or right-drag to "
                    "pan, the wheel or a pinch to zoom, double-click to center on a point. While the "
                    "camera moves, quick frames follow it; when it stops, samples gather up "
                    "to --spp. Pickers change the look, material, lighting and background; "
                    "'Save view' writes a .toml scene file that 'holorender render' renders "
                    "as seen, 'Render' renders the still from the page; both go into one "
                    "folder, by file name, and replace a file the server did not write only "
                    "once the page confirms. The render flags set the image size, the "
                    "samples and the rest; Ctrl-C stops the server.\n\n"
                    "The server answers only the page it handed out: the URL it prints (and "
                    "opens) carries a token made for this launch, and requests that lack it, "
                    "or come from another web page or host name, are refused.",
        epilog="examples:\n"
               "  holorender view scenes/palm.toml\n"
               "  holorender view scenes/atoms.scf --width 480 --height 360 --spp 256 "
               "--port 8800 --no-browser\n"
               "  holorender view scenes/bunny_adaptive.off --quality 2\n"
               "  holorender view scenes/palm.toml --out-dir shots/   # views and stills "
               "go into shots/\n"
               "  holorender view scenes/palm.toml --port 8800 --token palm-bookmark-0123456789"
               "   # a URL that stays the same\n"
               "  holorender view scenes/atoms.toml --projection orthographic\n"
               "  holorender view scenes/dof.toml --aperture 0.2")
    add_sources(cmd, many=False)
    cmd.add_argument("--port", type=text_type(Whole(0, 65536, "a port, 0 .. 65535")), default=0,
                     help="port on 127.0.0.1 (default: a free one)")
    cmd.add_argument("--browser", action=argparse.BooleanOptionalAction, default=True,
                     help="open the page in the default browser (default: on)")
    cmd.add_argument("--token", type=token_type, metavar="TOKEN",
                     help="the secret the page's URL carries (default: a new random one each "
                          f"launch); {TOKEN_RULE}. A fixed one keeps a bookmark working from "
                          "launch to launch; mind that other users of the machine can read a "
                          "command line (ps)")
    cmd.add_argument("--out-dir", metavar="DIR",
                     help="the folder the page's saved views and stills go into, by file name "
                          "(default: the folder view is started in; created if missing)")
    add_quiet(cmd)
    add_option_flags(cmd, VIEW_OPTIONS)
    cmd.set_defaults(run="view")

    cmd = commands.add_parser(
        "video", help="make a video of frames already on disk",
        description="Write the frames FRAMES_DIR/frame_0000.png, frame_0001.png, ... (or .exr) "
                    "as an MP4 (H.264) or a looping GIF, without rendering. The frames must be "
                    "numbered from 0 without gaps; transparent frames are put on white.",
        epilog="examples:\n"
               "  holorender video frames/ -o palm.mp4\n"
               "  holorender video frames/ -o palm.gif --fps 15")
    cmd.add_argument("folder", metavar="FRAMES_DIR", help="folder of frame_NNNN.png/.exr files")
    cmd.add_argument("-o", "--output", required=True, metavar="VIDEO", help=".mp4 or .gif to write")
    cmd.add_argument("--fps", type=text_type(FPS), default=DEFAULT_FPS,
                     help="frame rate (default 30)")
    cmd.add_argument("--format", choices=FRAME_TYPES,
                     help="use these frames (default: png if there are any, else exr)")
    cmd.add_argument("--exposure", type=text_type(Number()), default=0.0,
                     help="stops of exposure for EXR frames (default 0)")
    add_quiet(cmd)
    cmd.set_defaults(run="video")

    cmd = commands.add_parser(
        "golden", help="golden-image regression checks of the scene catalogue",
        description="Render the scenes of a catalogue (scenes/*.toml) small and compare each "
                    "with its golden image golden/NAME.exr, or write the goldens.",
        epilog="examples:\n  holorender golden check\n  holorender golden update palm")
    actions = cmd.add_subparsers(dest="golden_command", required=True, metavar="ACTION",
                                 parser_class=Parser)
    for name, help_, description, example in (
            ("check", "compare renders with the goldens",
             "Render each SCENE at its golden settings and compare it with its golden: mean "
             "FLIP, the relative error of the image mean, and the fraction of pixels (and "
             "pixel blocks) beyond k standard errors. One line per scene; exit status 1 and "
             "a report folder (index.html) when any fails.",
             "  holorender golden check\n  holorender golden check palm atoms --report /tmp/report"),
            ("update", "render and write goldens",
             "Render each SCENE at its golden settings and write golden/NAME.exr atomically; "
             "says for each whether it is new, changed (with the figures) or unchanged.",
             "  holorender golden update palm\n  holorender golden update   # every scene")):
        action = actions.add_parser(name, help=help_, description=description,
                                    epilog="examples:\n" + example)
        action.add_argument("scenes", nargs="*", metavar="SCENE",
                            help="a scene name (palm) or .toml path (default: every "
                                 "--scenes/*.toml)")
        action.add_argument("--scenes", dest="scenes_dir", default="scenes", metavar="DIR",
                            help="the catalogue folder (default: scenes)")
        action.add_argument("--golden", dest="golden_dir", default="golden", metavar="DIR",
                            help="the goldens' folder (default: golden)")
        if name == "check":
            action.add_argument("--report", dest="report_dir", default="golden-report",
                                metavar="DIR", help="where a failure's report goes "
                                                    "(default: golden-report)")
        action.add_argument("-q", "--quiet", action="store_true",
                            help="print only failures" if name == "check" else "print only changes")
        action.set_defaults(run="golden")
    return parser


def usage_message(parser: Parser, argv: list[str], prog: str, message: str) -> str:
    """One line for an error in the command line: the message (``argument --spp: X`` said
    as ``--spp: X``; an unknown flag with the closest known one), then where help is."""
    if message.startswith("argument "):
        message = message[len("argument "):]
    command = _command(parser, argv)
    if command is not None and prog == parser.prog:
        prog = command.prog  # an unknown flag is found by the top parser: name the command
    if message.startswith("unrecognized arguments:") and command is not None:
        known = [s for a in command._actions for s in a.option_strings]
        for word in message.split(":", 1)[1].split():
            close = difflib.get_close_matches(word.split("=")[0], known, n=1)
            if close:
                message += f" (did you mean {close[0]}?)"
                break
    return f"{message}; see '{prog} --help'"


def _command(parser: Parser, argv: list[str]):
    """The subcommand's parser named in ``argv`` (``golden check`` too), or None."""
    choices = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction)).choices
    words = [a for a in argv if not a.startswith("-")]
    if not words or words[0] not in choices:
        return None
    found = choices[words[0]]
    inner = [a for a in found._actions if isinstance(a, argparse._SubParsersAction)]
    if inner and len(words) > 1 and words[1] in inner[0].choices:
        found = inner[0].choices[words[1]]
    return found
