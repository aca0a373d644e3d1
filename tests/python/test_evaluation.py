"""Part "evaluation": the replay's measurements and readers from Python against the same calls in
C++ (tests/python/pyref_evaluation.cpp) on the same inputs, bit for bit. Maps come from the C++
program's TerrainMapper as .npy files, so these tests do not depend on the mapping part."""

import functools
import math

import numpy as np
import pytest

import offroad

KITTI = "sequences/kitti00_000000-000015"


def run(run_reference, *args):
    return run_reference("evaluation", *args).splitlines()


def geometry(fields):
    """A GridGeometry from the pyref's "tag width height resolution origin_gx origin_gy" line."""
    g = offroad.GridGeometry()
    g.width, g.height = int(fields[1]), int(fields[2])
    g.resolution_m = float.fromhex(fields[3])
    g.origin_gx, g.origin_gy = int(fields[4]), int(fields[5])
    return g


def hexes(fields):
    return [float.fromhex(f) for f in fields]


def same_float(a, b):
    return (math.isnan(a) and math.isnan(b)) or a == b


def driven_of(line):
    """("driven", cells, lethal, ix iy ...) -> (cells, lethal, (C, 2) int32)."""
    f = line.split()
    assert f[0] == "driven"
    return int(f[1]), int(f[2]), np.array(f[3:], dtype=np.int32).reshape(-1, 2)


def kitti_positions(seq):
    tr = offroad.read_kitti_calib_tr(str(seq / "calib.txt"))
    track = offroad.read_pose_file(str(seq / "poses.txt"), offroad.PoseFormat.kKitti, tr)
    return np.ascontiguousarray(track.lidar_to_world[:, :2, 3])


# --- the replay's measurements on the KITTI sequence ---------------------------------------------


def test_next_scan_height_error_and_driven_cells_on_kitti_equal_cpp(data_dir, run_reference,
                                                                     tmp_path):
    seq = data_dir / KITTI
    lines = run(run_reference, "height", seq, tmp_path)
    positions = kitti_positions(seq)
    height = offroad.NextScanHeightError(1000)
    k_map = 0
    frames = 0
    i = 0
    while not lines[i].startswith("total"):
        f = lines[i].split()
        if f[0] == "frame":
            k, added = int(f[1]), int(f[2])
            x, y, radius, p50, p90 = hexes(f[3:8])
            scan_g, fused_g = geometry(lines[i + 1].split()), geometry(lines[i + 2].split())
            scan = np.load(tmp_path / f"scan_{k}.npy")
            fused = np.load(tmp_path / f"fused_{k}.npy")
            before = height.count()
            assert height.add(scan, scan_g, fused, fused_g, (x, y), radius) == added
            mine = height.errors()[before:].astype(np.float64)
            assert same_float(offroad.percentile(mine, 50.0), p50)
            assert same_float(offroad.percentile(mine, 90.0), p90)
            frames += 1
            i += 3
            continue
        map_g = geometry(f)
        cells, lethal, order = driven_of(lines[i + 1])
        cost = np.load(tmp_path / f"cost_{k_map}.npy")
        ahead = offroad.trajectory_ahead(positions, k_map, 30.0)
        counted, crossed = offroad.count_driven_cells(cost, map_g, ahead, return_cells=True)
        assert (counted.cells, counted.lethal) == (cells, lethal)
        assert np.array_equal(crossed, order)
        assert offroad.count_driven_cells(cost, map_g, ahead).cells == cells
        k_map += 1
        i += 2
    assert frames == 15 and k_map == 16
    total = lines[i].split()
    assert height.count() == int(total[1]) > 0
    for p, expected in zip([0.0, 10.0, 50.0, 90.0, 99.0, 100.0], hexes(total[2:])):
        assert height.percentile(p) == expected
    cpp_errors = np.fromfile(tmp_path / "errors.f32", dtype="<f4")
    # The same errors; the order differs (the C++ scan lists its cells in the order the points hit
    # them, the array variant in row-major order), which no percentile depends on.
    assert np.array_equal(np.sort(height.errors()), np.sort(cpp_errors))
    height.clear()
    assert height.count() == 0 and math.isnan(height.percentile(50.0))


# --- label scoring on the labelled RELLIS-3D frame -----------------------------------------


def fixed_pose():
    yaw = 0.3
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0, 5.0], [s, c, 0.0, -3.0], [0.0, 0.0, 1.0, 1.0],
                     [0.0, 0.0, 0.0, 1.0]])


def score_case(data_dir, run_reference, tmp_path, label_file, classes, params):
    scan_file = data_dir / "lidar" / "rellis3d_os1_000104.bin"
    pose = fixed_pose()
    args = [params.min_height_m, params.max_height_m, params.ground_radius_m, params.radius_m]
    lines = run(run_reference, "labels", scan_file, label_file, classes, *map(repr, args),
                params.min_obstacle_points, tmp_path, *map(repr, pose.ravel().tolist()))
    g = geometry(lines[0].split())
    records, dropped_count = int(lines[1].split()[1]), int(lines[1].split()[3])
    counts = lines[2].split()

    raw = np.fromfile(scan_file, dtype="<f4").reshape(-1, 4)
    no_return = (raw[:, :3] == 0.0).all(axis=1)
    dropped = np.flatnonzero(no_return).astype(np.uint32)
    points = np.ascontiguousarray(raw[~no_return])
    assert (len(raw), len(dropped)) == (records, dropped_count)
    assert np.array_equal(points, np.load(tmp_path / "points.npy"))  # the reader's kept points

    labels = offroad.read_semantic_labels(str(label_file), len(raw), dropped)
    assert labels.dtype == np.uint16
    assert np.array_equal(labels, np.load(tmp_path / "labels.npy").ravel())
    independent = (np.fromfile(label_file, dtype="<u4") & 0xFFFF).astype(np.uint16)[~no_return]
    assert np.array_equal(labels, independent)
    parsed = offroad.parse_semantic_labels(label_file.read_bytes(), "mem", len(raw), dropped)
    assert np.array_equal(parsed, labels)
    if hasattr(offroad, "read_kitti_scan"):  # the io part's reader: its stats align the labels
        stats = offroad.read_kitti_scan(scan_file).stats
        assert np.array_equal(offroad.read_semantic_labels(label_file, stats), labels)

    cost = np.load(tmp_path / "cost.npy")
    obstacle = np.load(tmp_path / "obstacle.npy")
    assert obstacle.dtype == np.uint8
    lists = {"rellis3d": offroad.LabelClasses.rellis3d(),
             "semantic_kitti": offroad.LabelClasses.semantic_kitti()}
    scorer = offroad.LabelScorer(params, lists[classes])
    xy = (pose[0, 3], pose[1, 3])
    result = scorer.score(points, labels, pose, cost, obstacle, g, xy)
    fields = ["cells_obstacle", "cells_free", "lethal_true", "lethal_false", "obstacle_true",
              "obstacle_false", "cells_no_ground"]
    assert [getattr(result, name) for name in fields] == [int(v) for v in counts[1:8]]
    ratios = [result.lethal_recall(), result.lethal_precision(), result.obstacle_recall(),
              result.obstacle_precision()]
    assert all(same_float(a, b) for a, b in zip(ratios, hexes(counts[8:12])))
    xyz = np.ascontiguousarray(points[:, :3])
    again = scorer.score(xyz, labels, pose.astype(np.float32), cost, obstacle, g, xy)
    assert repr(again) == repr(result)
    return result


def test_label_scorer_rellis3d_frame_equals_cpp(data_dir, run_reference, tmp_path):
    label_file = data_dir / "lidar" / "rellis3d_os1_000104.label"
    result = score_case(data_dir, run_reference, tmp_path, label_file, "rellis3d",
                        offroad.LabelScoringParams())
    assert result.cells_obstacle > 0 and result.cells_free > 0
    total = offroad.LabelCounts()
    total += result
    total += result
    assert total.cells_free == 2 * result.cells_free


def test_label_scorer_semantic_kitti_random_labels_equal_cpp(data_dir, run_reference, tmp_path):
    seed = 20261221
    print("seed", seed)
    rng = np.random.default_rng(seed)
    classes = offroad.LabelClasses.semantic_kitti()
    ids = np.array(classes.obstacle + classes.ground + [0, 1, 70, 99], dtype=np.uint32)
    records = (data_dir / "lidar" / "rellis3d_os1_000104.bin").stat().st_size // 16
    instance = rng.integers(0, 1 << 16, records, dtype=np.uint32) << np.uint32(16)
    label_file = tmp_path / "random.label"
    (rng.choice(ids, records) | instance).astype("<u4").tofile(label_file)
    params = offroad.LabelScoringParams(min_height_m=0.2, max_height_m=1.5, ground_radius_m=3.0,
                                        radius_m=15.0, min_obstacle_points=1)
    result = score_case(data_dir, run_reference, tmp_path, label_file, "semantic_kitti", params)
    assert result.cells_obstacle > 0


# --- readers ------------------------------------------------------------------------------


def pyref_poses(run_reference, *args):
    lines = run(run_reference, "poses", *args)
    n, n_stamps = int(lines[0].split()[1]), int(lines[0].split()[3])
    poses = np.array([hexes(line.split()) for line in lines[1:1 + n]]).reshape(n, 4, 4)
    stamps = np.array(hexes(lines[1 + n:1 + n + n_stamps]))
    rest = lines[1 + n + n_stamps:]
    return poses, stamps, (np.array(hexes(rest[0].split())).reshape(4, 4) if rest else None)


def test_kitti_poses_with_calib_equal_cpp(data_dir, run_reference):
    seq = data_dir / KITTI
    poses, _, tr = pyref_poses(run_reference, seq / "poses.txt", "kitti", seq / "calib.txt")
    py_tr = offroad.read_kitti_calib_tr(str(seq / "calib.txt"))
    assert np.array_equal(py_tr, tr)
    calib_text = (seq / "calib.txt").read_text()
    assert np.array_equal(offroad.parse_kitti_calib_tr(calib_text, "calib"), tr)
    track = offroad.read_pose_file(seq / "poses.txt", offroad.PoseFormat.kKitti, py_tr)
    assert len(track) == 16 and track.lidar_to_world.shape == (16, 4, 4)
    assert np.array_equal(track.lidar_to_world, poses)
    assert track.stamps_s.shape == (0,)
    assert not track.lidar_to_world.flags.writeable
    text = (seq / "poses.txt").read_text()
    parsed = offroad.parse_pose_text(text, "poses.txt", offroad.PoseFormat.kKitti, py_tr)
    assert np.array_equal(parsed.lidar_to_world, poses)


def random_rotation(rng):
    q = rng.normal(size=4)
    w, x, y, z = q / np.linalg.norm(q)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def test_matrix_and_tum_pose_files_equal_cpp(run_reference, tmp_path):
    seed = 20261222
    print("seed", seed)
    rng = np.random.default_rng(seed)
    rows = ["# lidar-to-world, row-major", ""]
    for _ in range(20):
        m = np.eye(4)
        m[:3, :3] = random_rotation(rng)
        m[:3, 3] = rng.uniform(-100.0, 100.0, 3)
        rows.append(" ".join(repr(v) for v in m.ravel()))
    matrix_file = tmp_path / "poses_matrix.txt"
    matrix_file.write_bytes("\r\n".join(rows).encode())
    tum_rows = []
    for i in range(20):
        q = rng.normal(size=4)
        q *= (1.0 + rng.uniform(-5e-4, 5e-4)) / np.linalg.norm(q)
        t = rng.uniform(-50.0, 50.0, 3)
        tum_rows.append(" ".join(repr(v) for v in [1.6e9 + 0.1 * i, *t, *q]))
    tum_file = tmp_path / "poses.tum"
    tum_file.write_text("\n".join(tum_rows) + "\n")
    for path, fmt, name in [(matrix_file, offroad.PoseFormat.kMatrix, "matrix"),
                            (tum_file, offroad.PoseFormat.kTum, "tum")]:
        poses, stamps, _ = pyref_poses(run_reference, path, name)
        track = offroad.read_pose_file(str(path), fmt)
        assert len(track) == 20
        assert np.array_equal(track.lidar_to_world, poses)
        assert np.array_equal(track.stamps_s, stamps)
        assert offroad.parse_pose_format(name) == fmt and offroad.to_string(fmt) == name
    assert offroad.parse_pose_format("Kitti") is None


def test_malformed_pose_file_raises_parse_error_with_file_and_line(tmp_path):
    good = "1 0 0 0 0 1 0 0 0 0 1 0"
    path = tmp_path / "poses.txt"
    path.write_text(f"{good}\n# comment\n{good}\n1 0 0 0 0 1 0 0 0 0 1\n")
    with pytest.raises(offroad.ParseError) as e:
        offroad.read_pose_file(str(path), offroad.PoseFormat.kKitti)
    assert (e.value.file, e.value.line) == (str(path), 4)
    assert "expected 12 numbers" in str(e.value) and "found 11" in str(e.value)
    path.write_text(f"{good}\n2 0 0 0 0 1 0 0 0 0 1 0\n")
    with pytest.raises(offroad.ParseError, match="not a rigid transform") as e:
        offroad.read_pose_file(str(path))
    assert e.value.line == 2
    with pytest.raises(offroad.ParseError, match="is not a number") as e:
        offroad.parse_pose_text("1 2 3 x 5 6 7 8", "mem.tum", offroad.PoseFormat.kTum)
    assert (e.value.file, e.value.line) == ("mem.tum", 1)
    with pytest.raises(offroad.ParseError, match="no Tr: line") as e:
        offroad.parse_kitti_calib_tr("P0: 1 2 3\nP1: 4 5 6\n", "calib.txt")
    assert (e.value.file, e.value.line) == ("calib.txt", 3)
    with pytest.raises(offroad.ParseError) as e:
        offroad.read_pose_file(str(tmp_path / "missing.txt"))
    assert e.value.file == str(tmp_path / "missing.txt")
    with pytest.raises(ValueError, match="velo_to_cam0"):
        offroad.read_pose_file(str(path), offroad.PoseFormat.kKitti, np.eye(3))


def sequence_fields(s):
    return s.folder, offroad.to_string(s.format), s.poses, s.calib, s.scans


def parse_sequence(lines):
    info = dict(line.split(" ", 1) for line in lines[:4])
    scans = [line.split(" ", 1)[1] for line in lines[4:]]
    none = lambda v: None if v == "-" else v  # noqa: E731
    return info["folder"], info["format"], none(info["poses"]), none(info["calib"]), scans


def test_list_scan_sequence_equals_cpp(data_dir, run_reference, tmp_path):
    seq = data_dir / KITTI
    folder, fmt, poses, calib, scans = parse_sequence(run(run_reference, "sequence", seq))
    s = offroad.list_scan_sequence(seq)  # a str or any os.PathLike
    assert sequence_fields(s) == (folder, fmt, poses, calib, scans)
    assert s.format == offroad.ScanFormat.kPcd and len(s) == 16
    plain = tmp_path / "plain"
    plain.mkdir()
    for name in ["scan10.bin", "scan2.bin", "scan1.BIN", "notes.txt", "scan2.label"]:
        (plain / name).write_bytes(b"")
    folder, fmt, poses, calib, scans = parse_sequence(run(run_reference, "sequence", plain))
    s = offroad.list_scan_sequence(str(plain))
    assert sequence_fields(s) == (folder, fmt, poses, calib, scans)
    assert [p.rsplit("/", 1)[1] for p in s.scans] == ["scan1.BIN", "scan2.bin", "scan10.bin"]
    (plain / "scan3.pcd").write_bytes(b"")
    with pytest.raises(offroad.ParseError, match="mixes .bin and .pcd") as e:
        offroad.list_scan_sequence(str(plain))
    assert (e.value.file, e.value.line) == (str(plain), 0)
    with pytest.raises(offroad.ParseError, match="no such file"):
        offroad.list_scan_sequence(str(tmp_path / "absent"))


def test_natural_less_orders_names_as_cpp(run_reference, tmp_path):
    seed = 20261223
    print("seed", seed)
    rng = np.random.default_rng(seed)
    alphabet = list("ab0019_.")
    names = sorted({"".join(rng.choice(alphabet, rng.integers(1, 8))) for _ in range(400)})
    names_file = tmp_path / "names.txt"
    names_file.write_text("\n".join(names) + "\n")
    expected = run(run_reference, "natural", names_file)

    def compare(a, b):
        return -1 if offroad.natural_less(a, b) else (1 if offroad.natural_less(b, a) else 0)

    assert sorted(names, key=functools.cmp_to_key(compare)) == expected
    assert offroad.natural_less("scan2", "scan10") and not offroad.natural_less("scan10", "scan2")


# --- measurements on random inputs ---------------------------------------------------------------


def test_count_driven_cells_random_polylines_equal_cpp(run_reference, tmp_path):
    seed = 20261224
    print("seed", seed)
    rng = np.random.default_rng(seed)
    g = offroad.GridGeometry()
    g.width, g.height, g.resolution_m, g.origin_gx, g.origin_gy = 37, 23, 0.25, -11, 4
    cost = rng.uniform(0.0, 10.0, (g.height, g.width)).astype(np.float32)
    cost[rng.random(cost.shape) < 0.1] = np.inf
    cost[rng.random(cost.shape) < 0.02] = np.nan
    n_lines, n_points = 300, 5
    lo = np.array([g.origin_x_m - 1.0, g.origin_y_m - 1.0])
    hi = lo + np.array([g.width, g.height]) * g.resolution_m + 2.0
    lines = rng.uniform(lo, hi, (n_lines, n_points, 2))
    on_grid = rng.random((n_lines, n_points, 2)) < 0.3  # exactly on grid lines and corners
    lines[on_grid] = np.round(lines[on_grid] / g.resolution_m) * g.resolution_m
    lines[rng.random((n_lines, n_points)) < 0.05] = np.nan
    lines[:40, 1:] = lines[:40, :1]  # repeated points: a single cell or corner
    np.save(tmp_path / "cost.npy", cost)
    lines.astype("<f8").tofile(tmp_path / "lines.f64")
    out = run(run_reference, "driven", tmp_path / "cost.npy", g.width, g.height,
              repr(g.resolution_m), g.origin_gx, g.origin_gy, tmp_path / "lines.f64", n_lines,
              n_points)
    singles = []
    for line, expected in zip(lines, out):
        cells, lethal, order = driven_of(expected)
        counted, crossed = offroad.count_driven_cells(cost, g, line, return_cells=True)
        assert (counted.cells, counted.lethal) == (cells, lethal)
        assert np.array_equal(crossed, order)
        singles.append(counted)
    total = offroad.DrivenCells()
    for counted in singles:
        total += counted
    assert total.lethal == sum(c.lethal for c in singles) > 0
    assert "cells=" in repr(total)


def test_trajectory_ahead_random_walk_equals_cpp(run_reference, tmp_path):
    seed = 20261225
    print("seed", seed)
    rng = np.random.default_rng(seed)
    positions = np.cumsum(rng.normal(0.0, 1.5, (60, 2)), axis=0)
    positions[[7, 31]] = np.nan
    positions[20] = positions[19]
    positions.astype("<f8").tofile(tmp_path / "positions.f64")
    for ahead_m in [0.0, 3.7, 12.25, 1e9]:
        out = run(run_reference, "ahead", tmp_path / "positions.f64", len(positions), repr(ahead_m))
        for k, expected in enumerate(out):
            f = expected.split()
            want = np.array(hexes(f[2:])).reshape(-1, 2)
            got = offroad.trajectory_ahead(positions, k, ahead_m)
            assert got.shape == (int(f[1]), 2) and np.array_equal(got, want)


def test_percentile_random_values_equals_cpp(run_reference, tmp_path):
    seed = 20261226
    print("seed", seed)
    rng = np.random.default_rng(seed)
    values = rng.normal(0.0, 3.0, 1001)
    values[rng.random(values.shape) < 0.1] = np.nan
    values.astype("<f8").tofile(tmp_path / "values.f64")
    ps = [0.0, 0.1, 25.0, 50.0, 77.7, 90.0, 100.0]
    out = run(run_reference, "percentile", tmp_path / "values.f64", len(values), *map(repr, ps))
    for p, expected in zip(ps, hexes(out)):
        assert offroad.percentile(values, p) == expected
        numpy_value = np.nanpercentile(values, p)
        assert offroad.percentile(values, p) == pytest.approx(numpy_value, abs=1e-12)
    assert offroad.percentile(values[::3], 50.0) == offroad.percentile(values[::3].copy(), 50.0)
    assert math.isnan(offroad.percentile(np.full(4, np.nan), 50.0))
    with pytest.raises(offroad.InvalidParameter) as e:
        offroad.percentile(values, 101.0)
    assert e.value.parameter == "p"


# --- parameters, structs and refusals ------------------------------------------------------------


def test_label_classes_and_params_have_the_cpp_fields_and_checks():
    r = offroad.LabelClasses.rellis3d()
    assert (r.name, r.obstacle, r.ground) == (
        "rellis3d", [4, 5, 8, 12, 15, 17, 18, 27], [1, 3, 10, 23, 31, 33])
    k = offroad.LabelClasses.semantic_kitti()
    assert k.name == "semantic_kitti" and 252 in k.obstacle and k.ground == [40, 44, 48, 49, 60, 72]
    bad = offroad.LabelClasses(name="x", obstacle=[3, 4], ground=[4])
    with pytest.raises(offroad.InvalidParameter) as e:
        bad.validate()
    assert e.value.parameter == "ground"
    with pytest.raises(offroad.InvalidParameter):
        offroad.LabelScorer(offroad.LabelScoringParams(), bad)
    p = offroad.LabelScoringParams()
    defaults = (p.min_height_m, p.max_height_m, p.ground_radius_m, p.radius_m,
                p.min_obstacle_points)
    assert defaults == (0.3, 2.0, 2.0, 20.0, 2)
    for field, value in [("max_height_m", 0.1), ("ground_radius_m", 0.0), ("radius_m", -1.0),
                         ("min_obstacle_points", 0), ("min_height_m", math.inf)]:
        with pytest.raises(offroad.InvalidParameter) as e:
            offroad.LabelScorer(offroad.LabelScoringParams(**{field: value}), r)
        assert e.value.parameter == field
    with pytest.raises(TypeError, match="no field"):
        offroad.LabelScoringParams(radius=3.0)
    scorer = offroad.LabelScorer(offroad.LabelScoringParams(radius_m=7.0), r)
    assert scorer.params().radius_m == 7.0 and scorer.classes().name == "rellis3d"


def small_map():
    g = offroad.GridGeometry.centred_on(0.0, 0.0, 16, 0.5)
    return g, np.zeros((16, 16), np.float32), np.zeros((16, 16), np.uint8)


def test_wrong_dtype_or_shape_is_refused_naming_the_argument(tmp_path):
    g, cost, mask = small_map()
    line = np.zeros((3, 2))
    with pytest.raises(TypeError, match="costs"):
        offroad.count_driven_cells(cost.astype(np.float64), g, line)
    with pytest.raises(ValueError, match="costs"):
        offroad.count_driven_cells(cost[:8], g, line)
    with pytest.raises(ValueError, match="polyline"):
        offroad.count_driven_cells(cost, g, np.zeros((3, 3)))
    with pytest.raises(TypeError, match="polyline"):
        offroad.count_driven_cells(cost, g, line.astype(np.float32))
    with pytest.raises(TypeError, match="positions"):
        offroad.trajectory_ahead(line.astype(np.float32), 0, 1.0)
    with pytest.raises(TypeError, match="values"):
        offroad.percentile(np.zeros(3, np.float32), 50.0)

    scorer = offroad.LabelScorer(offroad.LabelScoringParams(), offroad.LabelClasses.rellis3d())
    points = np.ones((5, 4), np.float32)
    labels = np.full(5, 3, np.uint16)
    pose = np.eye(4)
    with pytest.raises(TypeError, match="points"):
        scorer.score(points.astype(np.float64), labels, pose, cost, mask, g, (0.0, 0.0))
    with pytest.raises(ValueError, match="points"):
        scorer.score(np.ones((5, 2), np.float32), labels, pose, cost, mask, g, (0.0, 0.0))
    with pytest.raises(TypeError, match="labels"):
        scorer.score(points, labels.astype(np.int32), pose, cost, mask, g, (0.0, 0.0))
    with pytest.raises(TypeError, match="obstacle"):
        scorer.score(points, labels, pose, cost, mask.astype(bool), g, (0.0, 0.0))
    with pytest.raises(ValueError, match="sensor_to_world"):
        scorer.score(points, labels, np.eye(3), cost, mask, g, (0.0, 0.0))
    with pytest.raises(offroad.InvalidParameter) as e:
        scorer.score(points, labels[:4], pose, cost, mask, g, (0.0, 0.0))
    assert e.value.parameter == "labels"

    height = offroad.NextScanHeightError()
    other = offroad.GridGeometry.centred_on(0.0, 0.0, 16, 0.25)
    with pytest.raises(ValueError, match="scan_geometry"):
        height.add(cost, other, cost, g, (0.0, 0.0), 10.0)
    with pytest.raises(ValueError, match="fused_max_height_m"):
        height.add(cost, g, cost[:, :4], g, (0.0, 0.0), 10.0)
    with pytest.raises(ValueError, match="geometry"):
        offroad.count_driven_cells(cost, offroad.GridGeometry(), line)

    label_file = tmp_path / "short.label"
    np.zeros(7, "<u4").tofile(label_file)
    with pytest.raises(TypeError, match="dropped_records"):
        offroad.read_semantic_labels(str(label_file), 8, np.array([1], np.int64))
    with pytest.raises(ValueError, match="dropped_records"):
        offroad.read_semantic_labels(str(label_file), 1, np.array([0, 1], np.uint32))
    with pytest.raises(offroad.ParseError, match="does not match its scan") as e:
        offroad.read_semantic_labels(str(label_file), 8, np.array([2], np.uint32))
    assert e.value.file == str(label_file)
    six = offroad.read_semantic_labels(str(label_file), 7, np.array([2], np.uint32))
    assert np.array_equal(six, np.zeros(6, np.uint16))


def test_height_error_on_hand_made_layers_counts_the_documented_cells():
    """Independent of the C++ run: one scan cell 0.3 m above the fused height, one unobserved,
    one outside the radius and one where the fused map is unknown."""
    g = offroad.GridGeometry.centred_on(0.0, 0.0, 8, 0.5)
    fused = np.full((8, 8), 1.0, np.float32)
    fused[4, 5] = np.nan
    scan = np.full((8, 8), np.nan, np.float32)
    scan[4, 4] = 1.3  # centre (0.25, 0.25): counted
    scan[4, 5] = 2.0  # fused unknown: not counted
    scan[0, 0] = 5.0  # centre (-1.75, -1.75), 2.47 m away: outside radius 2
    height = offroad.NextScanHeightError()
    assert height.add(scan, g, fused, g, (0.0, 0.0), 2.0) == 1
    assert height.errors().tolist() == [np.float32(abs(np.float32(1.3) - np.float32(1.0)))]
    assert height.add(scan, g, fused, g, (0.0, 0.0), 3.0) == 2
    assert height.count() == 3
