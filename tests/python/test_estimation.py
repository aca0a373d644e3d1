"""Part "estimation": PlanarFusion, OdometryFrame and LocalEnuFrame from Python against the C++
reference program (offroad_pyref_estimation) on the same input, bit for bit; closed-form drives
and geodesy; errors and refused arguments."""

import math

import numpy as np
import pytest

import offroad

SEED = 20260122
RESET = 5  # the input rows' code for reset() (0-4 are PlanarSensor codes)
ODO, YAW_RATE, HEADING, GPS, ATTITUDE = range(5)
STEP_COLUMNS = 130  # pyref_estimation.cpp's step_row()


def drive_params():
    return offroad.PlanarFusionParams(
        accel_noise_mps2=0.8, yaw_accel_noise_radps2=0.6, position_diffusion_m2ps=2e-4,
        yaw_diffusion_rad2ps=1e-5, gps_antenna_offset_m=[0.6, -0.2], odometry_gate_chi2=math.inf,
        yaw_rate_gate_chi2=25.0, heading_gate_chi2=10.83, gps_gate_chi2=13.82, history_size=64,
        max_future_s=5.0)


def params_argv(p):
    """PlanarFusionParams in pyref_estimation's order; repr() of a float round-trips exactly."""
    ax, ay = p.gps_antenna_offset_m
    values = [p.accel_noise_mps2, p.yaw_accel_noise_radps2, p.position_diffusion_m2ps,
              p.yaw_diffusion_rad2ps, ax, ay, p.odometry_gate_chi2, p.yaw_rate_gate_chi2,
              p.heading_gate_chi2, p.gps_gate_chi2]
    return [repr(float(v)) for v in values] + [str(p.history_size), repr(float(p.max_future_s))]


def truth(t):
    """The true drive: speed and turn rate smooth in time; pose integrated on a 1 ms grid."""
    grid = np.arange(0.0, 25.0, 0.001)
    v = 1.5 + 0.8 * np.sin(0.3 * grid)
    w = 0.1 + 0.4 * np.sin(0.5 * grid)
    yaw = np.concatenate([[0.3], 0.3 + np.cumsum(w[:-1]) * 0.001])
    x = np.concatenate([[0.0], np.cumsum(v[:-1] * np.cos(yaw[:-1])) * 0.001])
    y = np.concatenate([[0.0], np.cumsum(v[:-1] * np.sin(yaw[:-1])) * 0.001])
    i = np.clip(np.round(np.asarray(t) / 0.001).astype(int), 0, grid.size - 1)
    return x[i], y[i], yaw[i], v[i], w[i]


def sensor_messages(rng):
    """(delivery time, row) of every sensor at its rate, with noise, GPS latency and outliers."""
    messages = []
    t = np.arange(0.0, 24.0, 0.02)  # wheel odometry, 50 Hz
    _, _, _, v, w = truth(t)
    for ti, vi, wi in zip(t, v + rng.normal(0, 0.05, t.size), w + rng.normal(0, 0.02, t.size)):
        messages.append((ti, [ODO, ti, vi, wi, 0.0025, 1e-5, 1e-5, 0.0004]))
    t = np.arange(0.005, 24.0, 0.01)  # IMU yaw rate and attitude, 100 Hz
    _, _, _, _, w = truth(t)
    for ti, wi in zip(t, w + rng.normal(0, 0.01, t.size)):
        messages.append((ti, [YAW_RATE, ti, wi, 0.0, 1e-4, 0.0, 0.0, 0.0]))
        roll, pitch = 0.05 * math.sin(ti) + rng.normal(0, 0.002), rng.normal(0.02, 0.002)
        messages.append((ti, [ATTITUDE, ti, roll, pitch, 0.0, 0.0, 0.0, 0.0]))
    t = np.arange(0.01, 24.0, 0.1)  # heading, 10 Hz, any multiple of 2 pi added (wrapped inside)
    _, _, yaw, _, _ = truth(t)
    turns = 2 * np.pi * rng.integers(-2, 3, t.size)
    for ti, yi in zip(t, yaw + rng.normal(0, 0.02, t.size) + turns):
        messages.append((ti, [HEADING, ti, yi, 0.0, 4e-4, 0.0, 0.0, 0.0]))
    t = np.arange(0.015, 24.0, 0.2)  # GPS antenna, 5 Hz, delivered 0.13 s late, 5 % outliers
    x, y, yaw, _, _ = truth(t)
    east = x + 0.6 * np.cos(yaw) + 0.2 * np.sin(yaw) + rng.normal(0, 0.3, t.size)
    north = y + 0.6 * np.sin(yaw) - 0.2 * np.cos(yaw) + rng.normal(0, 0.3, t.size)
    east += np.where(rng.random(t.size) < 0.05, 8.0, 0.0)
    for ti, e, n in zip(t, east, north):
        messages.append((ti + 0.13, [GPS, ti, e, n, 0.09, 0.01, 0.01, 0.09]))
    return messages


def add_faults(rng, rows):
    """NaN values and times, wild future and past stamps, late odometry, non-PSD covariances."""
    n = len(rows)
    for i in rng.choice(n, 60, replace=False):
        rows[i, 1 if i % 3 == 0 else 2] = np.nan
    # Not on attitude: one attitude stamped 50 s ahead would win over every later sample.
    for i in rng.choice(np.flatnonzero(rows[:, 0] != ATTITUDE), 20, replace=False):
        rows[i, 1] += 50.0
    for i in rng.choice(n, 20, replace=False):
        rows[i, 1] -= 30.0 if i % 2 else 0.4
    for i in rng.choice(n - 1, 40, replace=False):
        rows[[i, i + 1]] = rows[[i + 1, i]]  # delivered out of order
    gps = np.flatnonzero(rows[:, 0] == GPS)
    rows[gps[::37], 5:7] = 1.0  # |c01| > sqrt(c00 c11): not a covariance


def drive_rows(seed):
    """The seeded random drive as pyref rows, in delivery order, with two resets and a few
    measurements before the first."""
    rng = np.random.default_rng(seed)
    messages = sorted(sensor_messages(rng), key=lambda m: m[0])
    rows = np.array([row for _, row in messages], dtype=np.float64)
    cut = int(np.searchsorted([delivered for delivered, _ in messages], 12.0))
    add_faults(rng, rows)
    early = np.array([[ODO, -0.2, 1.0, 0.0, 0.01, 0, 0, 0.01], [GPS, -0.1, 0, 0, 1, 0, 0, 1],
                      [ATTITUDE, -0.1, 0.01, 0.02, 0, 0, 0, 0]])
    x0, y0, yaw0, v0, w0 = (float(a) for a in truth(0.0))
    first = [RESET, 0.0, x0 + 0.3, y0 - 0.2, yaw0 + 0.05, v0, w0, 0.5]
    x1, y1, yaw1, v1, w1 = (float(a) for a in truth(12.0))
    second = [RESET, 12.0, x1, y1, yaw1, v1, w1, 0.1]
    return np.vstack([early, [first], rows[:cut], [second], rows[cut:]])


def apply_row(f, r):
    """The row through the call its code names: (status, nis), status -1 for a reset."""
    code, t = int(r[0]), float(r[1])
    if code == RESET:
        f.reset(t, r[2:7], r[7] * np.eye(5))
        return -1.0, math.nan
    cov = r[4:8].reshape(2, 2)
    if code == ODO:
        u = f.add_odometry(t, float(r[2]), float(r[3]), cov)
    elif code == YAW_RATE:
        u = f.add_yaw_rate(t, float(r[2]), float(r[4]))
    elif code == HEADING:
        u = f.add_heading(t, float(r[2]), float(r[4]))
    elif code == GPS:
        u = f.add_gps(t, r[2:4], cov)
    else:
        return float(int(f.add_attitude(t, float(r[2]), float(r[3])))), math.nan
    assert u.accepted() == (u.status == offroad.MeasurementStatus.kAccepted)
    return float(int(u.status)), u.nis


def step_row(f, frame, row_t, outcome):
    """What pyref_estimation's step_row() writes, from the bound calls."""
    c = f.filter_counters()
    row = [f.time(), *f.state(), *f.covariance().ravel(), *outcome, f.roll(), f.pitch(),
           f.rejected(), f.replayed(), f.history_size(), c.predictions, c.predictions_skipped]
    ahead = f.predicted(f.time() + 0.05)
    row += [ahead.t_s, *ahead.x, *ahead.P.ravel()]
    now = f.predicted(f.time())
    if math.isfinite(row_t):
        now.t_s = min(row_t, f.time())
    local = frame.update(now)
    row += [*local, *frame.world_from_local(), *f.base_pose(0.7).ravel()]
    row += [float(f.initialized()), float(frame.anchored()), *f.counts().ravel()]
    return [float(v) for v in row]


def same_bits(a, b):
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    return a.shape == b.shape and np.array_equal(a.view(np.uint64), b.view(np.uint64))


@pytest.fixture(scope="module")
def drive(tmp_path_factory, run_reference):
    """The drive's rows and the C++ reference's steps and extras."""
    print(f"seed {SEED}")
    rows = drive_rows(SEED)
    d = tmp_path_factory.mktemp("estimation")
    np.save(d / "rows.npy", rows)
    run_reference("estimation", "fusion", d / "rows.npy", d / "steps.npy", d / "extras.npy",
                  *params_argv(drive_params()))
    return rows, np.load(d / "steps.npy"), np.load(d / "extras.npy")[0]


def test_the_drive_exercises_every_status_and_replay(drive):
    rows, steps, _ = drive
    counts = steps[-1, 95:].reshape(5, 7)
    assert len(rows) > 6000 and steps.shape == (len(rows), STEP_COLUMNS)
    for status in ("kAccepted", "kRejectedGate", "kRejectedNonFinite", "kRejectedNumerical",
                   "kRejectedTooOld", "kRejectedFuture", "kRejectedNotInitialized"):
        assert counts[:, int(getattr(offroad.MeasurementStatus, status))].sum() > 0, status
    assert steps[-1, 36] > 0  # replayed


def test_every_call_of_a_replayed_drive_equals_cpp_bit_for_bit(drive):
    rows, steps, extras = drive
    f = offroad.PlanarFusion(drive_params())
    frame = offroad.OdometryFrame()
    py_steps = np.array([step_row(f, frame, float(r[1]), apply_row(f, r)) for r in rows])
    for i in range(len(rows)):  # the first differing step, if any, is the one reported
        assert same_bits(py_steps[i], steps[i]), f"step {i}, row {rows[i]}"
    mount = offroad.PlanarFusion.pose3(0.4, -0.1, 1.2, 0.01, -0.02, 0.03)
    compass = [offroad.PlanarFusion.yaw_from_compass_heading(h) for h in (0.3, -2.0, 3.5, 7.0)]
    history = [f.history_time(i) for i in range(f.history_size())]
    mine = [*f.sensor_pose(mount, 0.3).ravel(), *mount.ravel(), *compass,
            *f.filter_counters().updates, f.history_size(), *history]
    assert same_bits(np.array(mine, dtype=np.float64), extras)
    counts = f.counts()
    for s in offroad.PlanarSensor.__members__.values():
        for k in offroad.MeasurementStatus.__members__.values():
            assert f.count(s, k) == counts[int(s), int(k)]
    assert f.rejected() == counts[:, 1:].sum() and f.filter_counters().rejected() >= 0


def test_add_batch_equals_cpp_step_by_step(drive):
    rows, steps, _ = drive
    f = offroad.PlanarFusion(drive_params())
    resets = [i for i in range(len(rows)) if rows[i, 0] == RESET] + [len(rows)]
    status, nis, states, covs = f.add_batch(np.ascontiguousarray(rows[:resets[0]]))
    assert states is None and covs is None
    assert np.array_equal(status, steps[:resets[0], 31])
    for begin, end in zip(resets[:-1], resets[1:]):
        apply_row(f, rows[begin])
        status, nis, states, covs = f.add_batch(np.ascontiguousarray(rows[begin + 1:end]), True)
        assert status.dtype == np.uint8 and np.array_equal(status, steps[begin + 1:end, 31])
        assert same_bits(nis, steps[begin + 1:end, 32])
        assert same_bits(states, steps[begin + 1:end, 1:6])
        assert same_bits(covs, steps[begin + 1:end, 6:31].reshape(-1, 5, 5))
    assert np.array_equal(f.counts(), steps[-1, 95:].reshape(5, 7))
    assert f.replayed() == steps[-1, 36]


def test_local_enu_frame_equals_cpp_bit_for_bit(tmp_path, run_reference):
    print(f"seed {SEED}")
    rng = np.random.default_rng(SEED)
    lat0, lon0, h0 = 30.6183, -96.3365, 95.0  # College Station, where RELLIS-3D was driven
    points = np.column_stack([lat0 + rng.uniform(-0.01, 0.01, 200),
                              lon0 + rng.uniform(-0.01, 0.01, 200),
                              h0 + rng.uniform(-20, 20, 200)])
    np.save(tmp_path / "llh.npy", points)
    run_reference("estimation", "enu", tmp_path / "llh.npy", tmp_path / "out.npy",
                  tmp_path / "frame.npy", repr(lat0), repr(lon0), repr(h0))
    ref, ref_frame = np.load(tmp_path / "out.npy"), np.load(tmp_path / "frame.npy")[0]
    enu = offroad.LocalEnuFrame(lat0, lon0, h0)
    ecef = offroad.LocalEnuFrame.geodetic_to_ecef
    mine = np.array([[*enu.to_enu(*p), *ecef(*p)] for p in points])
    assert same_bits(mine, ref)
    assert same_bits(enu.to_enu_array(points), ref[:, :3])
    assert same_bits(np.concatenate([enu.origin_ecef(), enu.ecef_to_enu().ravel()]), ref_frame)


def perfect_odometry(v, w, yaw0, steps, dt=0.02):
    """PlanarFusion fed exact (v, w) from a state already at (v, w): the innovation is exactly 0,
    so the estimate is the model's midpoint integration alone."""
    f = offroad.PlanarFusion()
    f.reset(0.0, [0.0, 0.0, yaw0, v, w], np.eye(5) * 1e-6)
    poses = []
    for k in range(1, steps + 1):
        assert f.add_odometry(k * dt, v, w, np.eye(2) * 1e-4).accepted()
        poses.append(tuple(f.pose()))
    return np.array(poses), dt * np.arange(1, steps + 1)


def test_straight_line_from_perfect_odometry_is_exact():
    # Midpoint integration of a straight line is exact: only rounding remains, ~1e-15 per step
    # over 1000 steps of 3 cm on a 30 m line, far below 1e-9 m.
    poses, t = perfect_odometry(1.5, 0.0, 0.3, 1000)
    assert np.allclose(poses[:, 0], 1.5 * t * math.cos(0.3), rtol=0, atol=1e-9)
    assert np.allclose(poses[:, 1], 1.5 * t * math.sin(0.3), rtol=0, atol=1e-9)
    assert np.all(poses[:, 2] == 0.3)


def wrapped(a):
    return (np.asarray(a) + np.pi) % (2 * np.pi) - np.pi


def test_arc_from_perfect_odometry_follows_the_circle():
    v, w, dt, n = 2.0, 0.5, 0.02, 1000  # 20 s: 10 rad, more than a full turn (yaw wraps)
    poses, t = perfect_odometry(v, w, 0.0, n, dt)
    yaw = w * t
    assert np.allclose(wrapped(poses[:, 2] - yaw), 0.0, rtol=0, atol=1e-11)
    # Each step is a chord of length v dt at the mid-step heading, so the vertices lie exactly on
    # the circle tangent at the start with radius R' = v dt / (2 sin(w dt / 2)); only rounding
    # (~1e-12 m over 1000 steps) separates the estimate from it.
    r_chord = v * dt / (2 * math.sin(w * dt / 2))
    chord_circle = np.column_stack([r_chord * np.sin(yaw), r_chord * (1 - np.cos(yaw))])
    assert np.abs(poses[:, :2] - chord_circle).max() < 1e-9
    # The true arc has radius R = v / w, the same tangent at the start: the two circles are at most
    # 2 (R' - R) = 2 R (1 / sinc(w dt / 2) - 1) ~ R (w dt)^2 / 12 = 3.3e-5 m apart.
    r = v / w
    arc = np.column_stack([r * np.sin(yaw), r * (1 - np.cos(yaw))])
    bound = 2 * (r_chord - r) + 1e-9
    error = np.abs(poses[:, :2] - arc).max()
    assert bound < 4e-5 and error <= bound and error > 0.5 * bound


def test_local_enu_frame_against_closed_forms():
    a, f = offroad.LocalEnuFrame.kSemiMajorAxis_m, offroad.LocalEnuFrame.kFlattening
    e2 = offroad.LocalEnuFrame.kEccentricitySquared
    assert np.array_equal(offroad.LocalEnuFrame.geodetic_to_ecef(0.0, 0.0, 0.0), [a, 0.0, 0.0])
    # The pole is at the semi-minor axis b = a (1 - f); rounding of ~6.4e6 m is ~1e-9 m.
    assert np.allclose(offroad.LocalEnuFrame.geodetic_to_ecef(90.0, 0.0, 0.0), [0, 0, a * (1 - f)],
                       rtol=0, atol=1e-8)
    lat0, lon0, h0 = 30.6183, -96.3365, 95.0
    enu = offroad.LocalEnuFrame(lat0, lon0, h0)
    assert np.allclose(enu.to_enu(lat0, lon0, h0), 0.0, rtol=0, atol=1e-8)
    assert np.allclose(enu.to_enu(lat0, lon0, h0 + 100.0), [0, 0, 100], rtol=0, atol=1e-8)
    # 0.001 deg north (111 m) at height h0: the arc (M(mid latitude) + h0) dlat, M the meridian
    # radius of curvature, equals the chord to 2nd order; the 3rd-order terms and the chord's tilt
    # from local north are ~4e-9 m.
    dlat = math.radians(lat0 + 0.001) - math.radians(lat0)
    s = math.sin(math.radians(lat0) + dlat / 2)
    meridian_radius = a * (1 - e2) / (1 - e2 * s * s) ** 1.5
    east, north, _ = enu.to_enu(lat0 + 0.001, lon0, h0)
    assert abs(east) < 1e-8 and abs(north - (meridian_radius + h0) * dlat) < 1e-7


def test_odometry_frame_absorbs_a_world_jump():
    frame = offroad.OdometryFrame()
    assert not frame.anchored()
    first = frame.update(offroad.PlanarEstimate(0.0, [5.0, 1.0, 0.0, 1.0, 0.0]))
    assert tuple(first) == (5.0, 1.0, 0.0) and frame.anchored()
    # One second at 1 m/s along +x, while the world estimate jumps 0.4 m north (a GPS fix):
    local = frame.update(offroad.PlanarEstimate(1.0, [6.0, 1.4, 0.0, 1.0, 0.0]))
    assert tuple(local) == (6.0, 1.0, 0.0) and frame.time() == 1.0
    assert tuple(frame.world_from_local()) == pytest.approx((0.0, 0.4, 0.0), abs=1e-15)
    assert np.allclose(frame.to_world([6.0, 1.0]), [6.0, 1.4])
    assert np.allclose(frame.to_local([6.0, 1.4]), [6.0, 1.0])
    assert tuple(frame.local()) == (6.0, 1.0, 0.0)
    frame.reset()
    assert not frame.anchored()


def test_bad_inputs_are_rejected_and_counted_from_python():
    S, M = offroad.PlanarSensor, offroad.MeasurementStatus
    f = offroad.PlanarFusion()
    assert f.add_yaw_rate(0.0, 0.1, 1e-4).status == M.kRejectedNotInitialized
    assert not f.initialized()
    f.reset(10.0, np.zeros(5), np.eye(5))
    assert f.initialized() and f.time() == 10.0 and f.history_size() == 1
    assert f.add_odometry(10.1, math.nan, 0.0, np.eye(2)).status == M.kRejectedNonFinite
    assert f.add_gps(math.nan, [0.0, 0.0], np.eye(2)).status == M.kRejectedNonFinite
    assert f.add_heading(16.0, 0.0, 1e-2).status == M.kRejectedFuture
    assert f.add_odometry(10.2, 1.0, 0.0, np.eye(2)).accepted()
    assert f.add_odometry(9.0, 1.0, 0.0, np.eye(2)).status == M.kRejectedTooOld  # time backwards
    assert f.add_odometry(10.2, 1.0, 0.0, np.eye(2)).accepted()  # same time: no prediction
    assert f.add_attitude(10.3, 0.01, 0.02) == M.kAccepted
    assert f.add_attitude(10.25, 0.5, 0.5) == M.kRejectedTooOld
    assert (f.roll(), f.pitch()) == (0.01, 0.02)
    expected = {(S.kOdometry, M.kRejectedNonFinite): 1, (S.kGps, M.kRejectedNonFinite): 1,
                (S.kOdometry, M.kRejectedTooOld): 1, (S.kHeading, M.kRejectedFuture): 1,
                (S.kYawRate, M.kRejectedNotInitialized): 1, (S.kAttitude, M.kRejectedTooOld): 1,
                (S.kOdometry, M.kAccepted): 2, (S.kAttitude, M.kAccepted): 1}
    counts = np.zeros((5, 7), np.uint64)
    for (sensor, status), n in expected.items():
        assert f.count(sensor, status) == n
        counts[int(sensor), int(status)] = n
    assert np.array_equal(f.counts(), counts) and f.rejected() == 6
    c = f.filter_counters()
    assert (c.predictions, c.predictions_skipped, c.count(M.kAccepted)) == (1, 1, 2)
    assert f.history_time(0) == 10.0 and f.history_time(2) == 10.2
    with pytest.raises(IndexError, match="history index 3"):
        f.history_time(3)


BAD_FIELDS = [("accel_noise_mps2", -1.0), ("yaw_accel_noise_radps2", math.nan),
              ("position_diffusion_m2ps", -1e-3), ("yaw_diffusion_rad2ps", math.inf),
              ("gps_antenna_offset_m", [math.nan, 0.0]), ("odometry_gate_chi2", 0.0),
              ("yaw_rate_gate_chi2", -1.0), ("heading_gate_chi2", math.nan), ("gps_gate_chi2", 0.0),
              ("history_size", 1), ("history_size", 70000), ("max_future_s", 0.0),
              ("max_future_s", math.inf)]


@pytest.mark.parametrize("field,value", BAD_FIELDS)
def test_bad_params_raise_invalid_parameter_naming_the_field(field, value):
    p = offroad.PlanarFusionParams(**{field: value})
    for call in (p.validate, lambda: offroad.PlanarFusion(p)):
        with pytest.raises(offroad.InvalidParameter, match=field) as e:
            call()
        assert e.value.parameter == field and isinstance(e.value, ValueError)


def test_params_hold_every_field_and_copy():
    p = drive_params()
    assert p.history_size == 64 and p.gps_antenna_offset_m.tolist() == [0.6, -0.2]
    assert offroad.PlanarFusion(p).params().gps_gate_chi2 == 13.82
    assert "max_future_s=5.0" in repr(p) and "gps_antenna_offset_m" in repr(p)
    with pytest.raises(TypeError, match="no field 'gps_gate'"):
        offroad.PlanarFusionParams(gps_gate=1.0)
    with pytest.raises(ValueError, match=r"gps_antenna_offset_m: expected shape \(2,\)"):
        p.gps_antenna_offset_m = [1.0, 2.0, 3.0]


def test_wrong_shapes_and_dtypes_are_refused_naming_the_argument():
    f = offroad.PlanarFusion()
    f.reset(0.0, np.zeros(5), np.eye(5))
    enu = offroad.LocalEnuFrame(0.0, 0.0, 0.0)
    eye3, zeros = np.eye(3), np.zeros
    cases = [
        (ValueError, r"covariance: expected shape \(2, 2\), got \(3, 3\)",
         lambda: f.add_odometry(1, 1, 0, eye3)),
        (TypeError, "covariance: expected a real numeric",
         lambda: f.add_odometry(1, 1, 0, [["a", "b"], ["c", "d"]])),
        (ValueError, r"east_north_m: expected shape \(2,\)",
         lambda: f.add_gps(1, [1.0, 2.0, 3.0], np.eye(2))),
        (TypeError, "east_north_m", lambda: f.add_gps(1, np.array([1 + 1j, 2]), np.eye(2))),
        (ValueError, r"x: expected shape \(5,\)", lambda: f.reset(0.0, zeros(4), np.eye(5))),
        (ValueError, r"P: expected shape \(5, 5\)", lambda: f.reset(0.0, zeros(5), zeros(5))),
        (offroad.InvalidParameter, "'P': must be finite",
         lambda: f.reset(0.0, zeros(5), np.eye(5) * np.nan)),
        (offroad.InvalidParameter, "'t_s': must be finite",
         lambda: f.reset(math.inf, zeros(5), np.eye(5))),
        (TypeError, "rows: expected dtype float64", lambda: f.add_batch(zeros((2, 8), np.float32))),
        (ValueError, r"rows: expected shape \(M, 8\)", lambda: f.add_batch(zeros((2, 7)))),
        (ValueError, "rows: must be C-contiguous",
         lambda: f.add_batch(np.asfortranarray(zeros((2, 8))))),
        (ValueError, "row 1 is 7.0, not a PlanarSensor",
         lambda: f.add_batch(np.array([[0.0] * 8, [7.0] * 8]))),
        (ValueError, "base_T_sensor: expected a 4 x 4", lambda: f.sensor_pose(eye3)),
        (ValueError, r"xy: expected shape \(2,\)", lambda: offroad.OdometryFrame().to_local([1.0])),
        (ValueError, r"x: expected shape \(5,\)", lambda: offroad.PlanarEstimate(0.0, [1.0, 2.0])),
        (TypeError, "lat_lon_height: expected dtype float64",
         lambda: enu.to_enu_array(zeros((3, 3), np.float32))),
        (ValueError, r"lat_lon_height: expected shape \(M, 3\)",
         lambda: enu.to_enu_array(zeros((3, 2)))),
        (offroad.InvalidParameter, "lat0_deg", lambda: offroad.LocalEnuFrame(91.0, 0.0, 0.0)),
    ]
    for kind, message, call in cases:
        with pytest.raises(kind, match=message):
            call()
    assert f.counts().sum() == 0 and f.time() == 0.0  # nothing refused reached the filter
