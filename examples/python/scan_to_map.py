#!/usr/bin/env python3
"""Scan to map: one lidar scan through offroad.TerrainMapper, drawn with matplotlib.

    PYTHONPATH=build/python python3 examples/python/scan_to_map.py SCAN --out DIR
        [--size 512] [--resolution 0.2] [--robot-radius 0.6]

SCAN is a KITTI-layout .bin (float32 x, y, z, intensity) or a .pcd file, in the sensor frame;
the sensor is placed at the map frame's origin (identity pose), as offroad_scan2map does by
default. Written to DIR:
  height.png  the hole-filled height, unknown cells grey, obstacle cells magenta
  cost.png    log(1 + cost) of the inflated cost map, lethal cells red
  map.npz     every layer of the mapper with its geometry (offroad.load_npz reads it back)
The last line printed is
  points=<N> cells_observed=<N> lethal=<N> unknown=<N>
"""

import argparse
import pathlib

import matplotlib

matplotlib.use("Agg")  # files only: no display needed

import matplotlib.pyplot as plt  # noqa: E402  (after the backend is chosen)
import numpy as np  # noqa: E402
from matplotlib.colors import ListedColormap  # noqa: E402
from matplotlib.patches import Patch  # noqa: E402
from mpl_toolkits.axes_grid1.anchored_artists import AnchoredSizeBar  # noqa: E402

import offroad  # noqa: E402

GREY, MAGENTA, RED = "#9e9e9e", "#e040fb", "#d50000"


def map_scan(scan_path, size=512, resolution_m=0.2, robot_radius_m=0.6):
    """The scan through a TerrainMapper (n = 1): returns (mapper, points, stats of the update)."""
    read = offroad.read_pcd if scan_path.suffix == ".pcd" else offroad.read_kitti_scan
    points, _ = read(str(scan_path))
    params = offroad.TerrainMapperParams(scans=1)
    params.grid.size_cells = size
    params.grid.resolution_m = resolution_m
    params.cost_map.inflation.robot_radius_m = robot_radius_m
    mapper = offroad.TerrainMapper(params)
    stats = mapper.update(points, np.eye(4))
    return mapper, points, stats


def draw(layer, mapper, title, units, overlays, path, cmap="terrain", vmin=None, vmax=None):
    """One figure of `layer` in metres (+x right, +y up), unknown (NaN) cells grey, with colour
    bar, legend and a 10 m scale bar; overlays: (mask, colour, label) painted over it."""
    g = mapper.geometry()
    extent = (g.origin_x_m, g.origin_x_m + g.width * g.resolution_m,
              g.origin_y_m, g.origin_y_m + g.height * g.resolution_m)
    figure, axes = plt.subplots(figsize=(8, 7))
    colours = plt.get_cmap(cmap).copy()
    colours.set_bad(GREY)
    image = axes.imshow(np.ma.masked_invalid(layer), origin="lower", extent=extent, cmap=colours,
                        vmin=vmin, vmax=vmax, interpolation="nearest")
    legend = [Patch(color=GREY, label="unknown (no points)")]
    for mask, colour, label in overlays:
        axes.imshow(np.ma.masked_where(~mask, mask), origin="lower", extent=extent,
                    cmap=ListedColormap([colour]), interpolation="nearest")
        legend.append(Patch(color=colour, label=label))
    figure.colorbar(image, ax=axes, label=units)
    axes.legend(handles=legend, loc="upper right", fontsize=8)
    axes.add_artist(AnchoredSizeBar(axes.transData, 10.0, "10 m", "lower left", frameon=True))
    axes.set(title=title, xlabel="x (m)", ylabel="y (m)")
    figure.savefig(path, dpi=100)
    plt.close(figure)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("scan", type=pathlib.Path, help="KITTI .bin or .pcd scan (sensor frame)")
    parser.add_argument("--out", type=pathlib.Path, required=True, help="output folder")
    parser.add_argument("--size", type=int, default=512, help="map edge in cells")
    parser.add_argument("--resolution", type=float, default=0.2, help="cell edge, metres")
    parser.add_argument("--robot-radius", type=float, default=0.6, help="inflation radius, metres")
    args = parser.parse_args()

    mapper, points, stats = map_scan(args.scan, args.size, args.resolution, args.robot_radius)
    args.out.mkdir(parents=True, exist_ok=True)
    obstacle = mapper.obstacle_mask() > 0
    lethal = np.isinf(mapper.cost())
    name = f"{args.scan.name}, {mapper.geometry().width}^2 cells of {args.resolution:g} m"
    draw(mapper.height_filled(), mapper, f"height after hole filling\n{name}", "height (m)",
         [(obstacle, MAGENTA, "obstacle cell")], args.out / "height.png")
    top = np.log1p(mapper.params().cost.obstacle_cost)
    shown = np.log1p(np.minimum(mapper.cost(), mapper.params().cost.obstacle_cost))
    draw(np.where(np.isnan(mapper.height_filled()), np.nan, shown), mapper,
         f"cost (default cost, inflated by {args.robot_radius:g} m)\n{name}",
         f"log(1 + cost); {top:.3g} = obstacle cost", [(lethal, RED, "lethal")],
         args.out / "cost.png", cmap="viridis", vmin=0.0, vmax=top)
    offroad.save_npz(args.out / "map.npz", mapper, frame="map")
    unknown = int(np.isnan(mapper.height_filled()).sum())
    print(f"points={len(points)} cells_observed={stats.scan.cells_observed} "
          f"lethal={stats.cost.lethal} unknown={unknown}")


if __name__ == "__main__":
    main()
