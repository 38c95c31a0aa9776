"""Point clouds as sphere sets: the readers (holorender.formats), sizing/placement and
coloring (holorender.sources.pointcloud), and a scene file's [cloud] table."""

import numpy as np
import pytest

from holorender import formats
from holorender.sources import pointcloud
from holorender.app.scene import Overrides, load_scene
from holorender.core.colors import srgb_to_linear
from holorender.errors import InputError
from holorender.formats.ply import read_ply_cloud
from holorender.sources.pointcloud import Cloud, CloudOptions, to_spheres


def load_cloud(path):
    """The clouds of a point-cloud file, through the format registry."""
    kind, clouds = formats.read(path)
    assert kind == "clouds", kind
    return clouds


def load_spheres(path, options=None):
    return [to_spheres(c, options) for c in load_cloud(path)]


def one_line(excinfo, *parts):
    message = str(excinfo.value)
    assert "\n" not in message
    for part in parts:
        assert part in message, message
    return message


RNG = np.random.default_rng(7)
POINTS = RNG.uniform(-1, 2, size=(20, 3))
RGB8 = RNG.integers(0, 256, size=(20, 3)).astype(np.uint8)


def write_ply(path, columns, fmt="binary_little_endian", faces=None):
    """columns: list of (name, numpy dtype code, ply type, values)."""
    n = len(columns[0][3])
    header = ["ply", f"format {fmt} 1.0", f"element vertex {n}"]
    header += [f"property {ply} {name}" for name, _, ply, _ in columns]
    if faces is not None:
        header += [f"element face {len(faces)}", "property list uchar int vertex_indices"]
    header += ["end_header", ""]
    body = b""
    if fmt == "ascii":
        rows = np.column_stack([np.asarray(v, dtype=np.float64) for *_, v in columns])
        body = "".join(" ".join(repr(float(x)) if not float(x).is_integer() else str(int(x))
                                for x in row) + "\n" for row in rows).encode()
        if faces is not None:
            body += "".join(f"{len(f)} " + " ".join(map(str, f)) + "\n" for f in faces).encode()
    else:
        order = "<" if fmt == "binary_little_endian" else ">"
        dtype = np.dtype([(name, order + code) for name, code, _, _ in columns])
        table = np.empty(n, dtype=dtype)
        for name, _, _, v in columns:
            table[name] = v
        body = table.tobytes()
        if faces is not None:
            for f in faces:
                body += np.uint8(len(f)).tobytes() + np.asarray(f, dtype=order + "i4").tobytes()
    path.write_bytes("\n".join(header).encode() + body)


def xyz_columns(points):
    return [(a, "f4", "float", points[:, i]) for i, a in enumerate("xyz")]


# --- formats ---------------------------------------------------------------------------------

@pytest.mark.parametrize("fmt", ["binary_little_endian", "binary_big_endian", "ascii"])
def test_ply_uchar_colors_normals_property_and_faces(tmp_path, fmt):
    path = tmp_path / "c.ply"
    cols = xyz_columns(POINTS) + [(c, "u1", "uchar", RGB8[:, i]) for i, c in
                                  enumerate(("red", "green", "blue"))]
    cols += [(n, "f4", "float", np.full(20, 0.5)) for n in ("nx", "ny", "nz")]
    cols += [("intensity", "f4", "float", np.arange(20) * 0.25)]
    write_ply(path, cols, fmt, faces=[[0, 1, 2], [2, 3, 4]])
    cloud = read_ply_cloud(path)  # a file with faces is a mesh to the registry
    assert cloud.points.dtype == np.float64 and cloud.points.shape == (20, 3)
    np.testing.assert_allclose(cloud.points, POINTS.astype(np.float32), rtol=1e-6)
    np.testing.assert_allclose(cloud.colors, srgb_to_linear(RGB8 / 255.0), atol=1e-6)
    assert cloud.colors.dtype == np.float32
    np.testing.assert_allclose(cloud.normals, 0.5)
    np.testing.assert_allclose(cloud.properties["intensity"], np.arange(20) * 0.25)
    assert set(cloud.properties) == {"intensity"}
    assert cloud.radii is None
    spheres = to_spheres(cloud, CloudOptions(point_radius=0.1))
    np.testing.assert_allclose(spheres.colors, srgb_to_linear(RGB8 / 255.0), atol=1e-6)


@pytest.mark.parametrize("fmt", ["binary_little_endian", "ascii"])
def test_ply_float_colors_and_scale(tmp_path, fmt):
    path = tmp_path / "c.ply"
    colors = RNG.uniform(0, 1, size=(20, 3)).astype(np.float32)
    cols = xyz_columns(POINTS) + [(c, "f4", "float", colors[:, i]) for i, c in
                                  enumerate(("red", "green", "blue"))]
    cols += [("scale", "f4", "float", np.full(20, 0.03))]
    write_ply(path, cols, fmt)
    assert formats.read(path)[0] == "spheres"  # a radius and colors: holorender's spheres
    spheres = to_spheres(read_ply_cloud(path))
    np.testing.assert_allclose(spheres.colors, colors, atol=1e-6)
    np.testing.assert_allclose(spheres.radii, 0.03, rtol=1e-6)
    # an explicit radius wins over the file's
    spheres = to_spheres(read_ply_cloud(path), CloudOptions(point_radius=0.2))
    np.testing.assert_allclose(spheres.radii, 0.2)


def test_trimesh_written_ply(tmp_path):
    trimesh = pytest.importorskip("trimesh")
    path = tmp_path / "t.ply"
    rgba = np.column_stack([RGB8, np.full(20, 255, np.uint8)])
    trimesh.PointCloud(POINTS, colors=rgba).export(path)
    (cloud,) = load_cloud(path)
    np.testing.assert_allclose(cloud.points, POINTS, rtol=1e-6)
    np.testing.assert_allclose(cloud.colors, srgb_to_linear(RGB8 / 255.0), atol=1e-6)


def test_npy_points_and_colors(tmp_path):
    np.save(tmp_path / "p.npy", POINTS)
    (cloud,) = load_cloud(tmp_path / "p.npy")
    np.testing.assert_array_equal(cloud.points, POINTS)
    assert cloud.colors is None
    colors = RNG.uniform(0, 1, size=(20, 3))
    np.save(tmp_path / "c.npy", np.column_stack([POINTS, colors]).astype(np.float32))
    (cloud,) = load_cloud(tmp_path / "c.npy")
    np.testing.assert_allclose(cloud.colors, colors, atol=1e-6)
    np.save(tmp_path / "c8.npy", np.column_stack([POINTS, RGB8]))
    (cloud,) = load_cloud(tmp_path / "c8.npy")
    np.testing.assert_allclose(cloud.colors, srgb_to_linear(RGB8 / 255.0), atol=1e-6)


def test_npz_named_and_first(tmp_path):
    np.savez(tmp_path / "a.npz", other=np.zeros((4, 3)), points=POINTS)
    (cloud,) = load_cloud(tmp_path / "a.npz")
    np.testing.assert_array_equal(cloud.points, POINTS)
    np.savez(tmp_path / "b.npz", POINTS)  # arr_0: the first array
    (cloud,) = load_cloud(tmp_path / "b.npz")
    np.testing.assert_array_equal(cloud.points, POINTS)


def test_batch_gives_a_list_of_clouds(tmp_path):
    batch = RNG.uniform(size=(3, 50, 3))
    np.save(tmp_path / "b.npy", batch)
    spheres = load_spheres(tmp_path / "b.npy", CloudOptions(point_radius=0.01))
    assert len(spheres) == 3
    for s, pts in zip(spheres, batch):
        np.testing.assert_allclose(s.centers, pts, rtol=1e-6)
    batch6 = np.concatenate([batch, RNG.uniform(size=(3, 50, 3))], axis=-1)
    np.save(tmp_path / "b6.npy", batch6)
    clouds = load_cloud(tmp_path / "b6.npy")
    assert len(clouds) == 3
    np.testing.assert_allclose(clouds[2].colors, batch6[2, :, 3:], atol=1e-6)


def test_pickled_npy_refused(tmp_path):
    path = tmp_path / "evil.npy"
    np.save(path, np.array([{"a": 1}], dtype=object), allow_pickle=True)
    with pytest.raises(InputError) as e:
        load_cloud(path)
    one_line(e, "evil.npy", "pickled Python objects", "refuses to unpickle", "arbitrary code")


def test_xyz_whitespace_and_colors(tmp_path):
    path = tmp_path / "p.xyz"
    path.write_text("# a comment\n" + "".join(f"{x} {y}\t{z}\n" for x, y, z in POINTS))
    (cloud,) = load_cloud(path)
    np.testing.assert_allclose(cloud.points, POINTS)
    path = tmp_path / "p.txt"
    rows = np.column_stack([POINTS, RGB8])
    path.write_text("".join(" ".join(map(str, r)) + "\n" for r in rows))
    (cloud,) = load_cloud(path)
    np.testing.assert_allclose(cloud.colors, srgb_to_linear(RGB8 / 255.0), atol=1e-6)
    path = tmp_path / "p4.txt"
    path.write_text("".join(f"{x} {y} {z} 7\n" for x, y, z in POINTS))
    (cloud,) = load_cloud(path)
    np.testing.assert_allclose(cloud.properties["c3"], 7)


def test_csv_header_and_property(tmp_path):
    path = tmp_path / "p.csv"
    intensity = np.arange(20.0)
    path.write_text("x,y,z,intensity\n" + "".join(
        f"{x},{y},{z},{i}\n" for (x, y, z), i in zip(POINTS, intensity)))
    (cloud,) = load_cloud(path)
    np.testing.assert_allclose(cloud.points, POINTS)
    np.testing.assert_allclose(cloud.properties["intensity"], intensity)
    (spheres,) = load_spheres(path, CloudOptions(point_radius=0.1, color_by="property",
                                                 property_name="intensity", colormap="plasma"))
    import matplotlib
    expected = srgb_to_linear(matplotlib.colormaps["plasma"](intensity / 19.0)[:, :3])
    np.testing.assert_allclose(spheres.colors, expected, atol=1e-6)


def test_las(tmp_path):
    path = tmp_path / "p.las"
    rgb16 = write_las(path)
    (cloud,) = load_cloud(path)
    np.testing.assert_allclose(cloud.points, POINTS, atol=1e-3)
    np.testing.assert_allclose(cloud.colors, srgb_to_linear(rgb16 / 65535.0), atol=1e-6)
    np.testing.assert_array_equal(cloud.properties["intensity"], np.arange(20))
    np.testing.assert_array_equal(cloud.properties["classification"], 2)


def write_las(path, compressed=False):
    """The 20 test points as a LAS (or, ``compressed``, LAZ) file with 16-bit colors, an
    intensity and a classification; returns the colors."""
    import laspy
    header = laspy.LasHeader(point_format=3, version="1.2")
    header.scales = np.array([0.001, 0.001, 0.001])
    header.offsets = np.zeros(3)
    las = laspy.LasData(header)
    las.x, las.y, las.z = POINTS[:, 0], POINTS[:, 1], POINTS[:, 2]
    rgb16 = RGB8.astype(np.uint16) * 257
    las.red, las.green, las.blue = rgb16[:, 0], rgb16[:, 1], rgb16[:, 2]
    las.intensity = np.arange(20, dtype=np.uint16)
    las.classification = np.full(20, 2, dtype=np.uint8)
    las.write(path, do_compress=compressed)
    return rgb16


def test_laz(tmp_path):
    path = tmp_path / "p.laz"
    rgb16 = write_las(path, compressed=True)
    assert path.read_bytes()[104] & 0x80  # really compressed
    (cloud,) = load_cloud(path)
    np.testing.assert_allclose(cloud.points, POINTS, atol=1e-3)
    np.testing.assert_allclose(cloud.colors, srgb_to_linear(rgb16 / 65535.0), atol=1e-6)


def test_laz_without_backend_says_what_to_install(tmp_path, monkeypatch):
    import laspy
    path = tmp_path / "p.laz"
    write_las(path, compressed=True)
    monkeypatch.setattr(laspy.LazBackend, "is_available", lambda backend: False)
    with pytest.raises(InputError) as e:
        load_cloud(path)
    one_line(e, "p.laz", "lazrs")


# --- sizing and placement --------------------------------------------------------------------

def lattice(n=6, spacing=0.1):
    g = np.arange(n) * spacing
    return np.stack(np.meshgrid(g, g, g, indexing="ij"), axis=-1).reshape(-1, 3)


def test_automatic_radius_on_a_lattice():
    spheres = to_spheres(Cloud(lattice()), CloudOptions(radius_fraction=0.5))
    np.testing.assert_allclose(spheres.radii, 0.05, rtol=1e-6)
    spheres = to_spheres(Cloud(lattice()), CloudOptions(radius_fraction=0.25))
    np.testing.assert_allclose(spheres.radii, 0.025, rtol=1e-6)


def test_automatic_radius_of_a_large_cloud_from_a_sample_of_its_points(monkeypatch):
    # past RADIUS_SAMPLE points the median comes from a seeded sample: close to the whole
    # cloud's, and the same every time
    points = np.random.default_rng(5).uniform(size=(40_000, 3))
    monkeypatch.setattr(pointcloud, "RADIUS_SAMPLE", len(points))
    whole = pointcloud.automatic_radius(points)
    monkeypatch.setattr(pointcloud, "RADIUS_SAMPLE", 4_000)
    sampled = pointcloud.automatic_radius(points)
    assert sampled != whole  # the sample was used
    assert sampled == pytest.approx(whole, rel=0.02)
    assert pointcloud.automatic_radius(points) == sampled


@pytest.mark.parametrize("shape", ["uniform", "lattice", "plane", "clusters", "duplicates",
                                   "two", "line", "far"])
def test_nearest_distances_are_a_k_d_trees(shape):
    from scipy.spatial import cKDTree

    rng = np.random.default_rng(7)
    points = {
        "uniform": rng.uniform(0, 10, (6000, 3)),
        "lattice": lattice(12, 0.3),
        "plane": np.column_stack([rng.uniform(0, 1, (4000, 2)), np.zeros(4000)]),
        "clusters": np.concatenate([rng.normal(0, 0.01, (2000, 3)),
                                    rng.normal(100, 1, (2000, 3))]),
        "duplicates": np.repeat(rng.uniform(0, 1, (1000, 3)), 3, axis=0),
        "two": np.array([[0.0, 0, 0], [1, 2, 3]]),
        "line": np.column_stack([rng.uniform(0, 1, 3000), np.zeros(3000), np.zeros(3000)]),
        # evenly spread, and a few far off (their nearest past their cells: coarser grids)
        "far": np.concatenate([rng.uniform(0, 0.6, (8000, 3)),
                               [[1, 1, 1], [0.9, 0.95, 1], [1, 0.7, 0.8]]]),
    }[shape]
    asked = np.arange(len(points))
    expected = cKDTree(points).query(points, k=2)[0][:, 1]
    np.testing.assert_array_equal(pointcloud.nearest_distances(points, asked), expected)
    some = rng.choice(len(points), min(500, len(points)), replace=False)
    np.testing.assert_array_equal(pointcloud.nearest_distances(points, some), expected[some])
    # float32 points as float32 distances' float64 (each found among its own cells)
    np.testing.assert_array_equal(
        pointcloud.nearest_distances(points.astype(np.float32), asked),
        cKDTree(points.astype(np.float32).astype(np.float64)).query(
            points.astype(np.float32).astype(np.float64), k=2)[0][:, 1])


def test_nearest_distances_of_a_dense_cluster_amid_a_sparse_spread_stay_small():
    # most asked points in cells of a few (the median), two in five in one cell of 2,000:
    # the grid's candidate pairs would be 2,000 a point there (336 MB at 5,000 points,
    # growing as the square), so such points go to the k-d tree
    import tracemalloc

    from scipy.spatial import cKDTree

    rng = np.random.default_rng(3)
    points = np.concatenate([rng.uniform(0, 10, (3000, 3)), rng.normal(5, 1e-4, (2000, 3))])
    tracemalloc.start()
    try:
        found = pointcloud.nearest_distances(points, np.arange(len(points)))
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    np.testing.assert_array_equal(found, cKDTree(points).query(points, k=2)[0][:, 1])
    assert peak < 20e6


def test_the_built_in_colormaps_are_matplotlibs():
    import matplotlib

    assert all(name in matplotlib.colormaps for name in pointcloud.BUILT_IN)


def test_subsampling_reproducible_and_exact():
    cloud = Cloud(RNG.uniform(size=(1000, 3)), properties={"i": np.arange(1000.0)})
    a = to_spheres(cloud, CloudOptions(max_points=100, seed=3, point_radius=0.01))
    b = to_spheres(cloud, CloudOptions(max_points=100, seed=3, point_radius=0.01))
    c = to_spheres(cloud, CloudOptions(max_points=100, seed=4, point_radius=0.01))
    assert len(a) == 100
    np.testing.assert_array_equal(a.centers, b.centers)
    assert not np.array_equal(a.centers, c.centers)
    # fewer points than max_points: all kept
    assert len(to_spheres(cloud, CloudOptions(max_points=5000, point_radius=0.01))) == 1000


def test_normalize_unit_box_centered():
    points = RNG.uniform(size=(200, 3)) * [4.0, 2.0, 1.0] + [10, -3, 5]
    spheres = to_spheres(Cloud(points), CloudOptions(normalize=True))
    lo, hi = spheres.centers.min(axis=0), spheres.centers.max(axis=0)
    assert np.isclose((hi - lo).max(), 1.0, atol=1e-6)
    np.testing.assert_allclose((lo + hi) / 2, 0, atol=1e-6)
    # automatic radius computed after normalizing: lattice spacing 0.1 over side 0.5 -> 0.2
    spheres = to_spheres(Cloud(lattice()), CloudOptions(normalize=True))
    np.testing.assert_allclose(spheres.radii, 0.1, rtol=1e-6)


# --- coloring --------------------------------------------------------------------------------

def test_color_by_position_corners():
    points = np.vstack([lattice(3, 1.0), [[1.0, 0.5, 2.0]]]) * 2 - 7
    spheres = to_spheres(Cloud(points), CloudOptions(color_by="position", point_radius=0.1))
    np.testing.assert_allclose(spheres.colors[0], (0, 0, 0))
    np.testing.assert_allclose(spheres.colors[26], (1, 1, 1))
    np.testing.assert_allclose(spheres.colors[-1], (0.5, 0.25, 1.0), atol=1e-6)


def test_file_colors_fall_back_to_position_and_announce():
    notes = []
    points = lattice(3, 1.0)
    spheres = to_spheres(Cloud(points, source="p.npy"), CloudOptions(point_radius=0.1),
                         announce=notes.append)
    np.testing.assert_allclose(spheres.colors, points / 2, atol=1e-6)
    assert len(notes) == 1 and "p.npy" in notes[0] and "position" in notes[0]


@pytest.mark.parametrize("up, axis", [("y", 1), ("z", 2)])
def test_color_by_height_matches_matplotlib(up, axis):
    import matplotlib
    points = RNG.uniform(size=(50, 3))
    spheres = to_spheres(Cloud(points), CloudOptions(color_by="height", colormap="magma",
                                                     point_radius=0.01), up=up)
    h = points[:, axis]
    rgb = matplotlib.colormaps["magma"]((h - h.min()) / (h.max() - h.min()))[:, :3]
    np.testing.assert_allclose(spheres.colors, srgb_to_linear(rgb), atol=1e-6)


def test_single_color():
    spheres = to_spheres(Cloud(POINTS), CloudOptions(color_by="color", color=(0.2, 0.4, 0.6)))
    np.testing.assert_allclose(spheres.colors, np.tile([0.2, 0.4, 0.6], (20, 1)), atol=1e-7)


# --- bad inputs ------------------------------------------------------------------------------

@pytest.mark.parametrize("name", ["missing.ply", "missing.npy", "missing.csv", "missing.las"])
def test_missing_file(tmp_path, name):
    with pytest.raises(InputError) as e:
        load_cloud(tmp_path / name)
    one_line(e, name, "no such file")


def test_wrong_shape(tmp_path):
    np.save(tmp_path / "w.npy", np.zeros((5, 4)))
    with pytest.raises(InputError) as e:
        load_cloud(tmp_path / "w.npy")
    one_line(e, "w.npy", "(5, 4)", "(N, 3)")


def test_nan_row(tmp_path):
    points = POINTS.copy()
    points[4, 1] = np.nan
    np.save(tmp_path / "n.npy", points)
    with pytest.raises(InputError) as e:
        load_cloud(tmp_path / "n.npy")
    one_line(e, "n.npy", "row 4", "not finite")
    path = tmp_path / "n.csv"
    path.write_text("x,y,z\n0,0,0\n# note\n1,inf,1\n")
    with pytest.raises(InputError) as e:
        load_cloud(path)
    one_line(e, "n.csv:4:", "not finite")
    path = tmp_path / "n.ply"
    write_ply(path, xyz_columns(points), "ascii")
    with pytest.raises(InputError) as e:
        load_cloud(path)
    one_line(e, "n.ply:12:", "not finite")  # 7 header lines, row 4 (0-based) on line 12


def test_bad_text_line(tmp_path):
    path = tmp_path / "b.xyz"
    path.write_text("0 0 0\n1 1 1\n1 2\n")
    with pytest.raises(InputError) as e:
        load_cloud(path)
    one_line(e, "b.xyz:3:", "expected 3 columns")
    path.write_text("0 0 0\n1 x 1\n")
    with pytest.raises(InputError) as e:
        load_cloud(path)
    one_line(e, "b.xyz:2:", "'x' is not a number")


def test_unknown_colormap():
    with pytest.raises(InputError) as e:
        CloudOptions(colormap="not_a_map")
    one_line(e, "colormap: ", "not_a_map", "viridis")


def test_unknown_property(tmp_path):
    cloud = Cloud(POINTS, properties={"intensity": np.ones(20)}, source="p.csv")
    with pytest.raises(InputError) as e:
        to_spheres(cloud, CloudOptions(color_by="property", property_name="temp",
                                       point_radius=0.1))
    one_line(e, "p.csv", "'temp'", "intensity")


@pytest.mark.parametrize("kwargs", [dict(point_radius=-1), dict(radius_fraction=0),
                                    dict(max_points=0), dict(color_by="rainbow"),
                                    dict(color_by="property"), dict(color=(2, 0, 0))])
def test_bad_options(kwargs):
    with pytest.raises(InputError) as e:
        CloudOptions(**kwargs)
    one_line(e)


def test_unknown_extension(tmp_path):
    with pytest.raises(InputError) as e:
        formats.read(tmp_path / "p.pcd")
    one_line(e, "p.pcd", "unknown file type", ".ply", ".npy", ".las")


def test_not_a_numpy_file(tmp_path):
    path = tmp_path / "g.npy"
    path.write_text("garbage")
    with pytest.raises(InputError) as e:
        load_cloud(path)
    message = one_line(e, "g.npy", "not a NumPy")
    assert "pickle" not in message


# --- scene files: the [cloud] table ----------------------------------------------------------

def test_scene_file_cloud_table_and_the_overrides_over_it(tmp_path):
    np.savetxt(tmp_path / "c.xyz", lattice() * 10)  # spacing 1, 5 units wide
    toml = tmp_path / "c.toml"
    toml.write_text('source = "c.xyz"\n[cloud]\nnormalize = true\npoint_radius = 0.05\n'
                    'color_by = "color"\ncolor = [0.9, 0.1, 0.1]\n')

    table = load_scene(toml).spheres()
    np.testing.assert_allclose(table.centers.max(axis=0) - table.centers.min(axis=0), 1, rtol=1e-6)
    np.testing.assert_allclose(table.radii, 0.05)
    np.testing.assert_allclose(table.colors, [[0.9, 0.1, 0.1]] * len(table), rtol=1e-6)
    flagged = load_scene(toml, point_radius=0.02, color_by="height").spheres()
    np.testing.assert_allclose(flagged.radii, 0.02)
    assert len(np.unique(flagged.colors, axis=0)) == 6  # one color per lattice layer


def test_height_coloring_follows_the_render_settings_up_axis(tmp_path):
    points = RNG.uniform(size=(60, 3))
    np.save(tmp_path / "p.npy", points)
    for up, axis in (("y", 1), ("z", 2)):
        spheres = load_scene(tmp_path / "p.npy", color_by="height", point_radius=0.01,
                             up=up).spheres()
        order = np.argsort(points[:, axis])
        # viridis runs dark to bright: brightness follows the chosen axis
        brightness = spheres.colors[order].sum(axis=1)
        assert np.corrcoef(np.arange(60), brightness)[0, 1] > 0.9, up


def test_cloud_table_errors_name_the_file_table_and_key(tmp_path):
    np.savetxt(tmp_path / "c.xyz", lattice())
    (tmp_path / "c.toml").write_text('source = "c.xyz"\n[cloud]\nmax_points = 0\n')
    with pytest.raises(InputError) as e:
        load_scene(tmp_path / "c.toml")
    assert str(e.value) == (f"{tmp_path / 'c.toml'}: [cloud] max_points: must be a whole number "
                            ">= 1, got 0")
    with pytest.raises(InputError) as e:
        load_scene(tmp_path / "c.xyz", Overrides({"max_points": 0}, lambda k: "--max-points"))
    assert str(e.value) == "--max-points: must be a whole number >= 1, got 0"
