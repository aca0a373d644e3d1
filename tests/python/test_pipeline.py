"""Part "pipeline": the Warthog / VLP-32C preset from Python against the same calls in C++
(tests/python/pyref_pipeline.cpp), bit for bit.

(a) A closed loop on the simulator: the C++ program drives it and logs every input it gave the
    pipeline (EKF reset, goal, scans, odometry, IMU, heading, GPS, steps); the same inputs replayed
    here through the bound pipeline give the same command at every step and the same final map.
(b) The real-drive replay's open loop on KITTI 00 scans 0-15 at their recorded poses: the same
    A* path and chosen trajectory at every frame.
(c) Parameters (the preset, parameter files, the hardware numbers) and errors.
"""

import math
import pathlib
import re

import numpy as np
import pytest

import offroad

SCENARIO, SECONDS, SEED = "cones", 8.0, 3
KITTI = "sequences/kitti00_000000-000015"
# Event kinds of pyref_pipeline.cpp's log (enum Event), one row of 12 float64 a call.
RESET, GOAL, SCAN, STEP, ODOMETRY, YAW_RATE, ATTITUDE, HEADING, GPS = range(9)


def load(directory, name):
    return np.load(pathlib.Path(directory) / f"{name}.npy")


def assert_same(a, b, what):
    """Bitwise equality, NaN equal to NaN (np.array_equal would also call -0.0 == 0.0)."""
    a, b = np.asarray(a), np.asarray(b)
    assert a.dtype == b.dtype and a.shape == b.shape, \
        f"{what}: {a.dtype}{a.shape} vs {b.dtype}{b.shape}"
    assert a.tobytes() == b.tobytes(), f"{what}: differs at {np.argwhere(a != b)[:5].tolist()}"


# ---------------------------------------------------------------- (a) the closed loop


@pytest.fixture(scope="module")
def closed_loop(tmp_path_factory, run_reference):
    out = tmp_path_factory.mktemp("closed")
    print(f"scenario {SCENARIO}, {SECONDS} s, seed {SEED}")
    run_reference("pipeline", "closed", SCENARIO, SECONDS, SEED, out)
    return out


def replay_event(pipeline, row, scans, commands, mapped):
    """One logged call, made on the bound pipeline."""
    kind, t, a = int(row[0]), row[1], row[2:]
    fusion = pipeline.fusion()
    if kind == RESET:
        fusion.reset(t, a[0:5], np.diag(a[5:10]))
    elif kind == GOAL:
        pipeline.set_goal((a[0], a[1]))
    elif kind == SCAN:
        mapped.append(pipeline.add_scan(t, next(scans), a[0]))
    elif kind == STEP:
        c = pipeline.step(t)
        commands.append([c.speed_mps, c.yaw_rate_radps, int(c.status), c.planned, c.sampled])
    elif kind == ODOMETRY:
        fusion.add_odometry(t, a[0], a[1], a[2:6].reshape(2, 2))
    elif kind == YAW_RATE:
        fusion.add_yaw_rate(t, a[0], a[1])
    elif kind == ATTITUDE:
        fusion.add_attitude(t, a[0], a[1])
    elif kind == HEADING:
        fusion.add_heading(t, a[0], a[1])
    elif kind == GPS:
        fusion.add_gps(t, a[0:2], a[2:6].reshape(2, 2))
    else:
        raise AssertionError(f"unknown event {kind}")


@pytest.fixture(scope="module")
def replayed(closed_loop):
    points = load(closed_loop, "points")
    offsets = load(closed_loop, "offsets")[:, 0].astype(np.int64)
    scans = (points[offsets[i]:offsets[i + 1]] for i in range(len(offsets) - 1))
    pipeline = offroad.WarthogVlp32cPipeline(offroad.warthog_vlp32c_pipeline_params(3.0))
    commands, mapped = [], []
    for row in load(closed_loop, "events"):
        replay_event(pipeline, row, scans, commands, mapped)
    return pipeline, np.array(commands, dtype=np.float64), np.array(mapped, dtype=np.float64)


def test_closed_loop_commands_equal_cpp_at_every_step(closed_loop, replayed):
    pipeline, commands, mapped = replayed
    expected = load(closed_loop, "commands")
    assert_same(commands, expected, "speed, yaw rate, status, planned, sampled per step")
    assert_same(mapped, load(closed_loop, "mapped")[:, 0], "add_scan results")
    statuses = {offroad.PipelineStatus(int(s)) for s in expected[:, 2]}
    assert {offroad.PipelineStatus.kNoGoal, offroad.PipelineStatus.kWaitingForMap,
            offroad.PipelineStatus.kDriving} <= statuses
    assert np.count_nonzero(np.abs(expected[:, 1]) > 0.3) > 10, "the drive should turn round cones"


def test_closed_loop_final_map_path_and_pose_equal_cpp(closed_loop, replayed):
    pipeline, _, _ = replayed
    mapper = pipeline.mapper()
    assert_same(mapper.cost(), load(closed_loop, "cost"), "final cost map")
    assert_same(mapper.height_filled(), load(closed_loop, "height_filled"), "final filled height")
    assert np.isinf(mapper.cost()).any(), "the cones should be lethal in the map"
    path = pipeline.path()
    assert path.valid
    assert_same(path.points, load(closed_loop, "path").reshape(-1, 2), "final path")
    t = pipeline.telemetry()
    pose = [t.pose.x, t.pose.y, t.pose.yaw, t.world_pose.x, t.world_pose.y, t.world_pose.yaw]
    assert_same(np.array([pose]), load(closed_loop, "pose"), "telemetry pose and world_pose")


def test_closed_loop_telemetry_is_a_consistent_copy(replayed):
    pipeline, commands, _ = replayed
    t = pipeline.telemetry()
    assert t.counters.controls > 0 and t.counters.plans > 0 and t.counters.samples > 0
    assert t.counters.scans_mapped == int(SECONDS * 10)
    assert t.first_path.shape[1] == 2 and t.first_path.shape[0] > 0
    assert t.reference_valid and t.reference.shape[1] == 3
    assert t.sampler_result is not None and t.sampler_result.best.index >= 0
    # The newest search, taken or not: the hysteresis kept some plans, so it may differ from path().
    assert isinstance(t.last_search.status, offroad.AStarStatus) and t.last_search.expansions > 0
    assert t.counters.plans_kept > 0
    goal = pipeline.goal()
    world = t.world_from_local
    c, s = math.cos(world.yaw), math.sin(world.yaw)
    local = t.local_goal
    assert (c * local[0] - s * local[1] + world.x) == pytest.approx(goal[0], abs=1e-9)
    assert (s * local[0] + c * local[1] + world.y) == pytest.approx(goal[1], abs=1e-9)


def test_mapper_layers_are_read_only_views_that_keep_the_pipeline_alive(replayed):
    pipeline, _, _ = replayed
    mapper = pipeline.mapper()
    cost = mapper.cost()
    assert cost.dtype == np.float32 and cost.shape == (512, 512) and not cost.flags.writeable
    with pytest.raises(ValueError):
        cost[0, 0] = 1.0
    mask = mapper.obstacle_mask()
    assert mask.dtype == np.uint8 and mask.shape == cost.shape
    views = {name: getattr(mapper, name)() for name in (
        "height_filled", "certainty_filled", "slope", "gradient_x", "gradient_y", "step_height")}
    fused = mapper.fused()
    step = views["step_height"]
    # Max - min where observed; a remembered lethal cell (lethal_memory_radius_m) is +inf.
    finite = np.isfinite(step)
    fused_step = fused.max_height_m - fused.min_height_m
    assert finite.any() and np.array_equal(step[finite], fused_step[finite])
    assert mapper.geometry().width == 512 and mapper.scans_held() == 10
    # A view aliases the mapper's buffer: no copy.
    assert np.shares_memory(mapper.cost(), cost)


def test_layer_view_outlives_the_python_name_of_its_pipeline():
    pipeline = offroad.WarthogVlp32cPipeline()
    cost = pipeline.mapper().cost()
    del pipeline
    assert cost.shape == (512, 512) and float(cost[0, 0]) == 2.0  # unknown cost of the preset


def test_standalone_warthog_mapper_equals_the_pipelines_mapper_on_one_scan(closed_loop):
    points = load(closed_loop, "points")
    offsets = load(closed_loop, "offsets")[:, 0].astype(np.int64)
    scan = points[offsets[0]:offsets[1]]
    pose = np.eye(4)
    pose[:3, 3] = [1.0, 2.0, 1.08]
    params = offroad.warthog_vlp32c_pipeline_params()
    a = offroad.WarthogTerrainMapper(params)
    b = offroad.WarthogVlp32cOpenLoopPipeline(params)
    a.update(scan, pose)
    assert b.add_scan(scan, pose)
    assert_same(a.cost(), b.mapper().cost(), "mapper vs open-loop pipeline's mapper")


# ---------------------------------------------------------------- (b) the open loop on KITTI


def read_pcd_xyz(path):
    """x, y, z of a binary PCD (fields by name); x = y = z = 0 records are dropped, as the C++
    reader drops them."""
    raw = pathlib.Path(path).read_bytes()
    end = raw.index(b"DATA binary\n") + len(b"DATA binary\n")
    lines = [line for line in raw[:end].decode().splitlines() if not line.startswith("#")]
    header = dict(line.split(" ", 1) for line in lines)
    fields = header["FIELDS"].split()
    assert header["TYPE"].split() == ["F"] * len(fields)
    assert header["SIZE"].split() == ["4"] * len(fields)
    records = np.frombuffer(raw, dtype=np.dtype([(f, "<f4") for f in fields]),
                            count=int(header["POINTS"]), offset=end)
    xyz = np.stack([records["x"], records["y"], records["z"]], axis=1)
    return xyz[~np.all(xyz == 0.0, axis=1)]


def drop_kitti_body(xyz):
    """The replay's body filter: the recording car's box in the sensor frame, bounds included."""
    lo = np.array([-2.7, -1.7, -1.6], dtype=np.float32)
    hi = np.array([2.8, 1.7, 0.3], dtype=np.float32)
    inside = np.all((xyz >= lo) & (xyz <= hi), axis=1)
    return np.ascontiguousarray(xyz[~inside])


def kitti_lidar_poses(sequence):
    """T_i = inv(Tr) P_i Tr (the data's README), for the check of the C++ reader's poses."""
    tr = np.eye(4)
    for line in (sequence / "calib.txt").read_text().splitlines():
        if line.startswith("Tr:"):
            tr[:3] = np.array(line.split()[1:], dtype=np.float64).reshape(3, 4)
    poses = []
    for line in (sequence / "poses.txt").read_text().split("\n"):
        if line.strip():
            p = np.eye(4)
            p[:3] = np.array(line.split(), dtype=np.float64).reshape(3, 4)
            poses.append(np.linalg.inv(tr) @ p @ tr)
    return poses


@pytest.fixture(scope="module")
def open_loop(data_dir, tmp_path_factory, run_reference):
    out = tmp_path_factory.mktemp("openloop")
    run_reference("pipeline", "openloop", data_dir / KITTI, out)
    return out


def test_open_loop_inputs_read_in_python_equal_cpp(data_dir, open_loop):
    sequence = data_dir / KITTI
    cpp_poses = load(open_loop, "poses").reshape(-1, 4, 4)
    mine = kitti_lidar_poses(sequence)
    assert len(mine) == len(cpp_poses) == 16
    for a, b in zip(mine, cpp_poses):
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-9)
    for i in range(16):
        points = drop_kitti_body(read_pcd_xyz(sequence / "velodyne" / f"{i:06d}.pcd"))
        assert_same(points, load(open_loop, f"points_{i:06d}"), f"frame {i} points")


def test_open_loop_path_and_chosen_trajectory_equal_cpp_per_frame(data_dir, open_loop):
    sequence = data_dir / KITTI
    poses = load(open_loop, "poses").reshape(-1, 4, 4)  # the C++ reader's, bit for bit
    first, last = poses[0][:2, 3], poses[-1][:2, 3]
    goal = (last[0] + (last[0] - first[0]), last[1] + (last[1] - first[1]))
    assert_same(np.array([goal]), load(open_loop, "goal"), "goal")
    pipeline = offroad.WarthogVlp32cOpenLoopPipeline(offroad.warthog_vlp32c_pipeline_params())
    frames = load(open_loop, "frames")
    for i in range(16):
        points = drop_kitti_body(read_pcd_xyz(sequence / "velodyne" / f"{i:06d}.pcd"))
        pose = np.ascontiguousarray(poses[i])
        assert pipeline.add_scan(points, pose)
        base = pipeline.base_pose(pose)
        cmd = pipeline.step(i * 0.1, base, goal)
        t = pipeline.telemetry()
        s = t.sampler_result
        row = [int(cmd.status), cmd.planned, cmd.sampled, cmd.speed_mps, cmd.yaw_rate_radps,
               base.x, base.y, base.yaw, int(t.last_search.status), t.last_search.expansions,
               int(s.status) if s else -1, s.best.index if s else -2,
               s.best.cost.total if s else 0.0]
        assert_same(np.array(row, dtype=np.float64), frames[i],
                    f"frame {i}: command, base, search, sampler")
        assert_same(pipeline.path().points, load(open_loop, f"path_{i:06d}").reshape(-1, 2),
                    f"frame {i} path")
        chosen = pipeline.sample_trajectory(s.best.index, base, 0.1)
        assert_same(chosen, load(open_loop, f"chosen_{i:06d}").reshape(-1, 6),
                    f"frame {i} chosen trajectory")
        assert chosen.shape[0] > 10
    assert_same(pipeline.mapper().cost(), load(open_loop, "cost"), "final cost map")
    assert pipeline.params().map_frame == offroad.PipelineMapFrame.kWorld


# ---------------------------------------------------------------- (c) parameters and errors


def test_preset_factory_equals_cpp_field_for_field(run_reference):
    for speed in (3.0, 4.0):
        text = run_reference("pipeline", "preset", speed)
        preset = offroad.warthog_vlp32c_pipeline_params(speed)
        assert offroad.warthog_vlp32c_params_text(preset) == text
    p = offroad.warthog_vlp32c_pipeline_params(4.0)
    assert p.pipeline.speed_mps == 4.0 and p.pipeline.sampler.speed_mps == 4.0
    assert p.pipeline.astar.max_expansions == 30000
    assert p.pipeline.tracker.solver.max_iterations == 10
    assert p.mapper.grid.size_cells == 512 and p.lethal_slope == 1.0 and p.lethal_obstacles
    mount = offroad.base_from_sensor(offroad.kWarthogLidarMount)
    assert_same(p.pipeline.base_from_sensor, mount, "mount")


def test_params_file_read_equals_cpp(run_reference):
    root = pathlib.Path(__file__).resolve().parents[2]
    path = root / "examples" / "params" / "warthog_vlp32c.params"
    expected = run_reference("pipeline", "params", path)
    params = offroad.read_warthog_vlp32c_params(str(path))
    assert offroad.warthog_vlp32c_params_text(params) == expected
    again = offroad.parse_warthog_vlp32c_params(offroad.warthog_vlp32c_params_text(params))
    assert offroad.warthog_vlp32c_params_text(again) == expected


def test_params_fields_are_every_cpp_field_and_nested_by_reference():
    p = offroad.PipelineParams()
    for name in ("mapping_rate_hz", "astar_rate_hz", "sampler_rate_hz", "control_rate_hz",
                 "speed_mps", "goal_tolerance_m", "invalidation_check_m", "slow_at_goal",
                 "approach_min_speed_mps", "replan_hysteresis", "slow_down_attempts", "controller",
                 "map_frame", "base_from_sensor", "astar", "sampler", "tracker", "fusion"):
        assert name in repr(p), name
    p.tracker.solver.max_iterations = 7
    p.astar.max_expansions = 123
    assert p.tracker.solver.max_iterations == 7 and p.astar.max_expansions == 123
    p.controller = offroad.PipelineController.kPurePursuit
    p.map_frame = offroad.PipelineMapFrame.kWorld
    mount = np.eye(4)
    mount[0, 3] = 0.5
    p.base_from_sensor = mount
    assert p.base_from_sensor[0, 3] == 0.5
    q = offroad.PipelineParams(speed_mps=2.0, slow_at_goal=False)
    assert q.speed_mps == 2.0 and not q.slow_at_goal
    world = offroad.WarthogVlp32cOpenLoopPipeline.world_frame(q)
    assert world.map_frame == offroad.PipelineMapFrame.kWorld


def test_hardware_numbers_equal_cpp(run_reference):
    for line in run_reference("pipeline", "hardware").splitlines():
        name, value = line.split()
        m = re.fullmatch(r"(\w+)\.(\w+)(?:\[(\d+)\])?", name)
        got = getattr(getattr(offroad, m.group(1)), m.group(2))
        if m.group(3) is not None:
            got = got[int(m.group(3))]
        assert float(got) == float(value), name
    assert not offroad.kVlp32c.elevation_rad.flags.writeable
    assert offroad.Vlp32cLidar.kNumBeams == 32 and offroad.kPaper.lookahead_m() == 13.5
    with pytest.raises(AttributeError):
        offroad.kWarthog.max_speed_mps = 9.0


@pytest.mark.parametrize("where, field, value", [
    ("pipeline", "speed_mps", -1.0),
    ("pipeline", "astar_rate_hz", 0.0),
    ("pipeline", "replan_hysteresis", 1.0),
    ("pipeline", "slow_down_attempts", -1),
    ("pipeline", "approach_min_speed_mps", 10.0),
])
def test_bad_params_raise_invalid_parameter_naming_the_field(where, field, value):
    p = offroad.warthog_vlp32c_pipeline_params()
    setattr(getattr(p, where), field, value)
    for make in (p.validate, lambda: offroad.WarthogVlp32cPipeline(p),
                 lambda: offroad.WarthogVlp32cOpenLoopPipeline(p)):
        with pytest.raises(offroad.InvalidParameter, match=field) as caught:
            make()
        assert caught.value.parameter == field


def test_bad_nested_params_name_the_nested_field():
    p = offroad.warthog_vlp32c_pipeline_params()
    p.pipeline.tracker.solver.max_iterations = 0
    with pytest.raises(offroad.InvalidParameter) as caught:
        offroad.WarthogVlp32cPipeline(p)
    assert caught.value.parameter == "max_iterations"
    p = offroad.warthog_vlp32c_pipeline_params()
    p.mapper.scans = 0
    with pytest.raises(offroad.InvalidParameter) as caught:
        offroad.WarthogTerrainMapper(p)
    assert caught.value.parameter == "scans"
    p = offroad.warthog_vlp32c_pipeline_params()
    p.lethal_slope = -1.0
    with pytest.raises(offroad.InvalidParameter) as caught:
        p.validate()
    assert caught.value.parameter == "lethal_slope"
    with pytest.raises(TypeError, match="no field 'speed'"):
        offroad.PipelineParams(speed=1.0)


def test_bad_params_file_raises_parse_error_with_the_line():
    with pytest.raises(offroad.ParseError) as caught:
        offroad.parse_warthog_vlp32c_params("[pipeline]\nspeed_mps = -1\n", file_name="bad.params")
    assert caught.value.file == "bad.params" and caught.value.line == 2
    with pytest.raises(offroad.ParseError) as caught:
        offroad.parse_warthog_vlp32c_params("[pipeline]\nno_such_key = 1\n")
    assert caught.value.line == 2 and "no_such_key" in str(caught.value)
    with pytest.raises(offroad.ParseError):
        offroad.read_warthog_vlp32c_params("/nonexistent/warthog.params")


def test_malformed_inputs_are_refused_naming_the_argument():
    closed = offroad.WarthogVlp32cPipeline()
    opened = offroad.WarthogVlp32cOpenLoopPipeline()
    good = np.zeros((10, 3), dtype=np.float32)
    with pytest.raises(TypeError, match="points: expected dtype float32"):
        closed.add_scan(0.0, good.astype(np.float64))
    with pytest.raises(ValueError, match=r"points: expected shape \(N, 3\) or \(N, 4\)"):
        closed.add_scan(0.0, np.zeros((10, 2), dtype=np.float32))
    with pytest.raises(ValueError, match="points: must be C-contiguous"):
        opened.add_scan(np.zeros((3, 10), dtype=np.float32).T, np.eye(4))
    with pytest.raises(ValueError, match="world_from_sensor: expected a 4 x 4"):
        opened.add_scan(good, np.eye(3))
    with pytest.raises(ValueError, match="world_from_sensor: bottom row"):
        opened.add_scan(good, np.ones((4, 4)))
    with pytest.raises(ValueError, match=r"goal_xy: expected shape \(2,\)"):
        closed.set_goal([1.0, 2.0, 3.0])
    with pytest.raises(TypeError, match="goal_xy"):
        closed.set_goal("north")
    with pytest.raises(offroad.InvalidParameter) as caught:
        closed.set_goal((math.nan, 0.0))
    assert caught.value.parameter == "goal_xy"
    with pytest.raises(ValueError, match="goal"):
        opened.step(0.0, offroad.Pose2(), [1.0])
    with pytest.raises(ValueError, match="base_from_sensor"):
        offroad.PipelineParams().base_from_sensor = np.eye(2)
    with pytest.raises(offroad.InvalidParameter) as caught:
        opened.sample_trajectory(10**6, offroad.Pose2())
    assert caught.value.parameter == "index"


def test_status_before_goal_and_map_and_an_empty_scan():
    pipeline = offroad.WarthogVlp32cPipeline()
    assert pipeline.step(0.0).status == offroad.PipelineStatus.kNoGoal
    assert pipeline.goal() is None and not pipeline.path().valid
    pipeline.set_goal((5.0, 0.0))
    assert pipeline.step(0.0).status == offroad.PipelineStatus.kWaitingForMap
    empty = np.zeros((0, 3), dtype=np.float32)
    assert not pipeline.add_scan(0.0, empty), "EKF not initialised: skipped"
    assert pipeline.telemetry().counters.scans_skipped == 1
    assert pipeline.telemetry().sampler_result is None
