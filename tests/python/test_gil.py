"""The GIL is released around the calls that map, fuse and read: while one thread is inside
such a call, another keeps running Python. Measured as the other thread's longest stall, which
stays far below the call's duration (with the GIL held it would be the whole call). The planning
part checks AStarGrid.plan the same way (test_planning.py)."""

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


def big_cloud():
    rng = np.random.default_rng(SEED)
    print(f"seed {SEED}")
    points = rng.uniform(-25.0, 25.0, (3_000_000, 4)).astype(np.float32)
    points[:, 2] = rng.uniform(-1.5, 1.0, len(points))
    return points


def test_terrain_mapper_update_releases_the_gil():
    mapper = offroad.TerrainMapper(offroad.TerrainMapperParams())
    points, pose = big_cloud(), np.eye(4)
    mapper.update(points, pose)  # warm-up
    assert_releases_gil(lambda: mapper.update(points, pose), "TerrainMapper.update")


def test_scan_rasterizer_releases_the_gil():
    params = offroad.ScanRasterizerParams()
    rasterizer = offroad.ScanRasterizer(params)
    layers = offroad.ScanLayers(offroad.WrappingGridParams())
    points, pose = big_cloud(), np.eye(4)
    rasterizer.rasterize(points, pose, layers)
    assert_releases_gil(lambda: rasterizer.rasterize(points, pose, layers), "ScanRasterizer.rasterize")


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
