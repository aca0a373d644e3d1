#!/usr/bin/env python3
"""Replay of a KITTI odometry sequence through offroad.TerrainMapper, with the real-drive
replay's two measurements of the map (docs/evaluation.md):

- next-scan height error: for each scan k >= 1, |scan k's max height - the fused max height
  before scan k| over the cells scan k observes within the ROI radius; printed as percentiles;
- driven cells: the cells of each cost map that the recorded trajectory of the next 30 m
  crosses, and how many of them the map calls lethal (a right map: none; the car drove there).

    PYTHONPATH=build/python python3 examples/python/replay_kitti.py SEQUENCE_DIR [--ahead 30]

SEQUENCE_DIR holds velodyne/*.bin (or *.pcd), poses.txt (camera-0 poses) and calib.txt (Tr: lidar to
camera 0). The last line printed is
  scans=<N> height_errors=<N> height_err_p50_m=<m> height_err_p90_m=<m> driven_cells=<N>
  driven_lethal=<N>   (one line)
"""

import argparse

import offroad


def replay(folder, ahead_m=30.0):
    """Maps every scan of the sequence at its recorded pose; returns (scans, NextScanHeightError,
    DrivenCells summed over the frames)."""
    sequence = offroad.list_scan_sequence(str(folder))
    velo_to_cam0 = offroad.read_kitti_calib_tr(sequence.calib)
    poses = offroad.read_pose_file(sequence.poses, offroad.PoseFormat.kKitti, velo_to_cam0)
    lidar_to_world = poses.lidar_to_world
    trajectory = lidar_to_world[:, :2, 3].copy()  # the lidar's world x, y per scan, metres
    read = offroad.read_pcd if sequence.format == offroad.ScanFormat.kPcd else offroad.read_kitti_scan
    params = offroad.TerrainMapperParams()
    mapper = offroad.TerrainMapper(params)
    rasterizer, scan = offroad.ScanRasterizer(params.rasterizer), offroad.ScanLayers(params.grid)
    height_error, driven = offroad.NextScanHeightError(), offroad.DrivenCells()
    for k, path in enumerate(sequence.scans):
        points, _ = read(path)
        if k > 0:  # scan k alone against the map of scans < k, before the mapper takes it
            rasterizer.rasterize(points, lidar_to_world[k], scan)
            fused = mapper.fused()
            height_error.add(scan.extract(offroad.ScanLayer.kMaxHeight), scan.roi_geometry(),
                             fused.max_height_m, fused.geometry, trajectory[k],
                             params.rasterizer.roi_radius_m)
        mapper.update(points, lidar_to_world[k])
        ahead = offroad.trajectory_ahead(trajectory, k, ahead_m)
        driven += offroad.count_driven_cells(mapper.cost(), mapper.geometry(), ahead)
    return len(sequence.scans), height_error, driven


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("sequence", help="KITTI sequence folder (velodyne/, poses.txt, calib.txt)")
    parser.add_argument("--ahead", type=float, default=30.0,
                        help="length of the recorded trajectory ahead checked per frame, metres")
    args = parser.parse_args()
    scans, height_error, driven = replay(args.sequence, args.ahead)
    print(f"scans={scans} height_errors={height_error.count()} "
          f"height_err_p50_m={height_error.percentile(50.0)!r} "
          f"height_err_p90_m={height_error.percentile(90.0)!r} "
          f"driven_cells={driven.cells} driven_lethal={driven.lethal}")


if __name__ == "__main__":
    main()
