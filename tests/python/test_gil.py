"""The GIL is released around the calls that map, plan and fuse: while one thread is inside
such a call, another keeps running Python. Measured as the other thread's longest stall, which
stays far below the call's duration (with the GIL held it would be the whole call; the last test
shows the measurement sees that)."""

import re
import threading
import time

import numpy as np

import offroad

SEED = 20261220


def longest_stall_during(call):
    """(duration of call() in a worker thread, longest gap between two iterations of a Python
    loop in this thread while the worker ran)."""
    durations = []

    def work():
        start = time.perf_counter()
        call()
        durations.append(time.perf_counter() - start)

    worker = threading.Thread(target=work)
    last, longest = time.perf_counter(), 0.0
    worker.start()
    while worker.is_alive():
        now = time.perf_counter()
        longest, last = max(longest, now - last), now
    worker.join()
    return durations[0], longest


def assert_releases_gil(call, what):
    duration, stall = longest_stall_during(call)
    print(f"{what}: call {duration:.3f} s, longest stall of the other thread {stall:.4f} s")
    assert duration > 0.05, f"{what}: the call is too short to tell"
    assert stall < 0.5 * duration, what


def wide_cloud(count):
    """`count` points over a 400 m square (the maps below cover it): enough work that one call
    takes a few tenths of a second, long beside any scheduling gap of the other thread."""
    rng = np.random.default_rng(SEED)
    print(f"seed {SEED}")
    points = rng.uniform(-200.0, 200.0, (count, 3)).astype(np.float32)
    points[:, 2] = rng.uniform(-1.5, 1.0, count)
    return points


def test_terrain_mapper_update_releases_the_gil():
    params = offroad.TerrainMapperParams(scans=2)
    params.grid.size_cells = 2048  # 410 m at 0.2 m
    params.rasterizer.roi_radius_m = 200.0
    mapper = offroad.TerrainMapper(params)
    points, pose = wide_cloud(2_000_000), np.eye(4)
    mapper.update(points, pose)  # warm-up
    assert_releases_gil(lambda: mapper.update(points, pose), "TerrainMapper.update")


def test_scan_rasterizer_releases_the_gil():
    rasterizer = offroad.ScanRasterizer(offroad.ScanRasterizerParams(roi_radius_m=200.0))
    layers = offroad.ScanLayers(offroad.WrappingGridParams(size_cells=2048))
    points, pose = wide_cloud(6_000_000), np.eye(4)
    rasterizer.rasterize(points, pose, layers)
    assert_releases_gil(lambda: rasterizer.rasterize(points, pose, layers), "ScanRasterizer.rasterize")


def test_astar_plan_releases_the_gil():
    costs = np.random.default_rng(SEED).uniform(0, 1, (1200, 1200)).astype(np.float32)
    print(f"seed {SEED}")
    g = offroad.GridGeometry.centred_on(0.0, 0.0, 1200, 1.0)
    astar = offroad.AStarGrid(offroad.AStarGridParams(heuristic=offroad.AStarHeuristic.kZero))
    astar.plan(costs, g, (0, 0), (1199, 1199))  # warm-up: allocation
    assert_releases_gil(lambda: astar.plan(costs, g, (0, 0), (1199, 1199)), "AStarGrid.plan")


def test_planar_fusion_batch_releases_the_gil():
    fusion = offroad.PlanarFusion(offroad.PlanarFusionParams())
    fusion.reset(0.0, np.zeros(5), np.eye(5) * 0.01)
    count = 200_000
    rows = np.zeros((count, 8))
    rows[:, 0] = int(offroad.PlanarSensor.kOdometry)
    rows[:, 1] = np.arange(1, count + 1) * 0.02
    rows[:, 2] = 1.0  # v, m/s
    rows[:, 3] = 0.1  # omega, rad/s
    rows[:, 4] = rows[:, 7] = 1e-4  # covariance diagonal
    assert_releases_gil(lambda: fusion.add_batch(rows), "PlanarFusion.add_batch")


def test_the_measurement_sees_a_call_that_holds_the_gil():
    """The control: a C call that keeps the GIL (the regex engine backtracking) stalls the other
    thread for nearly all of it, so the assertions above can fail."""
    pattern = re.compile(r"(a|aa)*c")
    subject = "a" * 30
    duration, stall = longest_stall_during(lambda: pattern.match(subject))
    print(f"regex: call {duration:.3f} s, longest stall of the other thread {stall:.4f} s")
    assert duration > 0.05
    assert stall > 0.5 * duration
