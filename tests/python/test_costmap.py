"""Part "costmap": the Nav2 Costmap2D / nav_msgs/OccupancyGrid exporters and the .npz export.

Every export is compared bit for bit with the C++ exporter on the same input (offroad_pyref_costmap,
tests/python/pyref_costmap.cpp); the value convention is checked against hand tables at every
boundary (docs/costmap.md, "Export to Nav2 and nav_msgs/OccupancyGrid").
"""

import math

import numpy as np
import pytest

import offroad

SEED = 20_2024
SCAN = "lidar/rellis3d_vlp32c_000104.bin"
MAPPINGS = [(0.0, 100.0), (1.0, 12.0)]


def geometry(width, height, origin_gx=0, origin_gy=0, resolution_m=0.2):
    g = offroad.GridGeometry()
    g.width, g.height, g.origin_gx, g.origin_gy, g.resolution_m = (
        width, height, origin_gx, origin_gy, resolution_m)
    return g


def read_exports(out, shape):
    nav2 = np.fromfile(f"{out}.nav2", dtype=np.uint8).reshape(shape)
    occupancy = np.fromfile(f"{out}.occupancy", dtype=np.int8).reshape(shape)
    return nav2, occupancy


def parse_geometry(stdout):
    x, y, r, w, h = stdout.split()
    return float(x), float(y), float(r), int(w), int(h)


def ros_fields(g):
    return g.origin_x_m, g.origin_y_m, g.resolution_m, g.width, g.height


def scan2map_params():
    """offroad_scan2map's defaults (examples/scan2map.cpp), as pyref_costmap.cpp sets them."""
    p = offroad.TerrainMapperParams()
    p.grid.size_cells = 512
    p.grid.resolution_m = 0.2
    p.scans = 1
    p.rasterizer.roi_radius_m = 25.0
    p.rasterizer.obstacle_threshold_m = 0.5
    p.cost_map.inflation.robot_radius_m = 0.6
    p.cost.obstacle_step_height_m = 0.5
    p.cost.lethal_step_height_m = max(p.cost.lethal_step_height_m, 0.5)
    return p


needs_mapper = pytest.mark.skipif(not hasattr(offroad, "TerrainMapper"),
                                  reason="the mapping part is not in this build")


# ---- the value convention ------------------------------------------------------------------

def test_constants_are_nav2s():
    assert (offroad.kNav2FreeSpace, offroad.kNav2MaxNonObstacle,
            offroad.kNav2InscribedInflatedObstacle, offroad.kNav2LethalObstacle,
            offroad.kNav2NoInformation) == (0, 252, 253, 254, 255)
    assert (offroad.kOccupancyFree, offroad.kOccupancyInscribed, offroad.kOccupancyLethal,
            offroad.kOccupancyUnknown) == (0, 99, 100, -1)


def test_occupancy_table_is_nav2s_for_every_byte():
    # nav2's Costmap2DPublisher table: 0 -> 0, 1..252 -> 1 + 97 (b - 1) / 251, 253 -> 99,
    # 254 -> 100, 255 -> -1.
    expected = [0] + [1 + (97 * (b - 1)) // 251 for b in range(1, 253)] + [99, 100, -1]
    assert [offroad.occupancy_value_of(b) for b in range(256)] == expected
    assert offroad.occupancy_value_of(252) == 98 and offroad.occupancy_value_of(1) == 1
    with pytest.raises(ValueError, match="nav2_cost"):
        offroad.occupancy_value_of(256)


# Costs -> bytes at every boundary (docs/costmap.md: at the defaults byte k covers costs
# [(k - 0.5) / 2.52, (k + 0.5) / 2.52)); lethal (inf, NaN) -> 254 by kind, never by value.
DEFAULT_TABLE = [(0.0, 0), (-3.0, 0), (0.19, 0), (0.21, 1), (50.0, 126), (99.80, 251),
                 (99.81, 252), (100.0, 252), (1e30, 252), (math.inf, 254), (math.nan, 254)]
# free_cost 1, max_cost 12: scale = float32(252 / 11) = 22.909091; c -> floor((c - 1) s + 0.5).
SHIFTED_TABLE = [(0.0, 0), (1.0, 0), (1.02, 0), (1.03, 1), (6.5, 126), (11.95, 251),
                 (11.99, 252), (12.0, 252), (13.0, 252), (math.inf, 254)]


@pytest.mark.parametrize("mapping, table", [((0.0, 100.0), DEFAULT_TABLE),
                                            ((1.0, 12.0), SHIFTED_TABLE)])
def test_hand_table_of_costs(mapping, table):
    costs = np.array([[c for c, _ in table]], dtype=np.float32)
    m = offroad.Nav2CostMapping(free_cost=mapping[0], max_cost=mapping[1])
    nav2, g = offroad.export_nav2_costmap(costs, geometry(costs.shape[1], 1), m)
    assert nav2.dtype == np.uint8 and nav2.shape == costs.shape
    assert nav2[0].tolist() == [b for _, b in table]
    occupancy, g2 = offroad.export_occupancy_grid(costs, geometry(costs.shape[1], 1), m)
    assert occupancy.dtype == np.int8
    assert occupancy[0].tolist() == [offroad.occupancy_value_of(b) for _, b in table]
    assert ros_fields(g) == ros_fields(g2)


def test_mapping_scale_is_the_cs():
    m = offroad.Nav2CostMapping(free_cost=1.0, max_cost=12.0)
    assert m.scale() == np.float32(252.0 / 11.0)
    assert offroad.Nav2CostMapping().scale() == np.float32(2.52)


def test_geometry_is_the_corner_of_cell_zero_and_rows_are_not_flipped():
    g = geometry(5, 3, origin_gx=-7, origin_gy=4, resolution_m=0.25)
    costs = np.arange(15, dtype=np.float32).reshape(3, 5) * np.float32(5.0)  # [iy, ix]
    nav2, ros = offroad.export_nav2_costmap(costs, g)
    assert ros_fields(ros) == (-7 * 0.25, 4 * 0.25, 0.25, 5, 3)
    assert ros == offroad.ros_grid_geometry(g) and ros.cells() == 15
    # Element [iy, ix] is cell (ix, iy): the message's data is nav2.ravel(), cell iy * width + ix.
    # Cell (1, 2) costs 55: floor(55 * 2.52 + 0.5) = 139; cell (1, 0) costs 5: 13.
    assert (nav2[2, 1], nav2[0, 1], nav2[0, 0]) == (139, 13, 0)
    assert nav2.ravel()[2 * 5 + 1] == 139


# ---- against the C++ exporter ----------------------------------------------------------------

def random_costs(rng, shape):
    """Costs over every regime: negative, around byte boundaries, above max, inf and NaN."""
    costs = rng.uniform(-5.0, 130.0, size=shape).astype(np.float32)
    k = np.arange(0, 253, dtype=np.float32)
    edges = ((k - 0.5) / np.float32(2.52)).astype(np.float32)
    flat = costs.ravel()
    picks = rng.choice(flat.size, size=min(flat.size // 2, 2 * edges.size), replace=False)
    flat[picks] = np.concatenate([edges, np.nextafter(edges, np.float32(np.inf))])[:picks.size]
    flat[rng.choice(flat.size, size=flat.size // 20, replace=False)] = np.inf
    flat[rng.choice(flat.size, size=flat.size // 50, replace=False)] = np.nan
    return costs


@pytest.mark.parametrize("free_cost, max_cost", MAPPINGS)
def test_cost_array_exports_equal_cpp(tmp_path, run_reference, free_cost, max_cost):
    print(f"seed {SEED}")
    rng = np.random.default_rng(SEED)
    costs = random_costs(rng, (67, 131))
    path = tmp_path / "costs.npy"
    np.save(path, costs)
    g = geometry(131, 67, origin_gx=-250, origin_gy=13, resolution_m=0.2)
    out = tmp_path / "ref"
    stdout = run_reference("costmap", "costs", path, -250, 13, 0.2, free_cost, max_cost, out)
    ref_nav2, ref_occupancy = read_exports(out, costs.shape)
    m = offroad.Nav2CostMapping(free_cost=free_cost, max_cost=max_cost)
    nav2, g1 = offroad.export_nav2_costmap(costs, g, m)
    occupancy, g2 = offroad.export_occupancy_grid(costs, g, mapping=m)
    assert np.array_equal(nav2, ref_nav2)
    assert np.array_equal(occupancy, ref_occupancy)
    assert ros_fields(g1) == parse_geometry(stdout) == ros_fields(g2)
    # Lethal is 254 by kind; without layers no cell is 253 or 255.
    assert np.array_equal(nav2 == 254, ~(costs < np.inf))
    assert not np.isin(nav2, (253, 255)).any()


def test_out_is_written_in_place_and_returned():
    rng = np.random.default_rng(SEED)
    costs = random_costs(rng, (20, 30))
    g = geometry(30, 20)
    out = np.full((20, 30), 77, dtype=np.uint8)
    nav2, _ = offroad.export_nav2_costmap(costs, g, out=out)
    assert nav2 is out
    assert np.array_equal(out, offroad.export_nav2_costmap(costs, g)[0])
    values = np.zeros((20, 30), dtype=np.int8)
    occupancy, _ = offroad.export_occupancy_grid(costs, g, out=values)
    assert occupancy is values
    assert np.array_equal(values, offroad.export_occupancy_grid(costs, g)[0])


def map_scan(points):
    mapper = offroad.TerrainMapper(scan2map_params())
    mapper.update(points, np.eye(4, dtype=np.float32))
    return mapper


def unknown_cells(mapper):
    """CostMap's unknown cell, as the C++ defines it (ros_export.hpp, U): height, slope and step
    NaN, certainty not > 0, no obstacle flag."""
    return (np.isnan(mapper.height_filled()) & ~(mapper.certainty_filled() > 0)
            & np.isnan(mapper.slope()) & np.isnan(mapper.step_height())
            & (mapper.obstacle_mask() == 0))


@needs_mapper
@pytest.mark.parametrize("free_cost, max_cost", MAPPINGS)
def test_mapper_exports_of_the_real_scan_equal_cpp(tmp_path, data_dir, run_reference, free_cost,
                                                   max_cost):
    scan = data_dir / SCAN
    out = tmp_path / "ref"
    stdout = run_reference("costmap", "scan", scan, free_cost, max_cost, out)
    points = np.fromfile(scan, dtype="<f4").reshape(-1, 4)
    mapper = map_scan(points)
    assert np.array_equal(mapper.cost(), np.load(f"{out}.cost.npy"), equal_nan=True)
    m = offroad.Nav2CostMapping(free_cost=free_cost, max_cost=max_cost)
    nav2, g1 = offroad.export_nav2_costmap(mapper, m)
    occupancy, g2 = offroad.export_occupancy_grid(mapper, m)
    ref_nav2, ref_occupancy = read_exports(out, nav2.shape)
    assert nav2.shape == (512, 512)
    assert np.array_equal(nav2, ref_nav2)
    assert np.array_equal(occupancy, ref_occupancy)
    assert ros_fields(g1) == parse_geometry(stdout) == ros_fields(g2)
    assert g1 == offroad.ros_grid_geometry(mapper.geometry())


@pytest.mark.skipif(not hasattr(offroad, "WarthogTerrainMapper"),
                    reason="the pipeline part (WarthogTerrainMapper) is not in this build")
@pytest.mark.parametrize("free_cost, max_cost", MAPPINGS)
def test_warthog_mapper_exports_equal_cpp(tmp_path, data_dir, run_reference, free_cost, max_cost):
    scan = data_dir / SCAN
    out = tmp_path / "ref"
    stdout = run_reference("costmap", "warthog", scan, free_cost, max_cost, out)
    mapper = offroad.WarthogTerrainMapper(offroad.warthog_vlp32c_pipeline_params())
    mapper.update(np.fromfile(scan, dtype="<f4").reshape(-1, 4), np.eye(4))
    assert np.array_equal(mapper.cost(), np.load(f"{out}.cost.npy"), equal_nan=True)
    m = offroad.Nav2CostMapping(free_cost=free_cost, max_cost=max_cost)
    nav2, g1 = offroad.export_nav2_costmap(mapper, m)
    occupancy, g2 = offroad.export_occupancy_grid(mapper, mapping=m)
    ref_nav2, ref_occupancy = read_exports(out, nav2.shape)
    assert np.array_equal(nav2, ref_nav2)
    assert np.array_equal(occupancy, ref_occupancy)
    assert ros_fields(g1) == parse_geometry(stdout) == ros_fields(g2)
    counts = [int((nav2 == b).sum()) for b in (253, 254, 255)]
    print("253, 254, 255:", counts)
    assert min(counts) > 0


@needs_mapper
def test_mapper_export_follows_the_convention_on_the_real_scan(data_dir):
    points = np.fromfile(data_dir / SCAN, dtype="<f4").reshape(-1, 4)
    mapper = map_scan(points)
    nav2, _ = offroad.export_nav2_costmap(mapper)
    cost = mapper.cost()
    published_lethal = ~(cost < np.inf)
    unknown = unknown_cells(mapper)
    counts = {b: int((nav2 == b).sum()) for b in (253, 254, 255)}
    print(counts, "known", int((~unknown).sum()))
    assert min(counts.values()) > 0
    # 253 and 254 only where the published cost is lethal; 254 never on an unknown cell.
    assert not (np.isin(nav2, (253, 254)) & ~published_lethal).any()
    assert not ((nav2 == 254) & unknown).any()
    # 255 exactly on the unknown cells that are not lethal through inflation only.
    assert not ((nav2 == 255) & ~unknown).any()
    assert ((nav2 == 255) == (unknown & (nav2 != 253))).all()
    # Every lethal cell is one of the three kinds; every other cell the scaled cost.
    assert np.isin(nav2[published_lethal], (253, 254, 255)).all()
    scaled = np.clip(np.floor(cost * np.float32(2.52) + np.float32(0.5)), 0, 252)
    finite = ~published_lethal & ~unknown
    assert np.array_equal(nav2[finite], scaled[finite].astype(np.uint8))
    # The bare export of the same costs: every lethal cell 254, no 253 or 255.
    bare, _ = offroad.export_nav2_costmap(np.ascontiguousarray(cost), mapper.geometry())
    assert np.array_equal(bare == 254, published_lethal)
    assert np.array_equal(bare[finite], nav2[finite])


def crafted_scan():
    """Flat ground (z = -1 m) over x, y in [-8, 8) m every 5 cm, and a 1.5 m pole at (4.1, 0.1):
    a lethal step (> 1 m) amid known ground; nothing beyond 8 m."""
    xs = np.arange(-8.0, 8.0, 0.05, dtype=np.float32) + np.float32(0.025)
    gx, gy = np.meshgrid(xs, xs)
    ground = np.stack([gx.ravel(), gy.ravel(), np.full(gx.size, -1.0, np.float32)], axis=1)
    pole = np.array([[4.1, 0.1, z] for z in np.linspace(-1.0, 0.5, 16)], dtype=np.float32)
    return np.ascontiguousarray(np.concatenate([ground, pole]).astype(np.float32))


@needs_mapper
def test_hand_table_of_a_crafted_map():
    mapper = map_scan(crafted_scan())
    g = mapper.geometry()
    nav2, _ = offroad.export_nav2_costmap(mapper)
    occupancy, _ = offroad.export_occupancy_grid(mapper)

    def at(x, y):
        ix, iy = g.cell_of(x, y)
        return int(nav2[iy, ix]), int(occupancy[iy, ix]), float(mapper.cost()[iy, ix])

    ix, iy = g.cell_of(4.1, 0.1)
    assert mapper.step_height()[iy, ix] > 1.0          # the pole: composed cost lethal
    assert at(4.1, 0.1)[:2] == (254, 100)
    assert at(4.1 + 0.4, 0.1)[:2] == (253, 99)          # within the 0.6 m robot radius only
    assert at(4.1, 0.1 - 0.4)[:2] == (253, 99)
    assert at(20.0, 20.0)[:2] == (255, -1)              # never seen: height NaN, certainty 0
    assert unknown_cells(mapper)[g.cell_of(20.0, 20.0)[::-1]]
    byte, value, cost = at(-4.0, -4.0)                 # flat, fully seen ground: cost 0
    assert (byte, value, cost) == (0, 0, 0.0)
    assert offroad.export_nav2_costmap(np.ascontiguousarray(mapper.cost()), g)[0][iy, ix] == 254


needs_cost_params = pytest.mark.skipif(not hasattr(offroad, "DefaultCostParams"),
                                       reason="no mapping part (DefaultCostParams) in this build")
NAN, INF = math.nan, math.inf
# (published cost, height, certainty, slope, step height, obstacle) -> Nav2 byte, for DefaultCost
# at its defaults (lethal step > 1 m, unknown cost 5): U = height, slope, step NaN, certainty not
# > 0 and no obstacle flag (ros_export.hpp).
LAYERED_TABLE = [
    ((5.0, NAN, 0.0, NAN, NAN, 0), 255),    # nothing known
    ((5.0, NAN, -0.5, NAN, NAN, 0), 255),   # certainty not > 0 is no certainty
    ((5.0, NAN, 0.3, NAN, NAN, 0), 13),     # a certainty above 0: known, floor(5 * 2.52 + 0.5)
    ((100.0, NAN, 0.0, NAN, NAN, 1), 252),  # an obstacle flag: known
    ((5.0, 0.0, 0.0, NAN, NAN, 0), 13),     # a height: known
    ((INF, NAN, 0.0, NAN, INF, 0), 254),    # a remembered rock (step inf): known, a lethal source
    ((INF, NAN, 0.0, NAN, NAN, 0), 253),    # unknown but within the radius of a lethal cell
    ((INF, 0.0, 1.0, 0.0, 1.5, 0), 254),    # a lethal step
    ((INF, 0.0, 1.0, 0.0, 0.0, 0), 253),    # flat ground lethal by inflation only
    ((NAN, 0.0, 1.0, 0.0, 0.0, 0), 253),    # a NaN cost is lethal too
    ((50.0, 0.0, 1.0, 0.0, 0.0, 0), 126),
    ((0.0, 0.0, 1.0, 0.0, 0.0, 0), 0),
]


def layers_of(rows):
    """Costs and the layer dict of rows (cost, height, certainty, slope, step, obstacle), 1 x n."""
    columns = list(zip(*rows))
    costs = np.array([columns[0]], np.float32)
    layers = {name: np.array([columns[k]], np.float32)
              for k, name in enumerate(("height", "certainty", "slope", "step_height"), start=1)}
    layers["obstacle"] = np.array([columns[5]], np.uint8)
    return costs, layers


@needs_cost_params
def test_hand_table_of_the_layered_export():
    costs, layers = layers_of([cells for cells, _ in LAYERED_TABLE])
    g = geometry(costs.shape[1], 1)
    params = offroad.DefaultCostParams()
    nav2, _ = offroad.export_nav2_costmap(costs, g, layers, params)
    assert nav2[0].tolist() == [b for _, b in LAYERED_TABLE]
    occupancy, _ = offroad.export_occupancy_grid(costs, g, layers, params)
    assert occupancy[0].tolist() == [offroad.occupancy_value_of(b) for _, b in LAYERED_TABLE]
    # An unknown cell lethal by its own unknown cost (unknown_cost = inf) stays unknown: 255.
    lethal_unknown = offroad.DefaultCostParams(unknown_cost=INF)
    nav2, _ = offroad.export_nav2_costmap(costs, g, layers, lethal_unknown)
    assert nav2[0, 6] == 255 and nav2[0, 0] == 255
    # Without the step and obstacle layers they read as NaN and no flag (CostMap's reading).
    del layers["step_height"], layers["obstacle"]
    nav2, _ = offroad.export_nav2_costmap(costs, g, layers, params)
    assert nav2[0, 3] == 255 and nav2[0, 5] == 253 and nav2[0, 7] == 253


def random_layers(rng, shape):
    """Layers over every regime the export tells apart: NaN and finite heights and slopes,
    certainty <= 0 and > 0, steps NaN / small / lethal / inf, obstacle flags (0, 1, 7)."""
    def some(values, p=None):
        return rng.choice(np.array(values, np.float32), size=shape, p=p)
    unknown = rng.uniform(size=shape) < 0.5
    height = np.where(unknown, np.float32(np.nan), rng.normal(size=shape)).astype(np.float32)
    layers = {
        "height": height,
        "certainty": np.where(rng.uniform(size=shape) < 0.6, some([0.0, -0.1, 0.0]),
                              rng.uniform(size=shape)).astype(np.float32),
        "slope": np.where(unknown & (rng.uniform(size=shape) < 0.9), np.float32(np.nan),
                          rng.uniform(0, 2, size=shape)).astype(np.float32),
        "step_height": some([np.nan, 0.1, 0.7, 1.5, np.inf], p=[0.6, 0.2, 0.1, 0.05, 0.05]),
        "obstacle": rng.choice(np.array([0, 1, 7], np.uint8), size=shape, p=[0.9, 0.05, 0.05]),
    }
    costs = random_costs(rng, shape)
    return costs, layers


@needs_cost_params
@pytest.mark.parametrize("unknown_cost, optional", [(5.0, True), (INF, True), (5.0, False)])
def test_layered_exports_equal_cpp(tmp_path, run_reference, unknown_cost, optional):
    print(f"seed {SEED}")
    rng = np.random.default_rng(SEED)
    costs, layers = random_layers(rng, (70, 90))
    if not optional:
        del layers["step_height"], layers["obstacle"]
    paths = {}
    for name in ("costs", "height", "certainty", "slope", "step_height", "obstacle"):
        array = costs if name == "costs" else layers.get(name)
        paths[name] = "-"
        if array is not None:
            paths[name] = tmp_path / f"{name}.npy"
            np.save(paths[name], array.astype(np.float32))
    out = tmp_path / "ref"
    for free_cost, max_cost in MAPPINGS:
        stdout = run_reference("costmap", "layers", *paths.values(), unknown_cost, free_cost,
                               max_cost, out)
        ref_nav2, ref_occupancy = read_exports(out, costs.shape)
        m = offroad.Nav2CostMapping(free_cost=free_cost, max_cost=max_cost)
        params = offroad.DefaultCostParams(unknown_cost=unknown_cost)
        g = geometry(90, 70)
        nav2, g1 = offroad.export_nav2_costmap(costs, g, layers, params, m)
        occupancy, _ = offroad.export_occupancy_grid(costs, g, layers, params, mapping=m)
        assert np.array_equal(nav2, ref_nav2)
        assert np.array_equal(occupancy, ref_occupancy)
        assert ros_fields(g1) == parse_geometry(stdout)
        # Every kind occurs (without the step layer, nothing is a lethal source: no 254).
        kinds = (253, 254, 255) if optional or unknown_cost == INF else (253, 255)
        assert min((nav2 == b).sum() for b in kinds) > 0


@needs_cost_params
def test_bad_layers_are_refused_naming_the_layer():
    costs, layers = layers_of([cells for cells, _ in LAYERED_TABLE])
    g = geometry(costs.shape[1], 1)
    params = offroad.DefaultCostParams()
    with pytest.raises(ValueError, match=r"layers\['slope'\]: required"):
        offroad.export_nav2_costmap(costs, g, {k: layers[k] for k in ("height", "certainty")},
                                    params)
    with pytest.raises(TypeError, match=r"layers\['obstacle'\]: expected dtype uint8, got float32"):
        offroad.export_nav2_costmap(costs, g, dict(layers, obstacle=layers["height"]), params)
    with pytest.raises(ValueError,
                       match=r"layers\['height'\]: expected the shape of costs \(1, 12\)"):
        offroad.export_occupancy_grid(costs, g, dict(layers, height=np.zeros((2, 6), np.float32)),
                                      params)
    with pytest.raises(ValueError, match=r"layers: unknown layer 'steps'"):
        offroad.export_nav2_costmap(costs, g, dict(layers, steps=layers["step_height"]), params)
    with pytest.raises(offroad.InvalidParameter) as raised:
        offroad.export_nav2_costmap(costs, g, layers, offroad.DefaultCostParams(slope_weight=-1.0))
    assert raised.value.parameter == "slope_weight"


# ---- errors -------------------------------------------------------------------------------------

def test_bad_arrays_are_refused_naming_the_argument():
    g = geometry(4, 3)
    good = np.zeros((3, 4), np.float32)
    with pytest.raises(TypeError, match=r"costs: expected dtype float32, got float64"):
        offroad.export_nav2_costmap(good.astype(np.float64), g)
    with pytest.raises(ValueError,
                       match=r"costs: expected a non-empty 2-D array, got shape \(12,\)"):
        offroad.export_occupancy_grid(good.ravel(), geometry(12, 1))
    with pytest.raises(ValueError, match=r"costs: must be C-contiguous"):
        offroad.export_nav2_costmap(np.zeros((3, 8), np.float32)[:, ::2], g)
    with pytest.raises(ValueError, match=r"geometry: its height x width \(3, 5\)"):
        offroad.export_nav2_costmap(good, geometry(5, 3))
    with pytest.raises(TypeError, match=r"out: expected dtype uint8, got int8"):
        offroad.export_nav2_costmap(good, g, out=np.zeros((3, 4), np.int8))
    with pytest.raises(TypeError, match=r"out: expected dtype int8, got uint8"):
        offroad.export_occupancy_grid(good, g, out=np.zeros((3, 4), np.uint8))
    with pytest.raises(ValueError,
                       match=r"out: expected shape \(3, 4\) of the cost map, got \(4, 3\)"):
        offroad.export_nav2_costmap(good, g, out=np.zeros((4, 3), np.uint8))
    with pytest.raises(ValueError, match=r"out: must be C-contiguous"):
        offroad.export_nav2_costmap(good, g, out=np.zeros((3, 4), np.uint8, order="F"))
    readonly = np.zeros((3, 4), np.uint8)
    readonly.flags.writeable = False
    with pytest.raises(ValueError, match=r"out: must be writeable"):
        offroad.export_nav2_costmap(good, g, out=readonly)
    with pytest.raises(TypeError,
                       match=r"out: expected a numpy array of dtype uint8 or None, got list"):
        offroad.export_nav2_costmap(good, g, out=[0] * 12)


@pytest.mark.parametrize("fields, parameter", [
    (dict(free_cost=-1.0), "free_cost"), (dict(free_cost=math.nan), "free_cost"),
    (dict(max_cost=0.0), "max_cost"), (dict(free_cost=5.0, max_cost=5.0), "max_cost"),
    (dict(max_cost=math.inf), "max_cost")])
def test_bad_mapping_raises_invalid_parameter_naming_the_field(fields, parameter):
    m = offroad.Nav2CostMapping(**fields)
    with pytest.raises(offroad.InvalidParameter) as raised:
        m.validate()
    assert raised.value.parameter == parameter and parameter in str(raised.value)
    costs = np.zeros((2, 2), np.float32)
    for export in (offroad.export_nav2_costmap, offroad.export_occupancy_grid):
        with pytest.raises(ValueError) as raised:            # InvalidParameter is a ValueError
            export(costs, geometry(2, 2), m)
        assert isinstance(raised.value, offroad.InvalidParameter)
        assert raised.value.parameter == parameter


def test_mapping_is_a_params_class():
    m = offroad.Nav2CostMapping(free_cost=0.5, max_cost=20.0)
    assert (m.free_cost, m.max_cost) == (0.5, 20.0)
    assert repr(m) == "Nav2CostMapping(free_cost=0.5, max_cost=20.0)"
    with pytest.raises(TypeError, match="Nav2CostMapping has no field 'max'"):
        offroad.Nav2CostMapping(max=3.0)


# ---- .npz --------------------------------------------------------------------------------------

def assert_geometry(stored, g, frame):
    assert stored == {"origin_x_m": g.origin_x_m, "origin_y_m": g.origin_y_m,
                      "resolution_m": g.resolution_m, "width": g.width, "height": g.height,
                      "origin_gx": g.origin_gx, "origin_gy": g.origin_gy, "frame": frame}


def test_npz_round_trip_of_a_dict(tmp_path):
    print(f"seed {SEED}")
    rng = np.random.default_rng(SEED)
    g = geometry(7, 5, origin_gx=-3, origin_gy=9, resolution_m=0.1)
    layers = {"cost": random_costs(rng, (5, 7)),
              "mask": (rng.uniform(size=(5, 7)) > 0.5).astype(np.uint8)}
    path = tmp_path / "m.npz"
    offroad.save_npz(path, layers, frame="odom", geometry=g, pose=np.eye(4), stamp=12.5)
    arrays, stored = offroad.load_npz(path)
    assert sorted(arrays) == ["cost", "mask", "pose", "stamp"]
    for name, layer in layers.items():
        assert arrays[name].dtype == layer.dtype
        assert np.array_equal(arrays[name], layer, equal_nan=True)
    assert np.array_equal(arrays["pose"], np.eye(4)) and arrays["stamp"] == 12.5
    assert_geometry(stored, g, "odom")
    # What load_npz returns is what save_npz takes back.
    again = tmp_path / "again.npz"
    offroad.save_npz(again, {"cost": arrays["cost"]}, frame=stored["frame"], geometry=stored)
    assert offroad.load_npz(again)[1] == stored


@needs_mapper
def test_npz_round_trip_of_a_mapper(tmp_path):
    mapper = map_scan(crafted_scan())
    path = tmp_path / "map.npz"
    offroad.save_npz(path, mapper)
    arrays, stored = offroad.load_npz(path)
    expected = {name: getattr(mapper, name)() for name in (
        "height_filled", "certainty_filled", "slope", "gradient_x", "gradient_y", "step_height",
        "obstacle_mask", "cost")}
    fused = mapper.fused()
    for name in ("max_height_m", "min_height_m", "certainty", "obstacle"):
        expected["fused_" + name] = getattr(fused, name)
    assert sorted(arrays) == sorted(expected)
    for name, layer in expected.items():
        assert arrays[name].dtype == layer.dtype, name
        assert np.array_equal(arrays[name], layer, equal_nan=True), name
    assert_geometry(stored, mapper.geometry(), "map")


def test_npz_refuses_bad_input(tmp_path):
    g = geometry(4, 3)
    path = tmp_path / "bad.npz"
    with pytest.raises(ValueError,
                       match=r"cost: expected shape \(3, 4\) \(height, width\), got \(4, 3\)"):
        offroad.save_npz(path, {"cost": np.zeros((4, 3), np.float32)}, geometry=g)
    with pytest.raises(ValueError, match="geometry: required"):
        offroad.save_npz(path, {"cost": np.zeros((3, 4), np.float32)})
    with pytest.raises(ValueError, match="width: is a geometry key"):
        offroad.save_npz(path, {"width": np.zeros((3, 4), np.float32)}, geometry=g)
    with pytest.raises(ValueError, match="cost: already stored"):
        offroad.save_npz(path, {"cost": np.zeros((3, 4))}, geometry=g, cost=1)
    with pytest.raises(TypeError, match="source: expected a TerrainMapper or a dict"):
        offroad.save_npz(path, [np.zeros((3, 4))], geometry=g)
    assert not path.exists()
    np.savez(path, cost=np.zeros((3, 4)))
    with pytest.raises(ValueError, match="not an offroad .npz, missing origin_x_m"):
        offroad.load_npz(path)
