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


def lzf_literals(data):
    """LZF literal runs (control byte = run length - 1, at most 32 bytes a run)."""
    out = b""
    for i in range(0, len(data), 32):
        run = data[i:i + 32]
        out += bytes([len(run) - 1]) + run
    return out


def lzf_reference(length, distance):
    """An LZF back reference: copy `length` (3..264) bytes from `distance` (1..8192) back."""
    code, d = length - 2, distance - 1
    if code < 7:
        return bytes([code << 5 | d >> 8, d & 0xff])
    return bytes([7 << 5 | d >> 8, code - 7, d & 0xff])


def compressed_body(stream, uncompressed_size):
    return struct.pack("<II", len(stream), uncompressed_size) + stream


def pcd_compressed():
    xyzi = ["x", "y", "z", "intensity"]
    # 3 points as blocks x x x, y y y, z z z, i i i: literal runs only.
    soa = f32(1, -2, 0.5, 3, 4, 5, 0, 7, 8, 9, float("nan"), 2)
    # 4 points of x = 1, y = 2, z = 3 (float32): one literal value, then an overlapping copy.
    runs = b"".join(lzf_literals(f32(v)) + lzf_reference(12, 4) for v in (1, 2, 3))
    padded = f32(1, 2) + b"\xaa" * 6 + f32(3, 4, 5, 6)  # x, _ (U1 COUNT 3, stored), y, z of 2 points
    return {
        "compressed_xyzi.pcd": pcd_header(xyzi, [4] * 4, "FFFF", 3, "binary_compressed")
        + compressed_body(lzf_literals(soa), len(soa)),
        "compressed_runs.pcd": pcd_header(["x", "y", "z"], [4] * 3, "FFF", 4, "binary_compressed")
        + compressed_body(runs, 48),
        "compressed_padding_stored.pcd": pcd_header(["x", "_", "y", "z"], [4, 1, 4, 4], "FUFF", 2,
                                                    "binary_compressed", counts=[1, 3, 1, 1])
        + compressed_body(lzf_literals(padded), len(padded)),
        "compressed_empty.pcd": pcd_header(["x", "y", "z"], [4] * 3, "FFF", 0, "binary_compressed")
        + compressed_body(b"", 0),
        "bad_compressed_reference_before_start.pcd": pcd_header(["x", "y", "z"], [4] * 3, "FFF", 1,
                                                                "binary_compressed")
        + compressed_body(lzf_literals(f32(1)) + lzf_reference(8, 5), 12),
    }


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
    out.update(pcd_compressed())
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


# Values in the encoding of fuzz_input.hpp: an "ordinary" value is mode byte 20 and an int16
# fraction of the read's scale; specials are mode bytes 0..15 (0 NaN, 1 +inf, 2 -inf, 3 0, 5 1e6,
# 9 1e30, ...); mode 16 is followed by raw bits.
def val(v, scale):
    q = max(-32768, min(32767, int(round(v / scale * 32768.0))))
    return b"\x14" + struct.pack("<h", q)


def special(k):
    return bytes([k])


def raw_f(v):
    return b"\x10" + struct.pack("<f", v)


def terrain_scan(points, t=(0.0, 0.0, 0.0), absolute=False, quaternion=None):
    mode = (1 if absolute else 0) | (2 if quaternion else 0)
    out = bytes([mode]) + b"".join(val(c, 1e3 if absolute else 3.0) if isinstance(c, float) else c for c in t)
    if quaternion:
        out += b"".join(val(c, 1.0) for c in quaternion)
    out += bytes([len(points)])
    for x, y, z in points:
        out += b"".join(c if isinstance(c, bytes) else val(c, sc) for c, sc in ((x, 20.0), (y, 20.0), (z, 4.0)))
    return out


def terrain():
    ground = [(0.3 * i - 3.0, 0.25 * (i % 7) - 1.0, -1.0) for i in range(30)]
    rock = [(1.0, 1.0, -1.0), (1.05, 1.02, 0.2), (1.1, 1.1, -0.9)]
    bad = [(special(0), 1.0, 0.0), (special(1), 0.0, 1.0), (0.0, 0.0, 0.0), (special(5), 1.0, 1.0),
           (raw_f(1e-40), 2.0, -1.0), (2.0, special(9), 0.0), (1.5, -1.5, -1.0)]
    return {
        "flat_ground_one_scan.bin": bytes([0x00, 0x00]) + terrain_scan(ground),
        "three_scans_ring3_obstacle.bin": bytes([0x40 | 0x10, 0x10]) + terrain_scan(ground + rock)
        + terrain_scan(ground, t=(0.5, 0.0, 0.0)) + terrain_scan(rock, t=(0.5, 0.2, 0.0)),
        "bad_points.bin": bytes([0x21, 0x05]) + terrain_scan(bad + ground[:5]),
        "nan_pose_then_valid.bin": bytes([0x20, 0x00]) + terrain_scan(ground, t=(special(0), 0.0, 0.0))
        + terrain_scan(ground),
        "jump_larger_than_map.bin": bytes([0x22, 0x01]) + terrain_scan(ground)
        + terrain_scan(ground, t=(special(5), 0.0, 0.0), absolute=True) + terrain_scan(rock),
        "rotated_pose_small_radius.bin": bytes([0x0e, 0x12]) + terrain_scan(ground + rock, quaternion=(0.9, 0.1, 0.3, 0.2)),
        "huge_limit_far_points.bin": bytes([0x03, 0x0f]) + terrain_scan([(special(9), 1.0, 1.0), (500.0, 2.0, 1.0)] + rock),
    }


def fusion_step(op, t, a, b, r_mode=1, r_values=None, query=None):
    out = bytes([op]) + t + a + b + bytes([r_mode])
    if r_mode >= 200:
        out += b"".join(r_values)
    if op & 0x20:
        out += query
    return out


def fusion(setup=0x00, history=6, noise=0, steps=()):
    # setup: gates (odometry, gps, heading, yaw rate) 2 bits each: 0 inf, 1 13.82, 2 1, 3 1e-6.
    out = bytes([setup, history - 2, 0, 2, 2, noise])
    if not noise & 16:
        out += val(10.0, 100.0) + b"".join(val(v, 50.0) for v in (1.0, 2.0, 0.3, 1.0, 0.0)) + bytes([0, 0, 0, 0, 0])
    return out + b"".join(steps)


def planar_fusion():
    dt = val(0.1, 0.5)
    drive = [fusion_step(0, dt, val(1.0, 4.0), val(0.1, 4.0)) for _ in range(4)]
    drive += [fusion_step(1, dt, val(0.1, 4.0), val(0.0, 4.0)), fusion_step(3, dt, val(1.4, 200.0), val(2.1, 200.0)),
              fusion_step(2, dt, val(0.35, 4.0), val(0.0, 4.0)), fusion_step(4 | 0x20, dt, val(0.01, 4.0),
                                                                               val(-0.02, 4.0), query=val(0.5, 2.0))]
    late = drive[:3] + [fusion_step(0 | 0x40, val(-0.15, 0.5), val(0.9, 4.0), val(0.0, 4.0)),
                        fusion_step(3 | 0x40, val(-0.45, 0.5), val(1.0, 200.0), val(2.0, 200.0)),
                        fusion_step(0, special(0), val(1.0, 4.0), val(0.0, 4.0)),
                        fusion_step(0 | 0x80, val(900.0, 1e3), val(1.0, 4.0), val(0.0, 4.0))]
    outlier = drive[:4] + [fusion_step(3, dt, val(101.0, 200.0), val(2.0, 200.0)),
                           fusion_step(3, dt, val(1.5, 200.0), val(-98.0, 200.0))]
    weird_r = drive[:2] + [fusion_step(3, dt, val(1.0, 200.0), val(2.0, 200.0), r_mode=200,
                                       r_values=(val(0.5, 1.0), val(0.9, 1.0), val(0.9, 1.0), val(0.5, 1.0))),
                           fusion_step(2, dt, val(0.2, 4.0), val(0.0, 4.0), r_mode=3),
                           fusion_step(0, special(3), special(5), val(0.0, 4.0))]
    return {
        "drive_all_sensors.bin": fusion(steps=drive),
        "late_future_nan_times.bin": fusion(history=4, steps=late),
        "gps_100m_outlier_gated.bin": fusion(setup=0x04 | 0x10, steps=outlier),
        "no_reset.bin": fusion(noise=16, steps=drive[:3]),
        "non_psd_and_tiny_r.bin": fusion(setup=0x55, noise=0x0f, steps=weird_r),
    }


def sampler_input(cells, w, h, pose, target=None, path=None, samples=(2, 2, 2), shape=0x11, weights=0x00, misc=0x01,
                  res=0, origin=(0, 0)):
    out = bytes([samples[0] - 1, samples[1] - 1, samples[2] - 1, shape, weights, misc, w - 1, h - 1, res,
                 origin[0] + 20, origin[1] + 20])
    out += bytes(int(c, 16) for c in cells)
    out += b"".join(p if isinstance(p, bytes) else val(p, sc) for p, sc in zip(pose, (8.0, 8.0, 4.0)))
    if target is not None:
        return out + b"\x01" + b"".join(val(c, sc) for c, sc in zip(target, (10.0, 10.0, 4.0)))
    out += b"\x00" + bytes([len(path)])
    return out + b"".join(val(c, 10.0) for q in path for c in q)


def arc_segment_sampler():
    # 0.5 m cells, origin (0, 0): a 12 x 12 map covers [0, 6) m.
    open_map = "0" * 144
    wall = "0" * 72 + "0000000bbbbb" + "0" * 60
    lethal = "b" * 144
    return {
        "open_target_ahead.bin": sampler_input(open_map, 12, 12, (1.0, 3.0, 0.0), target=(5.0, 3.0, 0.0)),
        "wall_graded_costs.bin": sampler_input(wall[:60] + "5678956789a5" + wall[72:], 12, 12, (1.0, 2.0, 0.3),
                                               target=(5.5, 5.0, 1.0), weights=0x15),
        "all_lethal_slow_down.bin": sampler_input(lethal, 12, 12, (3.0, 3.0, 1.0), target=(5.0, 5.0, 0.0),
                                                  misc=0x12),
        "path_three_points_bearing.bin": sampler_input(open_map, 12, 12, (1.0, 1.0, 0.5), path=((1.0, 1.0), (3.0, 2.0),
                                                                                               (5.0, 5.0)),
                                                       weights=0x40, misc=0x22),
        "outside_map_free.bin": sampler_input("0" * 16, 4, 4, (1.0, 1.0, 2.0), target=(9.0, -3.0, 0.0), misc=0x07),
        "nan_pose.bin": sampler_input(open_map, 12, 12, (special(0), 3.0, 0.0), target=(5.0, 3.0, 0.0)),
        "nan_path.bin": sampler_input(open_map, 12, 12, (1.0, 3.0, 0.0), path=()) + special(0) + special(0),
    }


def pc2_input(fields, height, width, point_step, data, big=False, row_slack=0, size_slack=0):
    """Bytes in the order fuzz_point_cloud2_view.cpp reads them; fields are (name index into
    x y z intensity ring t '' X, offset, datatype, count)."""
    out = bytes([1 if big else 0, height, width, point_step, row_slack + 4, size_slack + 8, len(fields)])
    for name, offset, datatype, count in fields:
        out += bytes([name, offset, datatype, count])
    return out + data


def point_cloud2_view():
    velodyne = [(0, 0, 7, 1), (1, 4, 7, 1), (2, 8, 7, 1), (3, 12, 7, 1), (4, 16, 4, 1), (5, 18, 7, 1)]
    ouster = [(0, 0, 7, 1), (1, 4, 7, 1), (2, 8, 7, 1), (3, 16, 7, 1), (5, 20, 6, 1), (4, 26, 4, 1)]
    nan = float("nan")

    def vel_points(points, big=False):
        e = ">" if big else "<"
        return b"".join(struct.pack(e + "ffffHf", x, y, z, i, 7, 0.5) for x, y, z, i in points)

    def ouster_points(points):
        return b"".join(struct.pack("<ffff" + "f" + "I" + "2xH" + "20x", x, y, z, 0, i, 2, 5) for x, y, z, i in points)

    two = [(1.5, -2.0, 0.25, 7.0), (10.0, 3.0, -1.0, 1.0)]
    mixed = [(0, 0, 3, 1), (1, 2, 8, 1), (2, 10, 2, 1), (5, 11, 1, 1)]
    return {
        "velodyne_driver_2.bin": pc2_input(velodyne, 1, 2, 22, vel_points(two)),
        "velodyne_driver_big_endian.bin": pc2_input(velodyne, 1, 2, 22, vel_points(two, True), big=True),
        "ouster_organised_2x3_nan.bin": pc2_input(ouster, 2, 3, 48,
                                                  ouster_points(two + [(nan, nan, nan, 0)] * 3 + [(0, 0, 0, 0)])),
        "organised_row_padding.bin": pc2_input(velodyne, 2, 1, 22, vel_points(two[:1]) + b"\0" * 4
                                               + vel_points(two[1:]) + b"\0" * 4, row_slack=4),
        "mixed_types.bin": pc2_input(mixed, 1, 2, 12, struct.pack(">hdBb", -100, -0.5, 200, 3) * 2, big=True),
        "empty_cloud.bin": pc2_input(velodyne, 1, 0, 22, b""),
        "bad_past_point_step.bin": pc2_input(velodyne[:5] + [(5, 19, 7, 1)], 1, 2, 22, vel_points(two)),
        "bad_short_data.bin": pc2_input(velodyne, 1, 2, 22, vel_points(two)[:-1], size_slack=-1),
        "bad_row_step.bin": pc2_input(velodyne, 1, 2, 22, vel_points(two)[:-1], row_slack=-1),
        "bad_missing_z.bin": pc2_input(velodyne[:2] + velodyne[3:], 1, 2, 22, vel_points(two)),
        "bad_overlap.bin": pc2_input(velodyne[:3] + [(3, 10, 7, 1)] + velodyne[4:], 1, 2, 22, vel_points(two)),
        "bad_unknown_datatype.bin": pc2_input(velodyne[:4] + [(4, 16, 9, 1)] + velodyne[5:], 1, 2, 22, vel_points(two)),
        "bad_count_zero.bin": pc2_input(velodyne[:3] + [(3, 12, 7, 0)] + velodyne[4:], 1, 2, 22, vel_points(two)),
        "bad_x_count_two.bin": pc2_input([(0, 0, 7, 2)] + velodyne[2:], 1, 2, 22, vel_points(two)),
        "bad_duplicate_name.bin": pc2_input(velodyne[:4] + [(3, 16, 4, 1)] + velodyne[5:], 1, 2, 22, vel_points(two)),
        "bad_width_zero_with_data.bin": pc2_input(velodyne, 1, 0, 22, b"", size_slack=5),
    }


def main():
    for target, files in (("kitti_reader", kitti()), ("pcd_reader", pcd()), ("npy_reader", npys()),
                          ("esri_ascii_reader", esri()), ("movingai", movingai()),
                          ("astar_grid", astar()), ("terrain_mapper", terrain()), ("planar_fusion", planar_fusion()),
                          ("arc_segment_sampler", arc_segment_sampler()),
                          ("point_cloud2_view", point_cloud2_view())):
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
