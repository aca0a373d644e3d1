"""Part "mapping": ScanRasterizer and TerrainMapper from Python against the C++ results on the
same input, bit for bit: offroad_scan2map's .npy files on the shared RELLIS-3D scan, and
offroad_pyref_mapping on KITTI 00 scans 0-15 at their poses; errors; the layer views."""

import gc
import math
import subprocess

import numpy as np
import pytest

import offroad

KITTI = "sequences/kitti00_000000-000015"
VLP32C = "lidar/rellis3d_vlp32c_000104.bin"
DUMPS = (7, 15)
MAPPER_LAYERS = ["height_filled", "certainty_filled", "slope", "gradient_x", "gradient_y",
                 "step_height", "obstacle_mask", "cost"]
FUSED_LAYERS = ["max_height_m", "min_height_m", "certainty", "obstacle"]
SCAN_LAYERS = {"max_height": offroad.ScanLayer.kMaxHeight,
               "min_height": offroad.ScanLayer.kMinHeight,
               "certainty": offroad.ScanLayer.kCertainty,
               "obstacle": offroad.ScanLayer.kObstacle}


def assert_bits_equal(python, cpp, what):
    """Equal bit for bit (NaN payloads included); an integer layer is compared by value."""
    assert python.shape == cpp.shape, what
    if python.dtype != np.float32:
        assert np.array_equal(python.astype(np.float32), cpp), what
        return
    same = python.view(np.uint32) == cpp.view(np.uint32)
    assert same.all(), f"{what}: {np.count_nonzero(~same)} cells differ"


def mapper_layers(mapper):
    """Copies of every layer of a TerrainMapper, by the C++ names."""
    layers = {name: getattr(mapper, name)().copy() for name in MAPPER_LAYERS}
    fused = mapper.fused()
    layers.update({name: getattr(fused, name).copy() for name in FUSED_LAYERS})
    return layers


def stats_numbers(s):
    """TerrainMapperStats in offroad_pyref_mapping's order (bools as 0 / 1)."""
    scan = [s.scan.points_in, s.scan.points_used, s.scan.points_rejected, s.scan.points_invalid,
            s.scan.points_outside_roi, s.scan.cells_observed, s.scan.obstacle_cells,
            s.scan.pose_valid]
    push = [s.push.accepted, s.push.cells_added, s.push.cells_outside_roi, s.push.cells_expired,
            s.replaced_newest]
    fill = [s.fill.observed, s.fill.filled, s.fill.unknown, s.fill.invalid]
    inflation = s.cost.inflation
    cost = [inflation.obstacle_sources, inflation.lethal_sources, inflation.lethal, s.cost.lethal]
    rest = [s.rise_edges, s.lethal_remembered, s.pose_valid, s.updated]
    return [int(v) for v in scan + push + fill + cost + rest]


# --- (a) the shared real scan through TerrainMapper equals offroad_scan2map ----------------------

SCAN2MAP_CASES = {
    "defaults": (
        [], dict(size=512, resolution=0.2, roi_radius=25.0, obstacle=0.5, robot_radius=0.6),
        (0.0, 0.0, 0.0)),
    "non_default": (
        ["--size", "300", "--resolution", "0.25", "--roi-radius", "30",
         "--obstacle-threshold", "0.3", "--robot-radius", "0.8", "--pose", "3.5,-2.25,0.5,0,0,0"],
        dict(size=300, resolution=0.25, roi_radius=30.0, obstacle=0.3, robot_radius=0.8),
        (3.5, -2.25, 0.5)),
}


def scan2map_params(o):
    """examples/scan2map.cpp's mapper_params_from(), field by field."""
    p = offroad.TerrainMapperParams()
    p.grid.size_cells = o["size"]
    p.grid.resolution_m = o["resolution"]
    p.scans = 1
    p.rasterizer.roi_radius_m = o["roi_radius"]
    p.rasterizer.obstacle_threshold_m = o["obstacle"]
    p.cost_map.inflation.robot_radius_m = o["robot_radius"]
    if p.rasterizer.obstacle_threshold_m > 0:
        p.cost.obstacle_step_height_m = p.rasterizer.obstacle_threshold_m
        p.cost.lethal_step_height_m = max(p.cost.lethal_step_height_m,
                                          p.rasterizer.obstacle_threshold_m)
    return p


@pytest.mark.parametrize("case", sorted(SCAN2MAP_CASES))
def test_shared_scan_through_terrain_mapper_equals_scan2map_npy(data_dir, bin_dir, tmp_path, case):
    tool = bin_dir / "offroad_scan2map"
    if not tool.exists():
        pytest.skip(f"{tool} is not built (configure with -DOFFROAD_BUILD_EXAMPLES=ON)")
    flags, options, translation = SCAN2MAP_CASES[case]
    scan = data_dir / VLP32C
    done = subprocess.run([str(tool), "--kitti", str(scan), *flags, "--out", str(tmp_path)],
                          capture_output=True, text=True, check=True)
    printed = dict(item.split("=") for item in done.stdout.splitlines()[-1].split())

    params = scan2map_params(options)
    pose = np.eye(4)
    pose[:3, 3] = translation  # the tool's pose with zero angles: an exact identity rotation
    points, read_stats = offroad.read_kitti_scan(scan)
    layers = offroad.ScanLayers(params.grid)
    scan_stats = offroad.ScanRasterizer(params.rasterizer).rasterize(points, pose, layers)
    for name, layer in SCAN_LAYERS.items():
        assert_bits_equal(layers.extract(layer), np.load(tmp_path / f"{name}.npy"), name)
    mapper = offroad.TerrainMapper(params)
    stats = mapper.update(points, pose)
    assert stats.updated and stats.scan.points_used == scan_stats.points_used
    for name, npy in [("height_filled", "height_filled"), ("certainty_filled", "certainty_filled"),
                      ("slope", "gradient"), ("cost", "cost")]:
        assert_bits_equal(getattr(mapper, name)(), np.load(tmp_path / f"{npy}.npy"), name)
    assert int(printed["points_in"]) == read_stats.records
    assert int(printed["points_used"]) == scan_stats.points_used
    assert int(printed["cells_observed"]) == scan_stats.cells_observed
    assert int(printed["obstacles"]) == scan_stats.obstacle_cells
    assert mapper.geometry().width == params.grid.roi_cells() == options["size"]


# --- (b) KITTI 00 scans 0-15 at their poses: several scans, ring, every layer --------------------

def kitti_poses(sequence):
    """The Velodyne poses T_i = inv(Tr) P_i Tr (data README), float64, shape (16, 4, 4)."""
    for line in (sequence / "calib.txt").read_text().splitlines():
        if line.startswith("Tr:"):
            tr = np.vstack([np.array(line.split()[1:], float).reshape(3, 4), [0, 0, 0, 1]])
    rows = np.loadtxt(sequence / "poses.txt").reshape(-1, 3, 4)
    cams = np.concatenate([rows, np.tile([[[0.0, 0.0, 0.0, 1.0]]], (len(rows), 1, 1))], axis=1)
    return np.linalg.inv(tr) @ cams @ tr


def kitti_mapper_params():
    """pyref_mapping.cpp's kitti_mapper_params(), field by field (change both together)."""
    p = offroad.TerrainMapperParams(scans=6, rise_edge_m=0.25, min_push_distance_m=1.0,
                                    max_replacements=2, lethal_memory_radius_m=3.0)
    p.grid = offroad.WrappingGridParams(size_cells=400, resolution_m=0.25, roi_size_cells=300)
    p.rasterizer.roi_radius_m = 30.0
    p.rasterizer.obstacle_threshold_m = 0.3
    p.fill.sigma_cells = 2.0
    p.fill.radius_cells = 4
    p.fill.min_support = 0.05
    p.cost.slope_weight = 8.0
    p.cost_map.inflation.robot_radius_m = 0.8
    p.cost_map.inflation.decay_distance_m = 0.5
    return p


@pytest.fixture(scope="module")
def kitti(data_dir):
    sequence = data_dir / KITTI
    scans = [sequence / "velodyne" / f"{k:06d}.pcd" for k in range(16)]
    return scans, kitti_poses(sequence)


def cpp_mapper_run(run_reference, kitti, tmp_path):
    scans, poses = kitti
    np.save(tmp_path / "poses.npy", poses.reshape(-1, 4).astype(np.float32))
    dumps = ",".join(map(str, DUMPS))
    out = run_reference("mapping", "mapper", tmp_path / "poses.npy", tmp_path, dumps, *scans)
    stats, geometry = {}, {}
    for line in out.splitlines():
        kind, key, *numbers = line.split()
        (stats if kind == "stats" else geometry)[key] = numbers
    return {k: [int(v) for v in s] for k, s in stats.items()}, geometry


def test_kitti_sequence_through_terrain_mapper_equals_cpp_every_layer(
        run_reference, kitti, tmp_path):
    scans, poses = kitti
    cpp_stats, cpp_geometry = cpp_mapper_run(run_reference, kitti, tmp_path)
    mapper = offroad.TerrainMapper(kitti_mapper_params())
    # The same scans as (N, 3) arrays with float32 poses.
    xyz_mapper = offroad.TerrainMapper(kitti_mapper_params())
    replaced = 0
    for k, (scan, pose) in enumerate(zip(scans, poses)):
        points, _ = offroad.read_pcd(scan)
        stats = mapper.update(points, pose)
        xyz_stats = xyz_mapper.update(np.ascontiguousarray(points[:, :3]), pose.astype(np.float32))
        assert stats_numbers(stats) == stats_numbers(xyz_stats) == cpp_stats[str(k)], f"scan {k}"
        assert stats_numbers(mapper.stats()) == cpp_stats[str(k)]
        replaced += stats.replaced_newest
        if k in DUMPS:
            dump_equal(mapper, tmp_path, str(k), cpp_geometry)
            for name, layer in mapper_layers(xyz_mapper).items():
                assert_bits_equal(layer, getattr(mapper, name)() if name in MAPPER_LAYERS
                                  else getattr(mapper.fused(), name), f"(N, 3) {name}")
    # The ring was full and min_push_distance_m acted.
    assert replaced > 0 and mapper.scans_held() == 6
    mapper.clear()
    assert stats_numbers(mapper.stats()) == cpp_stats["cleared"]
    dump_equal(mapper, tmp_path, "cleared", cpp_geometry)
    assert mapper.scans_held() == 0


def dump_equal(mapper, tmp_path, key, cpp_geometry):
    for name, layer in mapper_layers(mapper).items():
        assert_bits_equal(layer, np.load(tmp_path / f"{key}_{name}.npy"), f"{key} {name}")
    g = mapper.geometry()
    w, h, res, ogx, ogy = cpp_geometry[key]
    assert (g.width, g.height, g.resolution_m, g.origin_gx, g.origin_gy) == (
        int(w), int(h), float(res), int(ogx), int(ogy))


def test_params_of_a_mapper_are_a_copy_with_the_inflation_resolution_of_the_grid():
    params = kitti_mapper_params()
    mapper = offroad.TerrainMapper(params)
    got = mapper.params()
    assert got.cost_map.inflation.resolution_m == 0.25
    assert params.cost_map.inflation.resolution_m == 0.2
    assert got.scans == 6 and got.grid.roi_size_cells == 300 and got.fill.radius_cells == 4
    assert got.rasterizer.obstacle_threshold_m == np.float32(0.3)
    got.scans = 99
    assert mapper.params().scans == 6


# --- (c) ScanRasterizer layers vs C++ ------------------------------------------------------------

def test_scan_rasterizer_layers_equal_cpp(run_reference, kitti, tmp_path):
    scans, poses = kitti
    index = 3
    np.save(tmp_path / "poses.npy", poses.reshape(-1, 4).astype(np.float32))
    out = run_reference("mapping", "rasterize", tmp_path / "poses.npy", tmp_path, index,
                        scans[index])
    cpp_numbers = [int(v) for v in out.split()[1:]]
    grid = offroad.WrappingGridParams(size_cells=300, resolution_m=0.2, roi_size_cells=250)
    rasterizer = offroad.ScanRasterizer(
        offroad.ScanRasterizerParams(roi_radius_m=22.0, obstacle_threshold_m=0.3))
    layers = offroad.ScanLayers(grid)
    points, _ = offroad.read_pcd(scans[index])
    s = rasterizer.rasterize(points, poses[index], layers)
    numbers = [s.points_in, s.points_used, s.points_rejected, s.points_invalid,
               s.points_outside_roi, s.cells_observed, s.obstacle_cells, int(s.pose_valid),
               len(layers.observed_cells()), layers.obstacle_cells()]
    assert numbers == cpp_numbers and s.points_outside_roi > 0 and s.obstacle_cells > 0
    for name, layer in SCAN_LAYERS.items():
        assert_bits_equal(layers.extract(layer), np.load(tmp_path / f"extract_{name}.npy"),
                          f"extract {name}")
        assert_bits_equal(layers.storage_view(layer), np.load(tmp_path / f"storage_{name}.npy"),
                          f"storage {name}")
    assert layers.finalized() and layers.size() == 300 and layers.roi_geometry().width == 250
    # observed_cells are storage indices sy * N + sx, exactly the cells with certainty 1.
    certainty = layers.storage_view(offroad.ScanLayer.kCertainty)
    observed = np.flatnonzero(certainty.ravel() == 1.0)
    assert sorted(layers.observed_cells().tolist()) == observed.tolist()


def test_body_filter_equals_cpp(run_reference, kitti, tmp_path):
    scans, _ = kitti
    out = run_reference("mapping", "body", scans[0], tmp_path / "kept.npy")
    body = offroad.BodyFilter(offroad.BodyFilterParams(min_m=(-3, -2, -3), max_m=(3, 2, 1)))
    points, _ = offroad.read_pcd(scans[0])
    kept = body.apply(points)
    assert_bits_equal(kept, np.load(tmp_path / "kept.npy"), "kept points")
    assert body.dropped() == int(out.split()[1]) > 0
    assert offroad.BodyFilterParams().empty() and body.params().max_m == (3.0, 2.0, 1.0)


# --- (d) errors ----------------------------------------------------------------------------------

@pytest.fixture
def small_mapper():
    seed = 20261220
    print(f"seed {seed}")
    rng = np.random.default_rng(seed)
    points = np.empty((4000, 4), np.float32)
    points[:, :2] = rng.uniform(-12.0, 12.0, (4000, 2))
    points[:, 2] = np.sin(points[:, 0]) * 0.8 + rng.normal(0.0, 0.05, 4000)
    points[:200, :2] = rng.uniform(4.0, 4.6, (200, 2))  # a pillar: obstacle cells
    points[:200, 2] = rng.uniform(0.0, 2.0, 200)
    points[:, 3] = 1.0
    params = offroad.TerrainMapperParams(scans=2)
    params.grid.size_cells = 160
    return offroad.TerrainMapper(params), points, rng


@pytest.mark.parametrize("setting, field", [
    ("grid.resolution_m", "resolution_m"), ("grid.size_cells", "size_cells"), ("scans", "scans"),
    ("rasterizer.roi_radius_m", "roi_radius_m"), ("fill.min_support", "min_support"),
    ("cost.obstacle_cost", "obstacle_cost"),
    ("cost_map.inflation.robot_radius_m", "robot_radius_m"),
    ("obstacle_fraction", "obstacle_fraction"), ("max_replacements", "max_replacements"),
])
def test_bad_params_value_raises_invalid_parameter_naming_the_field(setting, field):
    params = offroad.TerrainMapperParams()
    *path, name = setting.split(".")
    target = params
    for part in path:
        target = getattr(target, part)
    setattr(target, name, -1)  # still in params: nested structs are changed in place
    with pytest.raises(offroad.InvalidParameter) as raised:
        offroad.TerrainMapper(params)
    assert raised.value.parameter == field and f"'{field}'" in str(raised.value)
    assert isinstance(raised.value, ValueError)
    with pytest.raises(offroad.InvalidParameter, match=field):
        params.validate()


def test_bad_component_params_raise_at_construction():
    with pytest.raises(offroad.InvalidParameter) as raised:
        offroad.ScanRasterizer(offroad.ScanRasterizerParams(obstacle_threshold_m=math.nan))
    assert raised.value.parameter == "obstacle_threshold_m"
    with pytest.raises(offroad.InvalidParameter, match="roi_size_cells"):
        offroad.ScanLayers(offroad.WrappingGridParams(size_cells=8, roi_size_cells=9))
    with pytest.raises(offroad.InvalidParameter, match="max_m"):
        offroad.BodyFilter(offroad.BodyFilterParams(min_m=(0, 0, 0), max_m=(1, -1, 1)))
    with pytest.raises(TypeError, match="no field 'resolution'"):
        offroad.WrappingGridParams(resolution=0.1)
    with pytest.raises(ValueError, match="min_m"):
        offroad.BodyFilterParams(min_m=(1, 2))


def test_bad_arrays_are_refused_naming_the_argument_and_change_nothing(small_mapper):
    mapper, points, _ = small_mapper
    mapper.update(points, np.eye(4))
    before = stats_numbers(mapper.stats())
    cost = mapper.cost().copy()
    with pytest.raises(TypeError, match="points.*float32"):
        mapper.update(points.astype(np.float64), np.eye(4))
    with pytest.raises(ValueError, match=r"points.*\(N, 3\) or \(N, 4\).*\(4000, 5\)"):
        mapper.update(np.zeros((4000, 5), np.float32), np.eye(4))
    with pytest.raises(ValueError, match="points.*C-contiguous"):
        mapper.update(points[::2], np.eye(4))
    with pytest.raises(ValueError, match="points.*C-contiguous"):
        mapper.update(np.asfortranarray(points), np.eye(4))
    with pytest.raises(ValueError, match=r"sensor_to_world.*4 x 4.*\(3, 4\)"):
        mapper.update(points, np.eye(4)[:3])
    bad_bottom = np.eye(4)
    bad_bottom[3, 0] = 1.0
    with pytest.raises(ValueError, match="sensor_to_world.*bottom row"):
        mapper.update(points, bad_bottom)
    with pytest.raises(TypeError):
        mapper.update(points.tolist(), np.eye(4))
    layers = offroad.ScanLayers()
    with pytest.raises(TypeError, match="points"):
        offroad.ScanRasterizer().rasterize(points.astype(np.float16), np.eye(4), layers)
    with pytest.raises(ValueError, match="sensor_to_world"):
        offroad.ScanRasterizer().rasterize(points, np.eye(3), layers)
    assert stats_numbers(mapper.stats()) == before and np.array_equal(mapper.cost(), cost)


def test_non_finite_pose_changes_nothing(small_mapper):
    mapper, points, _ = small_mapper
    mapper.update(points, np.eye(4))
    height = mapper.height_filled().copy()
    pose = np.eye(4)
    pose[0, 3] = np.nan
    stats = mapper.update(points, pose)
    assert not stats.pose_valid and not stats.updated and stats.scan.points_invalid == len(points)
    assert np.array_equal(mapper.height_filled(), height, equal_nan=True)


# --- (e) the layer views -------------------------------------------------------------------------

def all_views(mapper):
    fused = mapper.fused()
    return ([getattr(mapper, name)() for name in MAPPER_LAYERS]
            + [getattr(fused, name) for name in FUSED_LAYERS])


def test_layer_views_are_read_only_typed_and_shaped(small_mapper):
    mapper, points, _ = small_mapper
    mapper.update(points, np.eye(4))
    for view in all_views(mapper):
        assert view.shape == (160, 160) and view.flags.c_contiguous and not view.flags.writeable
        with pytest.raises(ValueError):
            view[0, 0] = 1
    assert mapper.obstacle_mask().dtype == np.uint8 and mapper.cost().dtype == np.float32
    layers = offroad.ScanLayers()
    assert not layers.storage_view(offroad.ScanLayer.kMaxHeight).flags.writeable


def test_layer_views_keep_the_mapper_alive(small_mapper):
    mapper, points, _ = small_mapper
    mapper.update(points, np.eye(4))
    views = all_views(mapper)
    copies = [v.copy() for v in views]
    del mapper, small_mapper
    gc.collect()
    for view, copy in zip(views, copies):
        assert np.array_equal(view, copy, equal_nan=True)
    layers = offroad.ScanLayers(offroad.WrappingGridParams(size_cells=64))
    storage = layers.storage_view(offroad.ScanLayer.kMinHeight)
    del layers
    gc.collect()
    assert np.isposinf(storage).all()


def test_layer_views_alias_the_buffer_and_change_after_the_next_update(small_mapper):
    mapper, points, _ = small_mapper
    mapper.update(points, np.eye(4))
    views = all_views(mapper)
    before = [v.copy() for v in views]
    moved = np.eye(4)
    moved[:3, 3] = (1.3, -0.7, 0.2)  # a new place and height: every layer changes
    mapper.update(points, moved)
    for view, old, now in zip(views, before, all_views(mapper)):
        assert np.shares_memory(view, now)
        assert np.array_equal(view, now, equal_nan=True)
        assert not np.array_equal(view, old, equal_nan=True)
    mapper.clear()
    assert np.isnan(views[0]).all() and not views[1].any()  # height_filled, certainty_filled


def test_stats_are_copies(small_mapper):
    mapper, points, _ = small_mapper
    first = mapper.update(points, np.eye(4))
    numbers = stats_numbers(first)
    mapper.update(points[:10], np.eye(4))
    assert stats_numbers(first) == numbers and first.scan.points_in == 4000
    assert "TerrainMapperStats(scan=ScanStats(points_in=4000" in repr(first)
