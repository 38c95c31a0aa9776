"""The ``holorender`` command: a thin layer that parses flags and calls the Python API."""

from __future__ import annotations

import argparse
import re
import sys
import time
from pathlib import Path

import numpy as np

from . import __version__
from .config import (BACKENDS, LIGHTINGS, LOOKS, MATERIALS, SAMPLERS, UP_AXES, load_scene_toml,
                     settings_from)
from .errors import InputError
from .formats import write_spheres
from .formats.iof import mesh_to_iof_arrays, write_iof
from .formats.mesh import read_mesh
from .render import render, save_result
from .pointcloud import COLOR_BY, cloud_options, load_cloud
from .render.film import check_output_path
from .sources import is_cloud_file, load_source, load_sources
from .spheres import SphereSet
from .spherize import FILLS, MAX_SPHERES, OPTION_KEYS, SHADINGS, spherize_options

# preview: a quick look, not a production still
PREVIEW = {"spp": 4, "max_depth": 3, "scale": 0.5}


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    args.argv = list(sys.argv[1:] if argv is None else argv)  # for the turntable's resume hint
    try:
        return args.run(args)
    except InputError as exc:
        print(f"holorender: error: {exc}", file=sys.stderr)
        return 2


# --------------------------------------------------------------------------- parser
def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="holorender",
        description="Path-traced images made solely of spheres.",
        epilog="Run 'holorender COMMAND --help' for a command's flags and an example.")
    parser.add_argument("--version", action="version", version=f"holorender {__version__}")
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    render_cmd = commands.add_parser(
        "render", help="path-trace sphere files into PNG or EXR stills",
        description="Path-trace sphere files (.scf, .ply) or scene files (.toml) into stills. "
                    "The output type follows the extension: .png (sRGB, 8 bit) or .exr "
                    "(linear float, with albedo, normal and depth layers).",
        epilog="examples:\n"
               "  holorender render scenes/palm.scf -o palm.png\n"
               "  holorender render scenes/palm.toml --spp 256 --material plastic -o palm.exr\n"
               "  holorender render a.scf b.scf c.ply --out-dir stills/ --format exr\n"
               "  holorender render a.ply b.ply c.ply --out-dir figs/ --look paper --grid grid.png --labels",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    add_sources(render_cmd)
    add_scene_flags(render_cmd)
    render_cmd.add_argument("--scheduler", metavar="ADDRESS",
                            help="render on the Dask distributed cluster whose scheduler is at "
                                 "ADDRESS (tcp://host:8786); the images are written here")
    render_cmd.add_argument("--grid", metavar="PNG",
                            help="after rendering, tile the images into this one figure (.png); "
                                 "the sources then share one camera (the same scale and view) "
                                 "and their clouds one point radius")
    render_cmd.add_argument("--labels", action="store_true",
                            help="with --grid: write each source's name under its image")
    render_cmd.set_defaults(run=run_render, preview=False)

    preview_cmd = commands.add_parser(
        "preview", help="a quick low-sample look at a sphere file",
        description=f"Render a quick look: {PREVIEW['spp']} samples per pixel, half "
                    f"resolution, {PREVIEW['max_depth']} bounces, unless flags say otherwise. "
                    "Writes SOURCE-preview.png unless -o says where.",
        epilog="example:\n  holorender preview scenes/palm.scf",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    add_sources(preview_cmd)
    add_scene_flags(preview_cmd)
    preview_cmd.set_defaults(run=run_render, preview=True)

    spherize_cmd = commands.add_parser(
        "spherize", help="turn a mesh, .iof or .tfo into a sphere scene file",
        description="Build objects of spheres (the thesis' CreateSceneFile): a mesh (.off "
                    ".obj .ply .stl .glb), an .iof or a .tfo file becomes spheres, each "
                    "Phong-shaded, written as .scf (or a .ply point cloud of spheres).",
        epilog="examples:\n"
               "  holorender spherize ../shared/models/bunny_adaptive.off -o bunny.scf --quality 3 --radius 0.002\n"
               "  holorender spherize scenes/tetrahedron-solid.tfo -o tet.scf --quality 2\n"
               "  holorender spherize model.off -o model.scf --fill frame --shading flat --color 0.9,0.5,0.1",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    spherize_cmd.add_argument("source", metavar="SOURCE", help="mesh, .iof or .tfo file")
    spherize_cmd.add_argument("-o", "--output", required=True, metavar="SPHERES",
                              help="sphere file to write, .scf or .ply")
    spherize_cmd.add_argument("-q", "--quiet", action="store_true", help="print nothing but errors")
    add_spherize_flags(spherize_cmd)
    spherize_cmd.set_defaults(run=run_spherize)

    convert_cmd = commands.add_parser(
        "convert", help="write a mesh's triangles with vertex normals as .iof",
        description="The thesis' OFFConverter: read a mesh, triangulate its faces (non-convex "
                    "ones correctly), compute area-weighted vertex normals, write .iof "
                    "(three lines a triangle, 'x y z nx ny nz' each).",
        epilog="example:\n  holorender convert ../shared/models/L.off -o L.iof",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    convert_cmd.add_argument("source", metavar="MESH", help="mesh file (.off .obj .ply .stl .glb)")
    convert_cmd.add_argument("-o", "--output", required=True, metavar="IOF", help=".iof file to write")
    convert_cmd.add_argument("-q", "--quiet", action="store_true", help="print nothing but errors")
    convert_cmd.set_defaults(run=run_convert)

    from .animate import add_turntable_commands  # the turntable and video commands
    add_turntable_commands(commands)
    add_golden_commands(commands)
    return parser


def add_golden_commands(commands) -> None:
    golden_cmd = commands.add_parser(
        "golden", help="golden-image regression checks of the scene catalogue",
        description="Render the scenes of a catalogue (scenes/*.toml) small and compare each "
                    "with its golden image golden/NAME.exr, or write the goldens.",
        epilog="examples:\n  holorender golden check\n  holorender golden update palm",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    actions = golden_cmd.add_subparsers(dest="golden_command", required=True, metavar="ACTION")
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
        cmd = actions.add_parser(name, help=help_, description=description,
                                 epilog="examples:\n" + example,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
        cmd.add_argument("scenes", nargs="*", metavar="SCENE",
                         help="a scene name (palm) or .toml path (default: every --scenes/*.toml)")
        cmd.add_argument("--scenes", dest="scenes_dir", default="scenes", metavar="DIR",
                         help="the catalogue folder (default: scenes)")
        cmd.add_argument("--golden", dest="golden_dir", default="golden", metavar="DIR",
                         help="the goldens' folder (default: golden)")
        if name == "check":
            cmd.add_argument("--report", dest="report_dir", default="golden-report", metavar="DIR",
                             help="where a failure's report goes (default: golden-report)")
        cmd.add_argument("-q", "--quiet", action="store_true",
                         help="print only failures" if name == "check" else "print only changes")
        cmd.set_defaults(run=run_golden)


def add_scene_flags(cmd) -> None:
    """The flags of everything that renders a source: settings, spherizing, point clouds."""
    add_settings(cmd)
    add_spherize_flags(cmd)
    add_cloud_flags(cmd)


def add_cloud_flags(cmd) -> None:
    g = cmd.add_argument_group("point clouds (.ply without radius, .npy .npz .xyz .txt .csv .las)")
    g.add_argument("--point-radius", type=float,
                   help="every point's sphere radius (default: the file's, else half the "
                        "median nearest-neighbour distance)")
    g.add_argument("--normalize", action="store_true",
                   help="center the cloud and scale it to a unit box, as paper figures do")
    g.add_argument("--max-points", type=int, help="subsample (seeded, reproducible) to this many")
    g.add_argument("--color-by", choices=COLOR_BY,
                   help="file (default; position when it has none), position (RGB from XYZ), "
                        "height, property, or color (--color)")
    g.add_argument("--colormap", help="matplotlib colormap for height and property (default viridis)")
    g.add_argument("--property", help="the scalar property --color-by property uses")


def cloud_from(table: dict, args, where: str):
    """Point-cloud options: a scene file's ``[cloud]`` table, then the flags (``--color``
    doubles as the single color, ``--seed`` as the subsampling seed)."""
    values = dict(table)
    flags = {"point_radius": getattr(args, "point_radius", None),
             "normalize": getattr(args, "normalize", False) or None,
             "max_points": getattr(args, "max_points", None),
             "color_by": getattr(args, "color_by", None),
             "colormap": getattr(args, "colormap", None),
             "property": getattr(args, "property", None),
             "color": getattr(args, "color", None),
             "seed": getattr(args, "seed", None)}
    values.update({k: v for k, v in flags.items() if v is not None})
    return cloud_options(values, where)


def add_spherize_flags(cmd) -> None:
    g = cmd.add_argument_group("spherizing objects (meshes, .iof, .tfo)")
    g.add_argument("--quality", type=float,
                   help="below 1 the spheres leave gaps, at 1 they touch, above 1 they overlap (default 1)")
    g.add_argument("--radius", type=float,
                   help="sphere radius (default: a quarter of the median edge length, said)")
    g.add_argument("--fill", choices=FILLS, help="meshes: filled (default) or frame")
    g.add_argument("--shading", choices=SHADINGS,
                   help="thesis: per-sphere Phong (default); flat: --color; mesh: the file's colors")
    g.add_argument("--color", metavar="R,G,B", help="color of flat shading (default 0.8,0.8,0.8)")
    g.add_argument("--light", metavar="X,Y,Z", help="Phong light direction (default 0.1,0.2,-1)")
    g.add_argument("--view", metavar="X,Y,Z", help="Phong view direction (default 0,0,-1)")
    g.add_argument("--exponent", type=float, help="Phong specular exponent (default 6)")
    g.add_argument("--ambient", metavar="R,G,B", help="Phong ka per channel (default 1,0.3,0.3)")
    g.add_argument("--diffuse", metavar="R,G,B", help="Phong kd per channel (default 1,0.9,0)")
    g.add_argument("--specular", metavar="R,G,B", help="Phong ks per channel (default 1,0,0.6)")
    g.add_argument("--max-spheres", type=int,
                   help=f"refuse to make more spheres than this (default {MAX_SPHERES:,})")


def add_sources(cmd) -> None:
    cmd.add_argument("sources", nargs="+", metavar="SOURCE",
                     help="sphere file (.scf, .ply), object file to spherize on the way (mesh, "
                          ".iof, .tfo), or scene file (.toml naming its source)")
    out = cmd.add_mutually_exclusive_group()
    out.add_argument("-o", "--output", metavar="IMAGE",
                     help="output image, .png or .exr (one SOURCE; default: SOURCE's name as .png)")
    out.add_argument("--out-dir", metavar="DIR",
                     help="folder for the images of many sources (created if missing)")
    cmd.add_argument("--format", choices=("png", "exr"), default="png",
                     help="image type with --out-dir or without -o (default: png)")
    cmd.add_argument("-q", "--quiet", action="store_true", help="print nothing but errors")


def add_settings(cmd) -> None:
    g = cmd.add_argument_group("image")
    g.add_argument("--width", type=int, help="pixels (default 640)")
    g.add_argument("--height", type=int, help="pixels (default 480)")
    g.add_argument("--spp", type=int, help="samples per pixel (default 64)")
    g.add_argument("--seed", type=int, help="random seed; the same seed gives the same image (default 0)")
    g.add_argument("--max-depth", type=int, help="longest light path (default 8)")
    g.add_argument("--exposure", type=float, help="stops of exposure for PNG (default 0)")
    g.add_argument("--backend", choices=BACKENDS,
                   help="fast: one ellipsoids shape, holorender's integrator (default); "
                        "reference: one Mitsuba sphere per element, stock path tracer")
    g.add_argument("--sampler", choices=SAMPLERS, help="sample generator (default multijitter)")
    g.add_argument("--pass-spp", type=int, help="samples per pixel per progress pass (default: automatic)")
    g = cmd.add_argument_group("camera (default: framed on the spheres)")
    g.add_argument("--azimuth", type=float, help="degrees about the up axis (default 30)")
    g.add_argument("--elevation", type=float, help="degrees above the horizon (default 20)")
    g.add_argument("--distance", type=float, help="from the spheres' center (default: auto)")
    g.add_argument("--fov", type=float, help="field of view of the smaller side, degrees (default 35)")
    g.add_argument("--look-from", metavar="X,Y,Z", help="explicit camera position")
    g.add_argument("--look-at", metavar="X,Y,Z", help="explicit point to look at")
    g.add_argument("--up", choices=UP_AXES, help="the data's up axis (default y)")
    g = cmd.add_argument_group("scene")
    g.add_argument("--lighting", choices=LIGHTINGS, help="light preset (default studio)")
    g.add_argument("--material", choices=MATERIALS, help="sphere material (default matte)")
    g.add_argument("--look", choices=LOOKS,
                   help="shaded (default); holodeck: every sphere glows in exactly its color; "
                        "paper: the point-cloud figure (white backdrop, soft light and shadow, "
                        "slightly glossy spheres; the floor shows only its shadow, also over a "
                        "transparent or colored background)")
    g.add_argument("--background", metavar="BG",
                   help="environment (default), transparent, R,G,B in [0,1] or #rrggbb")
    g.add_argument("--ground", action=argparse.BooleanOptionalAction,
                   help="a floor under the spheres (default: on, off for holodeck and transparent)")


# --------------------------------------------------------------------------- running
SETTING_FLAGS = ("width", "height", "spp", "seed", "max_depth", "exposure", "backend", "sampler",
                 "pass_spp", "azimuth", "elevation", "distance", "fov", "look_from", "look_at",
                 "up", "lighting", "material", "look", "background", "ground")


def run_render(args) -> int:
    if args.output and len(args.sources) > 1:
        raise InputError("-o names one image: give one SOURCE, or --out-dir for many")
    overrides = {name: getattr(args, name) for name in SETTING_FLAGS}
    jobs = [job(source, args) for source in expand_batches(args.sources)]
    if args.output and len(jobs) > 1:
        raise InputError(f"{args.sources[0]}: holds a batch of {len(jobs)} point clouds; "
                         "give --out-dir for one image each")
    seen = {}
    for source, output in jobs:
        if seen.setdefault(output.resolve(), source) != source:
            raise InputError(f"{source}: {seen[output.resolve()]} would also be saved as "
                             f"{output}; give sources different names")
    if args.out_dir:
        Path(args.out_dir).mkdir(parents=True, exist_ok=True)
    grid = getattr(args, "grid", None)
    if getattr(args, "labels", False) and not grid:
        raise InputError("--labels labels the tiles of --grid: give --grid FILE.png too")
    if grid and Path(grid).suffix.lower() != ".png":
        raise InputError(f"{grid}: --grid writes a .png figure, not '{Path(grid).suffix}'")
    # a grid, and paper figures of several clouds: one scale and view
    figure = bool(grid) or (overrides["look"] == "paper" and len(jobs) > 1)
    if getattr(args, "scheduler", None):  # across machines; Dask only imported then
        from .cluster import render_stills_cluster
        return render_stills_cluster(jobs, overrides, args, figure=figure)
    if figure:
        return render_shared_frame(jobs, overrides, args)
    if len(jobs) == 1:
        # one still: any error is the run's error
        return render_one(*resolve(jobs[0], overrides, args), args)

    failed, started = [], time.perf_counter()
    for source, output in jobs:
        try:
            status = render_one(*resolve((source, output), overrides, args), args)
        except InputError as exc:
            print(f"holorender: error: {exc} (skipped)", file=sys.stderr)
            failed.append(source)
            continue
        if status == 130:  # Ctrl-C: the current image was saved, the batch stops
            return status
    done = len(jobs) - len(failed)
    if not args.quiet or failed:
        print(f"holorender: rendered {done} of {len(jobs)} images in "
              f"{time.perf_counter() - started:.1f} s"
              + (f"; failed: {', '.join(failed)}" if failed else ""), file=sys.stderr)
    return 2 if failed else 0


def resolve_jobs(jobs, overrides: dict, args, figure: bool = False):
    """Every job resolved (:func:`resolve`): ``([(source, spheres, settings, output)],
    failed sources)``; a source that fails is reported and skipped (with one source, its
    error is raised). ``figure``: the stills of one figure, given one camera (the union of
    the sources' bounds, unless the settings name a ``frame_to``) and one point radius
    (:func:`share_point_radius`)."""
    from .grid import common_frame

    failed, loaded = [], []
    for source, output in jobs:
        try:
            loaded.append((source, *resolve((source, output), overrides, args)))
        except InputError as exc:
            if len(jobs) == 1:
                raise
            print(f"holorender: error: {exc} (skipped)", file=sys.stderr)
            failed.append(source)
    if figure and loaded:
        loaded = share_point_radius(loaded, args)
        frame = common_frame([spheres for _, spheres, _, _ in loaded])
        loaded = [(source, spheres, settings.replace(frame_to=settings.frame_to or frame), output)
                  for source, spheres, settings, output in loaded]
    return loaded, failed


def render_shared_frame(jobs, overrides: dict, args) -> int:
    """A figure (:func:`resolve_jobs`), rendered here, then tiled into ``args.grid`` if
    given; sources that fail are skipped."""
    started = time.perf_counter()
    loaded, failed = resolve_jobs(jobs, overrides, args, figure=True)
    if not loaded:
        return 2
    written = []
    for source, spheres, settings, output in loaded:
        status = render_one(spheres, settings, output, args)
        written.append((source, output, settings.exposure))
        if status == 130:  # Ctrl-C: the current image was saved, the batch (and grid) stops
            return status
    grid = getattr(args, "grid", None)
    if grid:
        save_figure(grid, [(output, exposure) for _, output, exposure in written], args.labels)
    if not args.quiet or failed:
        print(f"holorender: rendered {len(written)} of {len(jobs)} images in "
              f"{time.perf_counter() - started:.1f} s" + (f", tiled into {grid}" if grid else "")
              + (f"; failed: {', '.join(failed)}" if failed else ""), file=sys.stderr)
    return 2 if failed else 0


def share_point_radius(loaded: list, args) -> list:
    """The ``(source, spheres, settings, output)`` of one figure with its point clouds
    sized by their spacing given one radius, the median of theirs, so that they render at
    one scale as they do with one camera. Clouds with radii of their own (in the file, a
    point radius asked for) keep them."""
    spaced = [i for i, (source, *_rest) in enumerate(loaded) if sized_by_spacing(source, args)]
    if len(spaced) < 2:
        return loaded
    radius = float(np.median([loaded[i][1].radii[0] for i in spaced]))
    loaded = list(loaded)
    for i in spaced:
        source, spheres, settings, output = loaded[i]
        radii = np.full(len(spheres), radius, dtype=np.float32)
        loaded[i] = (source, SphereSet(spheres.centers, radii, spheres.colors), settings, output)
    if not args.quiet:
        print(f"holorender: the {len(spaced)} point clouds share one radius, {radius:.6g} (the "
              f"median of their own; --point-radius sets another)", file=sys.stderr)
    return loaded


def sized_by_spacing(source: str, args) -> bool:
    """Whether :func:`resolve` sizes the points of ``source`` by their spacing: a point
    cloud without radii in its file, and no point radius asked for."""
    sphere_file, toml_values, index = scene_source(source)
    if not is_cloud_file(sphere_file):
        return False
    if cloud_from(toml_values.get("cloud", {}), args, source).point_radius is not None:
        return False
    return load_cloud(sphere_file)[index or 0].radii is None


def save_figure(grid, written, labels: bool) -> None:
    """Tile the images ``written`` (``[(path, exposure)]``, in order) into the PNG ``grid``,
    each labelled with its file's stem if ``labels``."""
    from .grid import save_grid

    images = [grid_tile(output, exposure) for output, exposure in written]
    save_grid(grid, images, labels=[output.stem for output, _ in written] if labels else None)


def grid_tile(output: Path, exposure: float = 0.0):
    """A written image as 8-bit RGB(A) for the grid (EXR: tone-mapped as its PNG would be)."""
    if output.suffix.lower() == ".exr":
        from .render.film import read_exr, to_srgb8, unpremultiply
        layers = read_exr(output)
        alpha = layers.get("alpha")
        if alpha is None:
            return to_srgb8(layers["rgb"], exposure)
        rgb = to_srgb8(unpremultiply(layers["rgb"], alpha), exposure)
        return np.dstack([rgb, np.round(np.clip(alpha, 0, 1) * 255).astype(np.uint8)])
    from PIL import Image
    with Image.open(output) as image:
        return image.convert("RGBA")


BATCH = re.compile(r"^(.*)\[(\d+)\]$")  # "clouds.npy[2]": the third cloud of a batch


def expand_batches(sources: list[str]) -> list[str]:
    """Sources with each batch of point clouds (a ``(B, N, 3)`` .npy/.npz) as B sources
    ``file[b]``; a file that cannot be read stays as it is, to be reported when rendered."""
    out = []
    for source in sources:
        count = 1
        if Path(source).suffix.lower() in (".npy", ".npz"):
            try:
                count = len(load_cloud(source))
            except InputError:
                pass
        out += [source] if count == 1 else [f"{source}[{b}]" for b in range(count)]
    return out


def job(source: str, args) -> tuple[str, Path]:
    """The output path for ``source``: -o, or in --out-dir / the current folder by name
    (cloud ``b`` of a batch ``x.npy`` is ``x_00b``)."""
    if args.output:
        return source, Path(args.output)
    suffix = "-preview" if args.preview else ""
    batch = BATCH.match(source)
    stem = Path(batch[1]).stem + f"_{int(batch[2]):03d}" if batch else Path(source).stem
    return source, Path(args.out_dir or ".") / f"{stem}{suffix}.{args.format}"


def scene_source(source: str):
    """``(sphere file, scene-file values, batch index or None)`` of a source as given on
    the command line: a file, a scene file, or ``file[b]``, one cloud of a batch."""
    batch = BATCH.match(source)
    if batch:
        return Path(batch[1]), {}, int(batch[2])
    if Path(source).suffix.lower() == ".toml":
        sphere_file, toml_values = load_scene_toml(source)
        return sphere_file, toml_values, None
    return Path(source), {}, None


def resolve(job_, overrides: dict, args):
    """Read one source (and its scene file) into ``(spheres, settings, output)``."""
    source, output = job_
    check_output_path(output)
    sphere_file, toml_values, index = scene_source(source)
    sets = load_sources(sphere_file, spherize_from(toml_values.get("spherize", {}), args, source),
                        announce=None if not args.quiet else lambda message: None,
                        cloud_options=cloud_from(toml_values.get("cloud", {}), args, source),
                        index=index)
    if len(sets) > 1 and index is None:
        raise InputError(f"{source}: holds a batch of {len(sets)} point clouds; render it "
                         "with --out-dir (one image each)")
    spheres = sets[0]
    settings = settings_from(toml_values, overrides, where=source)
    if args.preview:
        settings = settings.replace(
            spp=overrides["spp"] or PREVIEW["spp"],
            max_depth=overrides["max_depth"] or min(settings.max_depth, PREVIEW["max_depth"]),
            width=overrides["width"] or max(1, round(settings.width * PREVIEW["scale"])),
            height=overrides["height"] or max(1, round(settings.height * PREVIEW["scale"])))
    return spheres, settings, output


def spherize_from(table: dict, args, where: str):
    """Spherize options: a scene file's ``[spherize]`` table, then the flags."""
    values = dict(table)
    values.update({k: getattr(args, k) for k in OPTION_KEYS if getattr(args, k) is not None})
    return spherize_options(values, where)


def run_spherize(args) -> int:
    output = Path(args.output)
    if output.suffix.lower() not in (".scf", ".ply"):
        raise InputError(f"{output}: spheres are written as .scf or .ply, "
                         f"not '{output.suffix}'")
    started = time.perf_counter()
    quiet = (lambda message: None) if args.quiet else None
    spheres = load_source(args.source, spherize_from({}, args, args.source), announce=quiet)
    write_spheres(output, spheres)
    if not args.quiet:
        print(f"{output}: {len(spheres):,} spheres from {args.source} "
              f"in {time.perf_counter() - started:.1f} s", file=sys.stderr)
    return 0


def run_convert(args) -> int:
    output = Path(args.output)
    if output.suffix.lower() != ".iof":
        raise InputError(f"{output}: convert writes .iof, not '{output.suffix}'")
    vertices, normals = mesh_to_iof_arrays(read_mesh(args.source))
    write_iof(output, vertices, normals)
    if not args.quiet:
        print(f"{output}: {len(vertices):,} triangles from {args.source}", file=sys.stderr)
    return 0


def run_golden(args) -> int:
    from . import golden  # flip_evaluator and the report only for this command

    scenes = golden.find_scenes(args.scenes, args.scenes_dir)
    if args.golden_command == "check":
        return golden.check(scenes, args.golden_dir, args.report_dir, quiet=args.quiet)
    return golden.update(scenes, args.golden_dir, quiet=args.quiet)


def render_one(spheres, settings, output: Path, args) -> int:
    exr = output.suffix.lower() == ".exr"
    result = render(spheres, settings, progress=False if args.quiet else None, aovs=exr)
    save_result(output, result, settings.exposure)
    if result.interrupted:
        print(f"holorender: interrupted after {result.spp} of {settings.spp} samples per "
              f"pixel; saved what was rendered to {output}", file=sys.stderr)
        return 130
    if not args.quiet:
        print(f"{output}: {settings.width}x{settings.height}, {result.spp} spp, "
              f"{len(spheres):,} spheres, {result.backend} path, {result.seconds:.1f} s",
              file=sys.stderr)
    return 0
