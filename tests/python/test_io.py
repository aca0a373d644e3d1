"""Part "io": the point readers from Python against the C++ readers on the same files
(offroad_pyref_io, bit for bit), and against the files' bytes decoded by numpy."""

import gc
import os
import pathlib
import struct

import numpy as np
import pytest

import offroad

KITTI_SEQUENCE = "sequences/kitti00_000000-000015"
RELLIS_SCANS = ["lidar/rellis3d_vlp32c_000104.bin", "lidar/rellis3d_os1_000104.bin"]


def cpp_read(run_reference, kind, path, tmp_path):
    """The C++ reader's result on `path`: ('ok', points, (records, zeros, non-finite), dropped)
    or ('error', file, line, message)."""
    out = tmp_path / f"cpp_{pathlib.Path(path).name}.npy"
    lines = run_reference("io", kind, path, out).splitlines()
    if lines[0].startswith("error\t"):
        _, file, line, message = lines[0].split("\t", 3)
        return "error", file, int(line), message
    counts = tuple(int(item.split("=")[1]) for item in lines[0].split())
    dropped = [int(v) for v in lines[1].split()[1:]]
    return "ok", np.load(out), counts, dropped


def assert_same_as_cpp(read, cpp):
    points, stats = read
    assert cpp[0] == "ok"
    assert points.dtype == np.float32 and points.shape == cpp[1].shape
    assert np.array_equal(points.view(np.uint32), cpp[1].view(np.uint32)), "points differ in bits"
    assert (stats.records, stats.zero_points_dropped, stats.non_finite_points) == cpp[2]
    assert stats.dropped_records.tolist() == cpp[3]


def expected_points(xyzi):
    """What every reader returns for records xyzi (N, 4): all-zero x, y, z dropped, NaN kept."""
    zero = (xyzi[:, :3] == 0).all(axis=1)
    return xyzi[~zero], np.flatnonzero(zero)


@pytest.mark.parametrize("name", RELLIS_SCANS)
def test_kitti_reader_on_the_rellis_scans_equals_cpp_and_the_file_bytes(
        data_dir, run_reference, tmp_path, name):
    path = data_dir / name
    read = offroad.read_kitti_scan(path)
    assert_same_as_cpp(read, cpp_read(run_reference, "kitti", path, tmp_path))
    kept, dropped = expected_points(np.fromfile(path, "<f4").reshape(-1, 4))
    assert np.array_equal(read.cloud, kept) and np.array_equal(read.stats.dropped_records, dropped)
    assert read.stats.records == kept.shape[0] + dropped.size


def pcd_header_and_body(path):
    data = path.read_bytes()
    end = data.index(b"DATA binary\n") + len(b"DATA binary\n")
    return data[:end].decode(), data[end:]


def test_pcd_reader_on_kitti_00_scan_0_equals_cpp_and_the_file_bytes(
        data_dir, run_reference, tmp_path):
    path = data_dir / KITTI_SEQUENCE / "velodyne" / "000000.pcd"
    read = offroad.read_pcd(str(path))
    assert_same_as_cpp(read, cpp_read(run_reference, "pcd", path, tmp_path))
    header, body = pcd_header_and_body(path)
    assert "FIELDS x y z intensity normal_x normal_y normal_z curvature" in header
    records = np.frombuffer(body, "<f4", count=124668 * 8).reshape(-1, 8)[:, :4]
    kept, _ = expected_points(records)
    assert read.cloud.shape == (124668, 4) and np.array_equal(read.cloud, kept)


# --- PCD files in each DATA encoding, written here ------------------------------------------

# Fields in an order the reader must see through (by name), with fields it must skip.
FIELDS = [("t", "F", 8), ("intensity", "F", 4), ("x", "F", 4), ("ring", "U", 2), ("y", "F", 4),
          ("z", "F", 4)]


def lzf_compress(data):
    """A greedy LZF encoder (liblzf's format: literal runs of 1..32 bytes and back references of
    3..264 bytes up to 8192 back), enough to exercise both instruction kinds."""
    out, literal, last, i = bytearray(), bytearray(), {}, 0

    def flush():
        for k in range(0, len(literal), 32):
            run = literal[k:k + 32]
            out.append(len(run) - 1)
            out.extend(run)
        literal.clear()

    while i < len(data):
        key = data[i:i + 3]
        ref = last.get(key, -1) if len(key) == 3 else -1
        last[key] = i
        if ref >= 0 and i - ref <= 8192:
            n = 3
            while n < 264 and i + n < len(data) and data[ref + n] == data[i + n]:
                n += 1
            flush()
            off, code = i - ref - 1, n - 2
            if code < 7:
                out.extend((code << 5 | off >> 8, off & 0xFF))
            else:
                out.extend((7 << 5 | off >> 8, code - 7, off & 0xFF))
            i += n
        else:
            literal.append(data[i])
            i += 1
    flush()
    return bytes(out)


def pcd_records(xyzi, fields):
    kinds = {"F": "<f", "U": "<u"}
    dtype = np.dtype([(name, kinds[kind] + str(size)) for name, kind, size in fields])
    records = np.zeros(len(xyzi), dtype)
    for axis, name in enumerate(["x", "y", "z", "intensity"]):
        records[name] = xyzi[:, axis]
    records["t"] = np.arange(len(xyzi)) * 1e-6
    records["ring"] = np.arange(len(xyzi)) % 32
    return records


def write_pcd(path, xyzi, encoding, fields=FIELDS):
    """A PCD v0.7 file of the points in `encoding` (ascii, binary or binary_compressed)."""
    records = pcd_records(xyzi, fields)
    header = (
        "# .PCD v0.7 - written by test_io.py\nVERSION 0.7\n"
        f"FIELDS {' '.join(f[0] for f in fields)}\nSIZE {' '.join(str(f[2]) for f in fields)}\n"
        f"TYPE {' '.join(f[1] for f in fields)}\nCOUNT {' '.join('1' for _ in fields)}\n"
        f"WIDTH {len(records)}\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS {len(records)}\n"
        f"DATA {encoding}\n"
    )
    if encoding == "ascii":
        # repr of a float32 widened to double is exact, and reads back to the same float32.
        rows = (" ".join(repr(r[name].item()) for name, _, _ in fields) for r in records)
        body = ("\n".join(rows) + "\n").encode()
    elif encoding == "binary":
        body = records.tobytes()
    else:
        soa = b"".join(records[name].tobytes() for name, _, _ in fields)
        compressed = lzf_compress(soa)
        body = struct.pack("<II", len(compressed), len(soa)) + compressed
    path.write_bytes(header.encode() + body)
    return path


@pytest.fixture(scope="module")
def vlp32c_points(data_dir):
    """The RELLIS-3D VLP-32C scan with no-return (0, 0, 0) and NaN records mixed in."""
    xyzi = np.fromfile(data_dir / RELLIS_SCANS[0], "<f4").reshape(-1, 4).copy()
    xyzi[5:9, :3] = 0.0
    xyzi[100, 1] = np.nan
    xyzi[200, 2] = np.inf
    return xyzi


@pytest.mark.parametrize("encoding", ["ascii", "binary", "binary_compressed"])
def test_pcd_reader_in_every_encoding_equals_cpp_and_the_points_written(
        vlp32c_points, run_reference, tmp_path, encoding):
    path = write_pcd(tmp_path / f"scan_{encoding}.pcd", vlp32c_points, encoding)
    read = offroad.read_pcd(path)
    assert_same_as_cpp(read, cpp_read(run_reference, "pcd", path, tmp_path))
    kept, dropped = expected_points(vlp32c_points)
    assert np.array_equal(read.cloud, kept, equal_nan=True)
    assert read.stats.dropped_records.tolist() == dropped.tolist() == [5, 6, 7, 8]
    assert read.stats.non_finite_points == 2


def test_pcd_reader_with_float64_xyz_and_integer_intensity_equals_cpp(
        vlp32c_points, run_reference, tmp_path):
    fields = [("z", "F", 8), ("ring", "U", 2), ("x", "F", 8), ("intensity", "U", 1),
              ("y", "F", 8), ("t", "F", 8)]
    for encoding in ["binary", "binary_compressed"]:
        path = write_pcd(tmp_path / f"f64_{encoding}.pcd", vlp32c_points[:5000], encoding, fields)
        assert_same_as_cpp(offroad.read_pcd(path), cpp_read(run_reference, "pcd", path, tmp_path))


def test_lzf_encoder_emits_back_references(vlp32c_points):
    soa = pcd_records(vlp32c_points[:2000], FIELDS)["ring"].tobytes()
    encoded = lzf_compress(soa)
    assert len(encoded) < len(soa) // 4  # the ring field repeats: back references carry it


def test_parse_from_memory_equals_read_from_file(vlp32c_points, tmp_path):
    for encoding in ["ascii", "binary_compressed"]:
        path = write_pcd(tmp_path / f"mem_{encoding}.pcd", vlp32c_points[:3000], encoding)
        from_file = offroad.read_pcd(path)
        for data in [path.read_bytes(), bytearray(path.read_bytes()), np.fromfile(path, np.uint8)]:
            points, stats = offroad.parse_pcd(data, "mem.pcd")
            assert np.array_equal(points, from_file.cloud, equal_nan=True)
            assert stats.records == from_file.stats.records
    raw = vlp32c_points[:100].astype("<f4").tobytes()
    expected = expected_points(vlp32c_points[:100])[0]
    assert np.array_equal(offroad.parse_kitti_scan(raw).cloud, expected, equal_nan=True)


def test_points_array_owns_the_reader_buffer(data_dir):
    read = offroad.read_kitti_scan(data_dir / RELLIS_SCANS[0])
    points = read.cloud
    assert points.flags.c_contiguous and points.flags.writeable and not points.flags.owndata
    assert type(points.base).__name__ == "PyCapsule"  # the reader's buffer, not a copy
    assert read.stats.dropped_records.flags.writeable is False
    expected = np.fromfile(data_dir / RELLIS_SCANS[0], "<f4").reshape(-1, 4)
    del read
    gc.collect()
    assert np.array_equal(points, expected)
    points[0, 0] = 7.0  # the caller's own array
    assert points[0, 0] == 7.0


def test_empty_pcd_gives_an_empty_cloud(tmp_path, run_reference):
    path = write_pcd(tmp_path / "empty.pcd", np.zeros((0, 4), np.float32), "binary")
    points, stats = offroad.read_pcd(path)
    assert points.shape == (0, 4) and points.dtype == np.float32 and stats.records == 0
    assert cpp_read(run_reference, "pcd", path, tmp_path)[2] == (0, 0, 0)


# --- malformed files: offroad.ParseError naming the file and the position -----------------------

GOOD_HEADER = ("VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 2\nHEIGHT 1\n"
               "POINTS 2\n")
MALFORMED = {
    "truncated.bin": (b"\0" * 16 + b"\1" * 5, "record 2 at byte offset 16"),
    "empty.bin": (b"", "empty file"),
    "empty.pcd": (b"", "empty"),
    "bad_keyword.pcd": ((GOOD_HEADER.replace("HEIGHT 1", "HEIGTH 1")
                         + "DATA ascii\n1 2 3\n4 5 6\n").encode(), ":7:"),
    "bad_number.pcd": ((GOOD_HEADER + "DATA ascii\n1 2 3\n4 5x 6\n").encode(), ":11:"),
    "truncated_binary.pcd": ((GOOD_HEADER + "DATA binary\n").encode() + b"\0" * 20, "byte offset"),
    "cut_lzf.pcd": ((GOOD_HEADER + "DATA binary_compressed\n").encode() + struct.pack("<II", 3, 24)
                    + b"\x1f\1\2", "binary_compressed"),
}


@pytest.mark.parametrize("name", sorted(MALFORMED))
def test_malformed_file_raises_parse_error_naming_file_and_position(tmp_path, run_reference, name):
    content, fragment = MALFORMED[name]
    path = tmp_path / name
    path.write_bytes(content)
    reader = offroad.read_kitti_scan if name.endswith(".bin") else offroad.read_pcd
    with pytest.raises(offroad.ParseError) as raised:
        reader(path)
    cpp = cpp_read(run_reference, "kitti" if name.endswith(".bin") else "pcd", path, tmp_path)
    assert cpp[0] == "error"
    error = raised.value
    assert (error.file, error.line, str(error)) == (str(path), cpp[2], cpp[3])
    assert str(path) in str(error) and fragment in str(error)
    assert isinstance(error, ValueError) and isinstance(error, offroad.Error)


def test_missing_file_raises_parse_error_naming_it(tmp_path, run_reference):
    path = tmp_path / "no_such_scan.bin"
    with pytest.raises(offroad.ParseError) as raised:
        offroad.read_kitti_scan(os.fspath(path))
    assert raised.value.file == str(path) and str(path) in str(raised.value)
    assert str(raised.value) == cpp_read(run_reference, "kitti", path, tmp_path)[3]


def test_parse_of_a_non_buffer_is_a_type_error():
    with pytest.raises(TypeError):
        offroad.parse_pcd("VERSION 0.7")
