"""Part "planning": AStarGrid, PurePursuit and ArcSegmentSampler from Python against the same calls
in C++ (tests/python/pyref_planning.cpp) on the same inputs, bit for bit; A* on the real MovingAI
maps also against the benchmark's published optimal lengths; errors as Python exceptions."""

import math
import re

import numpy as np
import pytest

import offroad

SEED = 20240620
INF = float("inf")
NAN = float("nan")


# ---------------------------------------------------------------------------------------------
# The exchange with the C++ reference: queries as text with exact (hex) floats, results as
# records of "key value ..." lines with %a floats, each record ended by "end".

def _token(value):
    if isinstance(value, (bool, np.bool_)):
        return str(int(value))
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    return float(value).hex()


def write_queries(path, queries):
    lines = [" ".join(v if isinstance(v, str) else _token(v) for v in q) for q in queries]
    path.write_text("\n".join(lines) + "\n")
    return path


_INT = re.compile(r"^-?\d+$")


def _number(token):
    return int(token) if _INT.match(token) else float.fromhex(token)


def parse_records(text):
    """The C++ output as a list of records {key: [row, ...]}, a row being a list of numbers."""
    records, current = [], {}
    for line in text.splitlines():
        words = line.split()
        if words == ["end"]:
            records.append(current)
            current = {}
        elif words:
            current.setdefault(words[0], []).append([_number(w) for w in words[1:]])
    assert not current, "unterminated record in the reference's output"
    return records


def same_bits(a, b):
    """Equal element by element with NaN equal to NaN and the sign of zero compared."""
    a = np.asarray(a, dtype=np.float64).ravel()
    b = np.asarray(b, dtype=np.float64).ravel()
    return (a.shape == b.shape and np.array_equal(a, b, equal_nan=True)
            and np.array_equal(np.signbit(a), np.signbit(b)))


def assert_same_record(python, cpp, what):
    assert sorted(python) == sorted(cpp), f"{what}: keys differ"
    for key in cpp:
        rows_py, rows_cpp = python[key], cpp[key]
        assert len(rows_py) == len(rows_cpp), f"{what}: {key}: row counts differ"
        for row_py, row_cpp in zip(rows_py, rows_cpp):
            assert same_bits(row_py, row_cpp), f"{what}: {key}: {row_py[:8]} != {row_cpp[:8]}"


def geometry_of(width, height, resolution_m=1.0, origin_gx=0, origin_gy=0):
    g = offroad.GridGeometry()
    g.width, g.height, g.resolution_m = width, height, resolution_m
    g.origin_gx, g.origin_gy = origin_gx, origin_gy
    return g


def geometry_query(g):
    return ["geometry", g.width, g.height, g.resolution_m, g.origin_gx, g.origin_gy]


# ---------------------------------------------------------------------------------------------
# A*

ASTAR_FIELDS = ["heuristic", "corner_cutting", "distance_weight", "cost_weight", "min_cell_cost",
                "fallback_to_closest", "max_start_escape_m", "max_expansions", "shortcut",
                "unreachable_probe_cells"]


def astar_params_query(p):
    values = [getattr(p, f) for f in ASTAR_FIELDS]
    return ["params"] + [int(v) if isinstance(v, (offroad.AStarHeuristic, offroad.CornerCutting))
                         else v for v in values]


def astar_record(r):
    return {
        "status": [[int(r.status)]],
        "cells": [r.cells.ravel().tolist()],
        "points": [r.points.ravel().tolist()],
        "shortcut": [r.shortcut.ravel().tolist()],
        "cost": [[r.cost]],
        "expansions": [[r.expansions]],
        "start_cell": [list(r.start_cell)],
        "goal_cell": [list(r.goal_cell)],
        "end_cell": [list(r.end_cell)],
        "start_escaped": [[int(r.start_escaped)]],
        "goal_projected": [[int(r.goal_projected)]],
    }


def run_astar_both(tmp_path, run_reference, costs, geometry, steps):
    """Runs `steps` ((params,) or ("cell"|"world", start, goal)) through one AStarGrid in Python
    and the same in C++; asserts every result equal bit for bit and returns the Python results."""
    np.save(tmp_path / "costs.npy", costs)
    astar = offroad.AStarGrid()
    queries, results = [geometry_query(geometry)], []
    for step in steps:
        if isinstance(step[0], offroad.AStarGridParams):
            astar.set_params(step[0])
            queries.append(astar_params_query(step[0]))
            continue
        kind, start, goal = step
        plan = astar.plan if kind == "cell" else astar.plan_world
        results.append(plan(costs, geometry, start, goal))
        queries.append([kind, *start, *goal])
    write_queries(tmp_path / "astar.txt", queries)
    cpp = parse_records(run_reference("planning", "astar", tmp_path / "costs.npy",
                                      tmp_path / "astar.txt"))
    assert len(cpp) == len(results)
    for i, (r, rec) in enumerate(zip(results, cpp)):
        assert_same_record(astar_record(r), rec, f"plan {i} {steps}")
    return results


# --- (a) the real MovingAI maps ---------------------------------------------------------------

MOVINGAI_MAPS = ["Berlin_0_512", "random512-10-0", "den520d"]


def read_movingai_costs(path):
    """A MovingAI .map as a float32 cost array [y, x]: '.', 'G', 'S' free (0), others lethal."""
    lines = path.read_text().splitlines()
    height = int(lines[1].split()[1])
    width = int(lines[2].split()[1])
    assert lines[3].strip() == "map"
    rows = [line.rstrip("\r") for line in lines[4:4 + height]]
    chars = np.array([list(row[:width]) for row in rows])
    return np.where(np.isin(chars, [".", "G", "S"]), 0.0, INF).astype(np.float32)


def read_scenarios(path):
    problems = []
    for line in path.read_text().splitlines()[1:]:
        fields = line.split("\t")
        if len(fields) >= 9:
            problems.append(tuple(int(v) for v in fields[4:8]) + (float(fields[8]),))
    return problems


def check_path_independently(costs, cells, start, goal):
    """The path's length recomputed from its cells: legal 8-connected moves over free cells, no
    corner cutting (the MovingAI rule), from start to goal."""
    assert tuple(cells[0]) == start and tuple(cells[-1]) == goal
    assert np.all(costs[cells[:, 1], cells[:, 0]] == 0.0), "the path enters a blocked cell"
    steps = np.diff(cells.astype(np.int64), axis=0)
    assert np.all(np.abs(steps).max(axis=1) == 1), "not an 8-connected path"
    diagonal = np.abs(steps).sum(axis=1) == 2
    for (x, y), (dx, dy) in zip(cells[:-1][diagonal], steps[diagonal]):
        assert costs[y, x + dx] == 0.0 and costs[y + dy, x] == 0.0, "the path cuts a corner"
    return float(np.count_nonzero(~diagonal) + math.sqrt(2.0) * np.count_nonzero(diagonal))


@pytest.mark.parametrize("name", MOVINGAI_MAPS)
def test_astar_movingai_matches_cpp_and_optimal_lengths(name, data_dir, tmp_path, run_reference):
    map_path = data_dir / "movingai" / f"{name}.map"
    costs = read_movingai_costs(map_path)
    # The Python conversion is the C++ reader's MovingAiMap::cost_grid().
    run_reference("planning", "movingai", map_path, tmp_path / "cpp_map.npy")
    assert np.array_equal(costs, np.load(tmp_path / "cpp_map.npy"))
    problems = read_scenarios(data_dir / "movingai" / f"{name}.map.scen")
    chosen = [problems[i] for i in sorted({0, len(problems) // 3, 2 * len(problems) // 3,
                                           len(problems) - 1})]
    geometry = geometry_of(costs.shape[1], costs.shape[0])
    steps = []
    for heuristic in (offroad.AStarHeuristic.kOctile, offroad.AStarHeuristic.kEuclidean):
        steps.append((offroad.AStarGridParams(heuristic=heuristic),))
        steps += [("cell", (sx, sy), (gx, gy)) for sx, sy, gx, gy, _ in chosen]
    results = run_astar_both(tmp_path, run_reference, costs, geometry, steps)
    # Edge cost with zero cell costs is the step length: the cost is the octile path length.
    for r, (sx, sy, gx, gy, optimal) in zip(results, chosen * 2):
        assert r.status == offroad.AStarStatus.kReached
        assert r.cost == pytest.approx(optimal, rel=1e-5, abs=1e-5)
        length = check_path_independently(costs, r.cells, (sx, sy), (gx, gy))
        assert length == pytest.approx(r.cost, rel=1e-12)
        assert np.array_equal(r.points, r.cells + 0.5)  # unit cells at the origin


# --- (b) a random graded cost map -------------------------------------------------------------

def random_cost_map(rng, height, width):
    costs = rng.uniform(0.0, 4.0, size=(height, width)).astype(np.float32)
    costs[rng.random((height, width)) < 0.12] = INF
    costs[rng.random((height, width)) < 0.01] = NAN  # NaN is lethal too
    return costs


def test_astar_random_cost_map_matches_cpp(tmp_path, run_reference):
    print(f"seed {SEED}")
    rng = np.random.default_rng(SEED)
    costs = random_cost_map(rng, 90, 120)
    # A sealed pocket (lethal ring, free inside) for the unreachable-goal probe.
    costs[60:71, 90:101] = INF
    costs[62:69, 92:99] = 1.0
    g = geometry_of(120, 90, 0.25, -40, 17)
    cells = [("cell", (int(rng.integers(0, 120)), int(rng.integers(0, 90))),
              (int(rng.integers(0, 120)), int(rng.integers(0, 90)))) for _ in range(8)]
    x0, y0 = g.origin_x_m, g.origin_y_m
    worlds = [("world", (x0 + rng.uniform(0, 30), y0 + rng.uniform(0, 22.5)),
               (x0 + rng.uniform(0, 30), y0 + rng.uniform(0, 22.5))) for _ in range(4)]
    edge = [("cell", (3, 4), (95, 65)),                 # goal in the sealed pocket
            ("cell", (-1, 4), (10, 10)),                # start outside: kInvalidStart
            ("cell", (5, 5), (500, -7)),                # goal outside: projected
            ("world", (x0 + 1.1, y0 + 2.2), (1e12, -1e12)),
            ("world", (x0 - 5.0, y0 + 1.0), (x0 + 3.0, y0 + 3.0)),
            ("world", (x0 + 1.0, y0 + 1.0), (NAN, 0.0)),  # kInvalidGoal
            ("world", (INF, y0 + 1.0), (x0 + 3.0, y0 + 3.0))]
    lethal = [(int(x), int(y)) for y, x in zip(*np.nonzero(~(costs < INF)))][:3]
    edge += [("cell", lethal[0], (60, 45)), ("cell", (60, 45), lethal[1])]
    queries = cells + worlds + edge
    params = [
        offroad.AStarGridParams(),
        offroad.AStarGridParams(heuristic=offroad.AStarHeuristic.kOctile,
                                corner_cutting=offroad.CornerCutting.kAllowed, distance_weight=2.0,
                                cost_weight=0.5, min_cell_cost=0.25, fallback_to_closest=False,
                                max_start_escape_m=0.0, shortcut=True, unreachable_probe_cells=100),
        offroad.AStarGridParams(heuristic=offroad.AStarHeuristic.kZero, max_expansions=500,
                                shortcut=True, max_start_escape_m=1.0),
        offroad.AStarGridParams(cost_weight=1e7),  # huge costs: the binary heap
    ]
    steps = []
    for p in params:
        steps += [(p,)] + queries
    results = run_astar_both(tmp_path, run_reference, costs, g, steps)
    statuses = {r.status for r in results}
    for expected in ("kReached", "kReachedClosest", "kBudgetExhausted", "kNoPath",
                     "kInvalidStart", "kInvalidGoal"):
        assert getattr(offroad.AStarStatus, expected) in statuses, expected
    assert any(r.start_escaped for r in results) and any(r.goal_projected for r in results)
    assert any(len(r.shortcut) > 0 for r in results)


def test_astar_result_arrays_are_read_only_views():
    costs = np.zeros((20, 30), np.float32)
    r = offroad.AStarGrid().plan(costs, geometry_of(30, 20), (0, 0), (29, 19))
    assert r.cells.dtype == np.int32 and r.cells.shape == (30, 2)
    assert r.points.dtype == np.float64 and r.points.shape == (30, 2)
    assert not r.cells.flags.writeable and not r.points.flags.writeable
    with pytest.raises(ValueError):
        r.cells[0, 0] = 5
    assert r.cells.base is not None  # a view of the result's own vector, no copy
    assert r.has_path() and offroad.to_string(r.status) == "reached"


# ---------------------------------------------------------------------------------------------
# PurePursuit and ArcSegmentSampler

SAMPLER_FIELDS = ["speed_mps", "max_speed_mps", "horizon_s", "max_omega_rps", "omega_samples",
                  "t1_samples", "t2_samples", "remove_duplicates", "lookahead_m",
                  "curvature_weight", "distance_weight", "heading_weight", "heading_reference",
                  "keep_best", "outside_map_cost", "slow_down_fraction", "min_speed_mps"]


def sampler_params_query(p):
    values = [getattr(p, f) for f in SAMPLER_FIELDS]
    return ["params"] + [int(v) if isinstance(v, offroad.HeadingReference) else v for v in values]


def target_row(t):
    return [*t.point, t.heading_rad, t.segment, int(t.at_path_end)]


def candidate_row(c):
    t = c.cost
    return [c.index, t.map, t.curvature, t.distance, t.heading, t.total, t.distance_m,
            t.heading_error_rad, int(c.lethal), c.free_length_m]


def sampler_record(s, r, geometry):
    rec = {
        "status": [[int(r.status)]],
        "best": [candidate_row(r.best)],
        "candidates": [[len(r.candidates)]],
        "advice": [[int(r.advice), r.suggested_speed_mps]],
        "target": [target_row(r.target)],
        "pose": [list(r.pose)],
        "counts": [[r.completed, r.lethal, r.pruned]],
    }
    if r.candidates:
        rec["candidate"] = [candidate_row(c) for c in r.candidates]
    if r.best.index >= 0:
        i = r.best.index
        rec["sample"] = [s.sample(i, r.pose, 0.1).ravel().tolist()]
        rec["traverse_cells"] = [s.traverse_cells(i, r.pose, geometry).ravel().tolist()]
        rec["control_profile"] = [s.control_profile(i).ravel().tolist()]
        rec["pose_at"] = [list(s.pose_at(i, r.pose, 1.3)) + list(s.end_pose(i, r.pose))]
    return rec


def tables_record(s, start, dt_s):
    t, g = s.trajectories(), s.segments()
    traj = np.column_stack([t["family"], t["omega_index"], t["t1_index"], t["t2_index"],
                            t["omega_rps"], t["t1_s"], t["t2_s"], t["t3_s"], t["end"],
                            t["first_segment"], t["segment_count"]])
    seg = np.column_stack([g["t_start_s"], g["duration_s"], g["omega_rps"], g["start_distance_m"],
                           g["length_m"], g["start"], g["end"], g["center_x_m"], g["center_y_m"],
                           g["radius_m"], g["start_angle_rad"]])
    return {"trajectories": [traj.ravel()], "segments": [seg.ravel()],
            "end_poses": [s.end_poses(start).ravel()],
            "sample_poses": [s.sample_poses(start, dt_s).ravel()]}


def obstacle_cost_map(rng, geometry):
    """Graded ground with lethal discs, a free area around (1.3, -0.7), and a lethal ring of
    radius 2.0-2.6 m around (-8, 8) (every trajectory from its centre is lethal)."""
    costs = (0.5 * rng.random((geometry.height, geometry.width))).astype(np.float32)
    ix, iy = np.meshgrid(np.arange(geometry.width), np.arange(geometry.height))
    x = (geometry.origin_gx + ix + 0.5) * geometry.resolution_m
    y = (geometry.origin_gy + iy + 0.5) * geometry.resolution_m
    for cx, cy, radius in zip(rng.uniform(-14, 14, 25), rng.uniform(-14, 14, 25),
                              rng.uniform(0.4, 1.5, 25)):
        costs[(x - cx) ** 2 + (y - cy) ** 2 < radius ** 2] = INF
    costs[(x - 1.3) ** 2 + (y + 0.7) ** 2 < 1.5 ** 2] = 0.1
    ring = np.hypot(x + 8.0, y - 8.0)
    costs[ring < 2.6] = 0.2
    costs[(ring >= 2.0) & (ring < 2.6)] = INF
    return costs


def test_sampler_matches_cpp(tmp_path, run_reference):
    print(f"seed {SEED}")
    rng = np.random.default_rng(SEED)
    g = offroad.GridGeometry.centred_on(0.0, 0.0, 150, 0.2)
    costs = obstacle_cost_map(rng, g)
    np.save(tmp_path / "costs.npy", costs)
    start = offroad.Pose2(1.3, -0.7, 0.4)
    path = offroad.AStarGrid().plan_world(costs, g, (start.x, start.y), (13.0, 12.0)).points
    assert len(path) > 10
    custom = offroad.ArcSegmentSamplerParams(
        heading_reference=offroad.HeadingReference.kBearingToTarget, remove_duplicates=False,
        keep_best=5, lookahead_m=6.0, outside_map_cost=2.0, omega_samples=7, t1_samples=6,
        t2_samples=5, curvature_weight=0.5, distance_weight=2.0, heading_weight=1.5,
        slow_down_fraction=0.9, min_speed_mps=0.25, max_omega_rps=0.8, horizon_s=2.5)
    target = offroad.PathTarget(point=(5.0, 3.0), heading_rad=0.7, segment=3)
    evaluations = [(start, path), (offroad.Pose2(-8.0, 8.0, 1.0), path),       # all lethal
                   (offroad.Pose2(14.0, 14.2, 0.8), path),                       # leaves the map
                   (start, target), (start, np.zeros((0, 2))),                   # no target
                   (offroad.Pose2(NAN, 0.0, 0.0), path)]                         # invalid pose
    queries, python = [geometry_query(g)], []
    for params, speed in ((offroad.ArcSegmentSamplerParams(), None), (custom, 2.0)):
        sampler = offroad.ArcSegmentSampler(params)
        queries.append(sampler_params_query(params))
        if speed is not None:
            sampler.set_speed(speed)
            queries.append(["speed", speed])
        for pose, goal in evaluations:
            if isinstance(goal, offroad.PathTarget):
                queries.append(["target", *pose, *target_row(goal)])
            else:
                queries.append(["path", *pose, len(goal), *goal.ravel()])
            python.append(sampler_record(sampler, sampler.evaluate(costs, g, pose, goal), g))
        queries.append(["table", *start, 0.25])
        python.append(tables_record(sampler, start, 0.25))
    write_queries(tmp_path / "sampler.txt", queries)
    cpp = parse_records(run_reference("planning", "sampler", tmp_path / "costs.npy",
                                      tmp_path / "sampler.txt"))
    assert len(cpp) == len(python)
    for i, (rec_py, rec_cpp) in enumerate(zip(python, cpp)):
        assert_same_record(rec_py, rec_cpp, f"sampler record {i}")
    statuses = [rec["status"][0][0] for rec in python if "status" in rec]
    for expected in ("kOk", "kAllLethal", "kNoTarget", "kInvalidPose"):
        assert int(getattr(offroad.ArcSamplerStatus, expected)) in statuses, expected
    advice = {rec["advice"][0][0] for rec in python if "advice" in rec}
    assert {int(a) for a in (offroad.SpeedAdvice.kProceed, offroad.SpeedAdvice.kSlowDown,
                             offroad.SpeedAdvice.kStop)} <= advice
    assert python[0]["best"][0][8] == 0  # the chosen trajectory on the obstacle map is free


def test_sampler_arrays_have_one_row_per_trajectory():
    s = offroad.ArcSegmentSampler()
    assert len(s) == s.size() == 955
    poses = s.sample_poses(offroad.Pose2(1.0, 2.0, 0.5), 0.1)
    assert poses.shape == (955, 31, 3)
    # sample() ends at pose_at(T), the closed-form end_pose up to rounding.
    assert np.allclose(poses[:, -1], s.end_poses(offroad.Pose2(1.0, 2.0, 0.5)), rtol=0, atol=1e-9)
    table = s.trajectories()
    assert table["end"].shape == (955, 3) and table["omega_rps"].dtype == np.float64
    assert s.pursuit.params.lookahead_m == s.params.effective_lookahead_m() == 13.5


def test_pure_pursuit_matches_cpp(tmp_path, run_reference):
    print(f"seed {SEED}")
    rng = np.random.default_rng(SEED + 1)
    paths = [np.cumsum(rng.uniform(-1, 2, (20, 2)), axis=0) for _ in range(3)]
    paths.append(np.array([[2.0, 1.0]]))
    with_nan = paths[0].copy()
    with_nan[3] = NAN
    paths.append(with_nan)
    paths.append(np.array([[NAN, NAN]]))
    poses = [offroad.Pose2(*rng.uniform(-3, 3, 2), rng.uniform(-3, 3)) for _ in range(3)]
    queries, python = [], []
    for params in (offroad.PurePursuitParams(),
                   offroad.PurePursuitParams(lookahead_m=3.0, max_omega_rps=0.5)):
        pursuit = offroad.PurePursuit(params)
        queries.append(["params", params.lookahead_m, params.max_omega_rps])
        for pose in poses:
            for path in paths:
                flat = [len(path), *path.ravel()]
                queries.append(["target", *pose, *flat])
                t = pursuit.target(pose, path)
                python.append({"target": [target_row(t)]} if t else {"none": [[]]})
                queries.append(["command", *pose, 1.5, *flat])
                c = pursuit.command(pose, path, 1.5)
                python.append({"command": [[c.curvature_1pm, c.v_mps, c.omega_rps]],
                               "target": [target_row(c.target)]} if c else {"none": [[]]})
                queries.append(["target_point", *pose, 4.5, *flat])
                t = offroad.PurePursuit.target_point(pose, path, 4.5)
                python.append({"target": [target_row(t)]} if t else {"none": [[]]})
            queries.append(["curvature", *pose, 3.0, -1.0])
            python.append({"curvature": [[offroad.PurePursuit.curvature_to(pose, (3.0, -1.0))]]})
    write_queries(tmp_path / "pursuit.txt", queries)
    cpp = parse_records(run_reference("planning", "pursuit", tmp_path / "pursuit.txt"))
    assert len(cpp) == len(python)
    for i, (rec_py, rec_cpp) in enumerate(zip(python, cpp)):
        assert_same_record(rec_py, rec_cpp, f"pursuit record {i}")
    assert any("none" in rec for rec in python) and any("command" in rec for rec in python)


# ---------------------------------------------------------------------------------------------
# (d) errors

@pytest.fixture
def small_map():
    return np.zeros((20, 30), np.float32), geometry_of(30, 20, 0.5)


def planner_calls(costs, g):
    astar, sampler = offroad.AStarGrid(), offroad.ArcSegmentSampler()
    path = np.array([[1.0, 1.0], [5.0, 5.0]])
    return [lambda c=costs, gg=g: astar.plan(c, gg, (1, 1), (5, 5)),
            lambda c=costs, gg=g: astar.plan_world(c, gg, (1.0, 1.0), (5.0, 5.0)),
            lambda c=costs, gg=g: sampler.evaluate(c, gg, offroad.Pose2(1, 1, 0), path),
            lambda c=costs, gg=g: sampler.evaluate(c, gg, offroad.Pose2(1, 1, 0),
                                                   offroad.PathTarget(point=(5.0, 5.0)))]


@pytest.mark.parametrize("call", range(4))
def test_cost_array_refused_with_its_name(small_map, call):
    costs, g = small_map
    cases = [(costs.astype(np.float64), g, TypeError, "costs: expected dtype float32, got float64"),
             (costs.tolist(), g, TypeError, "costs: expected a float32 numpy array, got list"),
             (costs[:10], g, ValueError, "costs: shape (10, 30) does not match the geometry's"),
             (np.zeros((20, 30, 1), np.float32), g, ValueError, "costs: expected a non-empty 2-D"),
             (np.zeros((20, 60), np.float32)[:, ::2], g, ValueError,
              "costs: must be C-contiguous"),
             (costs, geometry_of(30, 20, 0.0), ValueError, "geometry.resolution_m")]
    for bad, geometry, error, message in cases:
        with pytest.raises(error, match=re.escape(message)):
            planner_calls(bad, geometry)[call]()


def test_path_and_cells_refused_with_their_names(small_map):
    costs, g = small_map
    astar, sampler, pose = offroad.AStarGrid(), offroad.ArcSegmentSampler(), offroad.Pose2()
    with pytest.raises(TypeError, match="path: expected dtype float64, got float32"):
        sampler.evaluate(costs, g, pose, np.zeros((3, 2), np.float32))
    with pytest.raises(ValueError, match=re.escape("path: expected shape (N, 2), got (3, 3)")):
        sampler.evaluate(costs, g, pose, np.zeros((3, 3)))
    with pytest.raises(TypeError, match="path: expected an"):
        offroad.PurePursuit().target(pose, [[0.0, 0.0]])
    with pytest.raises(TypeError, match="start: expected a cell"):
        astar.plan(costs, g, (1.5, 2), (3, 3))
    with pytest.raises(TypeError, match="goal: expected a cell"):
        astar.plan(costs, g, (1, 2), (3, 3, 3))
    with pytest.raises(ValueError, match="start: cell index beyond"):
        astar.plan(costs, g, (2 ** 40, 0), (3, 3))
    with pytest.raises(TypeError, match="goal: expected a point"):
        astar.plan_world(costs, g, (0.0, 0.0), ("a", 1.0))
    with pytest.raises(IndexError, match=re.escape("index: 955 out of range [0, 955)")):
        sampler.pose_at(955, pose, 0.0)


def test_start_and_goal_outside_the_map_as_cpp_reports_them(small_map):
    costs, g = small_map
    astar = offroad.AStarGrid()
    for start in ((-1, 0), (30, 5), (0, 20)):
        r = astar.plan(costs, g, start, (5, 5))
        assert r.status == offroad.AStarStatus.kInvalidStart and not r.has_path()
        assert len(r.cells) == 0 and r.cost == INF
    r = astar.plan(costs, g, (1, 1), (100, -3))
    assert r.status == offroad.AStarStatus.kReached and r.goal_projected
    assert r.goal_cell == (29, 0) == r.end_cell
    assert astar.plan_world(costs, g, (-0.1, 1.0), (5.0, 5.0)).status == \
        offroad.AStarStatus.kInvalidStart
    assert astar.plan_world(costs, g, (1.0, 1.0), (5.0, NAN)).status == \
        offroad.AStarStatus.kInvalidGoal


@pytest.mark.parametrize("make, field", [
    (lambda: offroad.AStarGrid(offroad.AStarGridParams(distance_weight=0.0)), "distance_weight"),
    (lambda: offroad.AStarGrid(offroad.AStarGridParams(cost_weight=-1.0)), "cost_weight"),
    (lambda: offroad.AStarGrid(offroad.AStarGridParams(min_cell_cost=NAN)), "min_cell_cost"),
    (lambda: offroad.AStarGrid(offroad.AStarGridParams(max_start_escape_m=-1.0)),
     "max_start_escape_m"),
    (lambda: offroad.AStarGrid().set_params(offroad.AStarGridParams(distance_weight=INF)),
     "distance_weight"),
    (lambda: offroad.ArcSegmentSampler(offroad.ArcSegmentSamplerParams(speed_mps=5.0)),
     "speed_mps"),
    (lambda: offroad.ArcSegmentSampler(offroad.ArcSegmentSamplerParams(keep_best=0)), "keep_best"),
    (lambda: offroad.ArcSegmentSampler(offroad.ArcSegmentSamplerParams(omega_samples=0)),
     "omega_samples"),
    (lambda: offroad.ArcSegmentSampler(offroad.ArcSegmentSamplerParams(outside_map_cost=-1.0)),
     "outside_map_cost"),
    (lambda: offroad.ArcSegmentSampler().set_speed(4.6), "speed_mps"),
    (lambda: offroad.ArcSegmentSampler().sample(0, offroad.Pose2(), 0.0), "dt_s"),
    (lambda: offroad.ArcSegmentSampler().sample_poses(offroad.Pose2(), -1.0), "dt_s"),
    (lambda: offroad.PurePursuit(offroad.PurePursuitParams(lookahead_m=0.0)), "lookahead_m"),
    (lambda: offroad.ArcSegmentSamplerParams(horizon_s=-1.0).validate(), "horizon_s"),
])
def test_bad_params_raise_invalid_parameter(make, field):
    with pytest.raises(offroad.InvalidParameter, match=field) as raised:
        make()
    assert raised.value.parameter == field
    assert isinstance(raised.value, ValueError)


def test_params_have_every_field_and_refuse_unknown_ones():
    p = offroad.AStarGridParams(heuristic=offroad.AStarHeuristic.kOctile, max_expansions=7)
    assert [f for f in ASTAR_FIELDS if f not in repr(p)] == []
    assert p.heuristic == offroad.AStarHeuristic.kOctile and p.max_expansions == 7
    assert offroad.AStarGrid(p).params.max_expansions == 7
    s = offroad.ArcSegmentSamplerParams()
    assert [f for f in SAMPLER_FIELDS if f not in repr(s)] == []
    with pytest.raises(TypeError, match="has no field 'max_expansion'"):
        offroad.AStarGridParams(max_expansion=3)
