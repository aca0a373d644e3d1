"""examples/python/: both scripts run on the real data (matplotlib on its Agg backend), and what
they write and print equals what the same library calls give when made here directly."""

import os
import pathlib
import re
import subprocess
import sys

import numpy as np

import offroad

EXAMPLES = pathlib.Path(__file__).resolve().parents[2] / "examples" / "python"
SCAN = "lidar/rellis3d_vlp32c_000104.bin"
SEQUENCE = "sequences/kitti00_000000-000015"


def run_example(name, *args):
    """Runs examples/python/NAME with the suite's interpreter; returns its last line as a dict."""
    env = dict(os.environ, MPLBACKEND="Agg")
    done = subprocess.run([sys.executable, str(EXAMPLES / name), *map(str, args)], env=env,
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, f"{name} failed ({done.returncode}): {done.stderr}"
    last = done.stdout.strip().splitlines()[-1]
    return dict(re.findall(r"(\w+)=(\S+)", last))


def colour_fraction(image, rgb):
    """The fraction of an RGBA float image's pixels of colour rgb (0..255 ints)."""
    target = np.array(rgb, np.float32) / 255.0
    return float((np.abs(image[..., :3] - target) < 2.0 / 255.0).all(axis=-1).mean())


def test_scan_to_map(tmp_path, data_dir):
    out = tmp_path / "out"
    printed = run_example("scan_to_map.py", data_dir / SCAN, "--out", out)

    # The same calls, made here.
    points, _ = offroad.read_kitti_scan(str(data_dir / SCAN))
    params = offroad.TerrainMapperParams(scans=1)
    params.grid.size_cells, params.grid.resolution_m = 512, 0.2
    params.cost_map.inflation.robot_radius_m = 0.6
    mapper = offroad.TerrainMapper(params)
    stats = mapper.update(points, np.eye(4))
    assert printed == {"points": str(len(points)),
                       "cells_observed": str(stats.scan.cells_observed),
                       "lethal": str(stats.cost.lethal),
                       "unknown": str(int(np.isnan(mapper.height_filled()).sum()))}
    assert stats.cost.lethal > 0

    arrays, geometry = offroad.load_npz(out / "map.npz")
    for name in ("height_filled", "certainty_filled", "slope", "step_height", "obstacle_mask",
                 "cost"):
        assert np.array_equal(arrays[name], getattr(mapper, name)(), equal_nan=True), name
    g = mapper.geometry()
    assert (geometry["width"], geometry["height"], geometry["origin_gx"], geometry["origin_gy"],
            geometry["resolution_m"], geometry["frame"]) == (
        g.width, g.height, g.origin_gx, g.origin_gy, g.resolution_m, "map")

    import matplotlib.image
    for name in ("height.png", "cost.png"):
        image = matplotlib.image.imread(out / name)
        assert image.shape[:2] == (700, 800), name
        assert colour_fraction(image, (0x9e, 0x9e, 0x9e)) > 0.05, f"{name}: no unknown (grey) cells"
    cost = matplotlib.image.imread(out / "cost.png")
    assert colour_fraction(cost, (0xd5, 0x00, 0x00)) > 0.0005, "cost.png: no lethal (red) cells"
    height = matplotlib.image.imread(out / "height.png")
    assert colour_fraction(height, (0xe0, 0x40, 0xfb)) > 0.0001, "height.png: no obstacle cells"


def test_replay_kitti(data_dir):
    folder = data_dir / SEQUENCE
    printed = run_example("replay_kitti.py", folder)

    # The same calls, made here.
    sequence = offroad.list_scan_sequence(str(folder))
    tr = offroad.read_kitti_calib_tr(sequence.calib)
    poses = offroad.read_pose_file(sequence.poses, offroad.PoseFormat.kKitti, tr).lidar_to_world
    xy = np.ascontiguousarray(poses[:, :2, 3])
    params = offroad.TerrainMapperParams()
    mapper = offroad.TerrainMapper(params)
    rasterizer, layers = offroad.ScanRasterizer(params.rasterizer), offroad.ScanLayers(params.grid)
    errors, driven = offroad.NextScanHeightError(), offroad.DrivenCells()
    for k, path in enumerate(sequence.scans):
        points, _ = offroad.read_pcd(path)  # the shared sequence is PCD (its README)
        if k > 0:
            rasterizer.rasterize(points, poses[k], layers)
            errors.add(layers.extract(offroad.ScanLayer.kMaxHeight), layers.roi_geometry(),
                       mapper.fused().max_height_m, mapper.fused().geometry, xy[k],
                       params.rasterizer.roi_radius_m)
        mapper.update(points, poses[k])
        driven += offroad.count_driven_cells(mapper.cost(), mapper.geometry(),
                                             offroad.trajectory_ahead(xy, k, 30.0))
    assert len(sequence.scans) == 16 and errors.count() > 1000 and driven.cells > 100
    assert printed == {"scans": "16", "height_errors": str(errors.count()),
                       "height_err_p50_m": repr(errors.percentile(50.0)),
                       "height_err_p90_m": repr(errors.percentile(90.0)),
                       "driven_cells": str(driven.cells), "driven_lethal": str(driven.lethal)}
    print(printed)
