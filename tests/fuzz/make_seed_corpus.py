#!/usr/bin/env python3
"""Writes the tiny synthetic seed corpus in tests/fuzz/corpus/<target>/ (valid and invalid
inputs made up here; never real data). Rerun after editing; the output is committed.
Files named regress_* are inputs the fuzzers once found (fixed since); they are kept as they are."""
import os
import struct

HERE = os.path.dirname(os.path.abspath(__file__))


def f32(*values):
    return struct.pack("<%df" % len(values), *values)


def kitti():
    nan, inf = float("nan"), float("inf")
    return {
        "one_point.bin": f32(1.5, -2.0, 0.25, 7.0),
        "three_points_one_zero.bin": f32(1, 2, 3, 0.5, 0, 0, 0, 9, -4, 5.5, 1e3, 0),
        "non_finite.bin": f32(nan, 1, 2, 0, inf, -inf, 0, 1, 0, 0, -0.0, 3),
        "all_zero.bin": f32(0, 0, 0, 0, 0, 0, 0, 1),
        "empty.bin": b"",
        "truncated.bin": f32(1, 2, 3, 4, 5, 6)[:-3],
    }


def pcd_header(fields, sizes, types, n, kind, counts=None, extra=""):
    h = "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\n"
    h += "FIELDS " + " ".join(fields) + "\nSIZE " + " ".join(map(str, sizes)) + "\n"
    h += "TYPE " + " ".join(types) + "\n"
    if counts:
        h += "COUNT " + " ".join(map(str, counts)) + "\n"
    h += extra
    h += "WIDTH %d\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS %d\nDATA %s\n" % (n, n, kind)
    return h.encode()


def pcd():
    xyzi = ["x", "y", "z", "intensity"]
    out = {
        "ascii_xyzi.pcd": pcd_header(xyzi, [4] * 4, "FFFF", 3, "ascii")
        + b"1 2 3 0.5\n0 0 0 1\n-1.5e2 nan inf 7\n",
        "ascii_crlf_comments.pcd": pcd_header(["x", "y", "z"], [4] * 3, "FFF", 2, "ascii").replace(b"\n", b"\r\n")
        + b"1 2 3\r\n\r\n+4 5 -6\r\n",
        "binary_xyzi.pcd": pcd_header(xyzi, [4] * 4, "FFFF", 2, "binary") + f32(1, 2, 3, 4, 0, 0, 0, 5),
        "binary_mixed_types.pcd": pcd_header(["z", "rgb", "x", "ring", "y", "intensity"], [8, 4, 4, 2, 8, 1],
                                             ["F", "U", "F", "U", "F", "U"], 1, "binary", counts=[1, 1, 1, 2, 1, 1])
        + struct.pack("<dIfHHdB", 3.0, 0xff00ff, 1.0, 5, 6, 2.0, 200),
        "binary_nan_point.pcd": pcd_header(xyzi, [4] * 4, "FFFF", 2, "binary")
        + f32(float("nan"), float("nan"), float("nan"), 0, 1, 1, 1, 1),
        "v05_points_only.pcd": b"VERSION .5\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nPOINTS 1\nDATA ascii\n1 2 3\n",
        "empty_cloud.pcd": pcd_header(["x", "y", "z"], [4] * 3, "FFF", 0, "binary"),
        "bad_missing_z.pcd": pcd_header(["x", "y"], [4, 4], "FF", 1, "ascii") + b"1 2\n",
        "bad_compressed.pcd": pcd_header(["x", "y", "z"], [4] * 3, "FFF", 1, "binary_compressed") + b"\0" * 12,
        "bad_truncated_binary.pcd": pcd_header(["x", "y", "z"], [4] * 3, "FFF", 2, "binary") + f32(1, 2, 3, 4),
        "bad_too_many_ascii.pcd": pcd_header(["x", "y", "z"], [4] * 3, "FFF", 1, "ascii") + b"1 2 3\n4 5 6\n",
    }
    return out


def npy(dict_text, data, major=1):
    d = dict_text.encode()
    pre = 10 if major == 1 else 12
    pad = (64 - (pre + len(d) + 1) % 64) % 64
    d += b" " * pad + b"\n"
    length = struct.pack("<H", len(d)) if major == 1 else struct.pack("<I", len(d))
    return b"\x93NUMPY" + bytes([major, 0]) + length + d + data


def npys():
    return {
        "grid_2x3.npy": npy("{'descr': '<f4', 'fortran_order': False, 'shape': (2, 3), }", f32(*range(6))),
        "vector_4.npy": npy("{'descr': '<f4', 'fortran_order': False, 'shape': (4,), }",
                            f32(1, float("nan"), float("inf"), -0.0)),
        "v2_grid_1x1.npy": npy("{'descr': '<f4', 'fortran_order': False, 'shape': (1, 1), }", f32(2.5), major=2),
        "empty_0x5.npy": npy("{'descr': '<f4', 'fortran_order': False, 'shape': (0, 5), }", b""),
        "bad_dtype_f8.npy": npy("{'descr': '<f8', 'fortran_order': False, 'shape': (1, 1), }", b"\0" * 8),
        "bad_fortran.npy": npy("{'descr': '<f4', 'fortran_order': True, 'shape': (2, 2), }", f32(1, 2, 3, 4)),
        "bad_3d.npy": npy("{'descr': '<f4', 'fortran_order': False, 'shape': (1, 1, 1), }", f32(1)),
        "bad_short_data.npy": npy("{'descr': '<f4', 'fortran_order': False, 'shape': (2, 2), }", f32(1, 2, 3)),
    }


def esri():
    h = "ncols 3\nnrows 2\nxllcorner 100.5\nyllcorner -20\ncellsize 0.5\nNODATA_value -9999\n"
    return {
        "grid_3x2.asc": (h + "1 2 3\n4 -9999 6\n").encode(),
        "centres_wrapped.asc": b"NCOLS 2\r\nNROWS 2\r\nXLLCENTER 0\r\nYLLCENTER 0\r\nCELLSIZE 1e1\r\n"
        b"1.5 2.5\r\n3.5\r\n4.5\r\n",
        "no_nodata_line.asc": b"ncols 1\nnrows 1\nxllcorner 0\nyllcorner 0\ncellsize 2\n-9999\n",
        "nan_and_inf.asc": b"ncols 2\nnrows 1\nxllcorner 0\nyllcorner 0\ncellsize 1\nnodata_value 0\nnan 1e40\n",
        "bad_unknown_key.asc": b"ncols 1\nnrows 1\nxllcorner 0\nyllcorner 0\ndx 1\n5\n",
        "bad_too_few.asc": (h + "1 2 3\n4\n").encode(),
        "bad_cellsize.asc": b"ncols 1\nnrows 1\nxllcorner 0\nyllcorner 0\ncellsize 0\n5\n",
    }


def movingai():
    scen_line = "0\tmaps/dao/tiny.map\t4\t3\t0\t0\t3\t2\t3.82842712\n"
    return {
        "map_4x3.map": b"type octile\nheight 3\nwidth 4\nmap\n..@.\nG.T.\nS..W\n",
        "map_crlf_width_first.map": b"type octile\r\nwidth 2\r\nheight 2\r\nmap\r\n.@\r\nO.\r\n\r\n",
        "map_1x1_no_newline.map": b"type octile\nheight 1\nwidth 1\nmap\n.",
        "bad_map_short_row.map": b"type octile\nheight 2\nwidth 3\nmap\n...\n..\n",
        "bad_map_char.map": b"type octile\nheight 1\nwidth 2\nmap\n.x\n",
        "bad_map_huge_header.map": b"type octile\nheight 32768\nwidth 32768\nmap\n..\n",
        "scen_two.scen": ("version 1\n" + scen_line + "\n" + scen_line.replace("\t0\t0\t", "\t1\t2\t")).encode(),
        "scen_spaces_v10.scen": b"version 1.0\r\n3 den.map 10 10 9 9 0 0 12.7279\r\n",
        "bad_scen_goal_outside.scen": b"version 1\n0\tm.map\t4\t3\t0\t0\t4\t2\t1\n",
        "bad_scen_columns.scen": b"version 1\n0\tm.map\t4\t3\t0\t0\t3\n",
        "bad_scen_length.scen": b"version 1\n0\tm.map\t4\t3\t0\t0\t3\t2\tnan\n",
    }


def astar_grid(w, h, cells, start, goal, res=0, origin=(0, 0), options=0, weights=0, limits=0, world=None):
    """Bytes in the order fuzz_astar_grid.cpp reads them; cells is a string of cost-table indices
    ('0' free, '4' cost 1, '9' cost 100, 'c' +inf, 'e' NaN, ...), row y = 0 first."""
    out = bytes([w - 1, h - 1, res, origin[0] + 3, origin[1] + 3, options, weights, limits])
    out += bytes(int(c, 16) for c in cells) + b"\x0f"  # compare with the other and a fresh planner
    if world is not None:
        out += b"\x01"
        for v in world:
            out += b"\x10" + struct.pack("<d", v)  # mode 16..19: raw double bits
        return out
    return out + bytes([0, start[0] + 2, start[1] + 2, goal[0] + 3, goal[1] + 3, 0])


def astar():
    wall = "0000000" "000c000" "000c000" "000c000" "0000000"
    return {
        "open_8x8_octile.bin": astar_grid(8, 8, "0" * 64, (0, 0), (7, 7), options=1),
        "wall_no_corner_cut.bin": astar_grid(7, 5, wall, (1, 2), (5, 2)),
        "wall_corner_cut_zero_h.bin": astar_grid(7, 5, wall, (1, 2), (5, 2), options=2 | 4, res=1),
        "graded_costs_floor.bin": astar_grid(5, 4, "0456789a" "0405" "b9876540", (0, 0), (4, 3), weights=0x26),
        "lethal_start_escape.bin": astar_grid(4, 4, "cc00" "cc00" "0000" "0000", (0, 0), (3, 3), weights=0x80),
        "lethal_goal_closest.bin": astar_grid(5, 5, "0" * 12 + "c" + "0" * 12, (0, 0), (2, 2), options=16),
        "sealed_goal_probe.bin": astar_grid(6, 6, "000000" "0cccc0" "0c00c0" "0c00c0" "0cccc0" "000000",
                                            (0, 0), (2, 2), limits=0x40, options=8),
        "budget.bin": astar_grid(9, 9, "0" * 81, (0, 0), (8, 8), limits=3 | (5 << 2)),
        "outside_start_goal.bin": astar_grid(3, 3, "0e0" "000" "0c0", (-2, 1), (9, -3)),
        "world_nan_goal.bin": astar_grid(3, 3, "0" * 9, None, None, world=(0.5, 0.5, float("nan"), 1.0)),
        "world_far_goal.bin": astar_grid(4, 3, "0" * 12, None, None, origin=(-1, 2), world=(0.1, 2.5, 1e9, -1e300)),
    }


def main():
    for target, files in (("kitti_reader", kitti()), ("pcd_reader", pcd()), ("npy_reader", npys()),
                          ("esri_ascii_reader", esri()), ("movingai", movingai()),
                          ("astar_grid", astar())):
        folder = os.path.join(HERE, "corpus", target)
        os.makedirs(folder, exist_ok=True)
        for old in os.listdir(folder):
            if not old.startswith("regress_"):
                os.remove(os.path.join(folder, old))
        for name, content in files.items():
            with open(os.path.join(folder, name), "wb") as f:
                f.write(content)


if __name__ == "__main__":
    main()
