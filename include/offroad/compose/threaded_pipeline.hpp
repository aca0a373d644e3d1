#pragma once
/// \file
/// `ThreadedPipeline<Mapper, N>`: the same loop as Pipeline with the mapping half on a thread of
/// its own. The pipeline's mapping thread runs the mapper update, the invalidation check and A* on
/// each new scan and publishes a snapshot (a copy of the cost map with its geometry, the path, a
/// sequence number); the caller's thread runs the sampler, the tracker and the EKF in step(t) on
/// the newest snapshot. Snapshots and scans are handed over through triple buffers
/// (triple_buffer.hpp): no lock is held during any computation and neither thread waits for the
/// other (the mutex below only guards a few request fields and the sleep of the mapping thread).
///
/// ```
///  caller's thread (sensors, control timer)          mapping thread (owned by the pipeline)
///  ─────────────────────────────────────────          ──────────────────────────────────────
///  fusion().add_*(...)  (EKF, caller's thread only)
///  add_scan(t, pts) ─ pose = local(EKF(t)), copy ─► [scan triple buffer] ─► mapper.update(pose)
///                                                                          invalidated? -> A*
///                                                                          A* due (5 Hz)? -> A*
///  step(t) ◄─ newest snapshot ◄── [snapshot triple buffer] ◄─ copy cost map + path, sequence++
///   sampler (30 Hz) + iLQR on the snapshot's map and path, pose = local(EKF(t))
/// ```
///
/// Threading contract: every public member function is called from ONE thread (the caller's; the
/// same one that feeds fusion()). The EKF therefore lives on that thread only: add_scan() computes
/// the scan's pose there (in the map's frame, PipelineMapFrame) and passes it with the points and
/// world_from_local, so the mapping thread never reads the EKF. A* starts from that scan pose
/// towards the goal moved into the map's frame with that scan's world_from_local. Everything
/// (three scan slots, three snapshots, the thread) is allocated at construction; a cycle allocates
/// nothing after warm-up on either thread (a scan larger than any before, or a longer path than
/// any before, grows its slot once). The destructor stops and joins the thread.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <limits>
#include <mutex>
#include <optional>
#include <thread>
#include <utility>
#include <vector>

#include "offroad/compose/pipeline.hpp"
#include "offroad/compose/pipeline_core.hpp"
#include "offroad/compose/pipeline_params.hpp"
#include "offroad/compose/triple_buffer.hpp"
#include "offroad/core/assert.hpp"
#include "offroad/core/error.hpp"
#include "offroad/core/grid_geometry.hpp"
#include "offroad/core/grid_view.hpp"
#include "offroad/core/point_access.hpp"
#include "offroad/core/pose2.hpp"
#include "offroad/estimation/planar_fusion.hpp"
#include "offroad/planning/astar_grid.hpp"
#include "offroad/planning/pure_pursuit.hpp"

namespace offroad {

/// One published state of the mapping thread. Immutable for the caller once taken.
struct PipelineSnapshot {
  /// 1, 2, 3, ... in publication order (0: nothing published yet).
  std::uint64_t sequence = 0;
  /// Scans mapped into `costs` since construction (the mapper's update count).
  std::uint64_t map_sequence = 0;
  /// map_sequence of the map A* last ran on for `path` (== map_sequence when `planned`).
  std::uint64_t path_map_sequence = 0;
  bool has_map = false;
  bool mapped = false;           ///< this snapshot's map holds a scan the previous snapshot did not
  bool planned = false;          ///< A* ran on this snapshot's map
  double scan_time_s = 0.0;      ///< time of the newest scan in the map
  Pose2d scan_pose;              ///< pose the newest scan was placed with (and A* started from), map frame
  Pose2d scan_world_from_local;  ///< world_from_local at that scan (PipelineMapFrame)
  /// Copy of the mapper's cost_view() after the newest scan.
  GridGeometry geometry;
  GridArray<float> costs;
  /// The plan the control side follows (as Pipeline::path()), the first plan for the goal, and
  /// the newest search (taken or not).
  PipelinePath path;
  std::vector<Eigen::Vector2d> first_path;
  PipelineSearchStats last_search;
  /// set_goal() / clear() generation this snapshot was made for.
  std::uint64_t goal_version = 0;
  std::uint64_t clear_version = 0;
  /// The mapping side's counters (scans_mapped, plans, ...) and stage times (map_ms, plan_ms).
  PipelineCounters counters;
  PipelineStageTimes times;

  CostView cost_view() const { return CostView(costs.data(), costs.cols(), geometry); }
};

/// When step() switches to a newer snapshot.
enum class SnapshotPolicy : std::uint8_t {
  kLatest,  ///< every step() takes the newest published snapshot (on the robot)
  kOnWait,  ///< only wait_for_mapping() does: the caller decides which map each step sees, which
            ///< makes a simulated run reproducible however the two threads are scheduled
};

/// What the hand-over did (caller's thread).
struct ThreadedPipelineStats {
  std::uint64_t scans_submitted = 0;
  std::uint64_t scans_dropped = 0;  ///< replaced by a newer scan before the mapping thread took them
  std::uint64_t snapshots_taken = 0;
  std::uint64_t snapshots_skipped = 0;  ///< published, but a newer one was taken first
};

/// The composed pipeline with mapping + A* on a thread of its own (see the file comment). Same
/// Mapper requirements, the same calls and the same read-back as Pipeline (PipelineCore), plus
/// wait_for_mapping(), snapshot() and stats().
template <typename Mapper, int N = 90>
class ThreadedPipeline : public PipelineCore<Mapper, N> {
  using Core = PipelineCore<Mapper, N>;

 public:
  /// Points per scan slot reserved at construction (a VLP-32C revolution is ~57,600; an
  /// OS1-128's 131,072). A larger scan grows its slot once.
  static constexpr std::size_t kReservedScanPoints = std::size_t{1} << 17;

  explicit ThreadedPipeline(const PipelineParams& params = PipelineParams(), Mapper mapper = Mapper())
      : ThreadedPipeline(params, std::in_place, std::move(mapper)) {}

  /// Builds the mapper in place from `mapper_args` (for mappers that are not movable).
  template <typename... MapperArgs>
  ThreadedPipeline(const PipelineParams& params, std::in_place_t, MapperArgs&&... mapper_args)
      : Core(params, std::in_place, std::forward<MapperArgs>(mapper_args)...),
        scans_(&ThreadedPipeline::scan_slot),
        snapshots_([this] { return empty_snapshot(this->params_, this->mapper_); }) {
    show_snapshot_plans();
    worker_ = std::thread([this] { run(); });
  }

  ThreadedPipeline(const ThreadedPipeline&) = delete;
  ThreadedPipeline& operator=(const ThreadedPipeline&) = delete;

  /// Stops the mapping thread (after the scan it is working on, if any) and joins it.
  ~ThreadedPipeline() {
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    work_cv_.notify_one();
    if (worker_.joinable()) worker_.join();
  }

  /// The mapping thread's mapper: touch it only while the thread is idle, i.e. after
  /// wait_for_mapping() and before the next add_scan(), set_goal() or clear().
  Mapper& mapper() {
    OFFROAD_ASSERT(mapping_idle(), "mapper() while the mapping thread works");
    return this->mapper_;
  }
  const Mapper& mapper() const {
    OFFROAD_ASSERT(mapping_idle(), "mapper() while the mapping thread works");
    return this->mapper_;
  }

  /// When step() takes a newer snapshot (default kLatest).
  void set_snapshot_policy(SnapshotPolicy policy) { policy_ = policy; }
  SnapshotPolicy snapshot_policy() const { return policy_; }

  /// Sets the goal (world x, y; may lie far outside the map) and asks the mapping thread for a
  /// plan on its current map. Until a snapshot planned for this goal arrives, step() returns
  /// kWaitingForMap with a zero command.
  void set_goal(const Eigen::Vector2d& goal_xy) {
    this->store_goal(goal_xy);
    ++goal_version_;
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      request_.goal = goal_xy;
      request_.goal_version = goal_version_;
      ++submitted_;
    }
    work_cv_.notify_one();
  }

  /// One scan (points in the sensor frame at time t_s): placed with the EKF's pose at t_s, as in
  /// Pipeline::add_scan(), then copied and handed to the mapping thread; returns at once. A scan
  /// the mapping thread has not taken yet when the next one arrives is replaced by it
  /// (stats().scans_dropped). Returns false when the scan was skipped (too soon after the previous
  /// one, or the filter is not initialised). Rethrows an exception of the mapping thread.
  template <typename Points>
  bool add_scan(double t_s, const Points& points, double base_z_m = 0.0) {
    rethrow_mapping_error();
    detail::PipelineScanPlacement at;
    if (!this->place_scan(t_s, base_z_m, at)) return false;
    ScanSlot& slot = scans_.back();
    slot.t_s = t_s;
    slot.pose = at.pose.local;
    slot.world_from_local = at.pose.world_from_local;
    slot.world_from_sensor = at.world_from_sensor;
    slot.clear_version = clear_version_;
    slot.points.clear();
    for_each_point(points, [&slot](float x, float y, float z) { slot.points.emplace_back(x, y, z); });
    if (scans_.publish()) ++stats_.scans_dropped;
    ++stats_.scans_submitted;
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      ++submitted_;
    }
    work_cv_.notify_one();
    return true;
  }

  /// Blocks until the mapping thread has done everything handed to it so far (scans, goal, clear)
  /// and makes its newest snapshot the one step() uses. Rethrows an exception of the mapping thread.
  void wait_for_mapping() {
    {
      std::unique_lock<std::mutex> lock(mutex_);
      idle_cv_.wait(lock, [this] { return done_ == submitted_ || failed_.load(std::memory_order_relaxed); });
    }
    rethrow_mapping_error();
    take_snapshot();
  }

  /// The sampler (when due) and the tracker on the current snapshot at time t_s, from the EKF's
  /// pose at t_s; returns the command to apply until the next step(). Never blocks, never throws.
  /// `planned` is set on the first step that uses a snapshot with a new A* result.
  PipelineCommand step(double t_s) {
    if (policy_ == SnapshotPolicy::kLatest) take_snapshot();
    const PipelineSnapshot& s = snapshots_.front();
    PipelineCommand cmd;
    if (!this->begin_step(cmd, t_s, s.has_map && s.clear_version == clear_version_)) return cmd;
    if (s.counters.plans > plans_reported_) {
      plans_reported_ = s.counters.plans;
      cmd.planned = true;
    }
    // A path planned for an older goal is not followed.
    if (s.goal_version != goal_version_) return this->stop(cmd, PipelineStatus::kWaitingForMap);
    return this->follow(cmd, s.cost_view(), s.path, t_s);
  }

  /// Forgets the map, the path and the reference (the goal and the EKF stay). The control side
  /// stops using the old map at once; the mapping thread clears the mapper and re-plans on the
  /// next scan. Scans handed in before clear() are discarded.
  void clear() {
    ++clear_version_;
    this->clear_control();
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      request_.clear_version = clear_version_;
      ++submitted_;
    }
    work_cv_.notify_one();
  }

  /// The snapshot step() uses (valid until the next step() / wait_for_mapping()); path() and
  /// telemetry() read its plans, and telemetry().times.map_ms / plan_ms and the mapping side's
  /// counters (scans_mapped, plans, ...) are as of it.
  const PipelineSnapshot& snapshot() const { return snapshots_.front(); }
  const ThreadedPipelineStats& stats() const { return stats_; }

 private:
  struct ScanSlot {
    double t_s = 0.0;
    Pose2d pose;  ///< map frame
    Pose2d world_from_local;
    Eigen::Isometry3f world_from_sensor = Eigen::Isometry3f::Identity();
    std::uint64_t clear_version = 0;
    std::vector<Eigen::Vector3f> points;
  };
  /// The caller's requests besides scans (guarded by mutex_).
  struct Request {
    std::optional<Eigen::Vector2d> goal;
    std::uint64_t goal_version = 0;
    std::uint64_t clear_version = 0;
  };
  /// Everything the mapping thread alone reads and writes (besides the core's mapper and planner).
  struct WorkerState {
    detail::PipelineMappingSide mapping;
    std::optional<Eigen::Vector2d> goal;  ///< world frame, of goal_version
    std::uint64_t goal_version = 0;
    std::uint64_t clear_version = 0;  ///< of the mapper's content
    /// The newest scan mapped: its time, its pose (map frame; A* starts there) and its frame.
    double scan_t_s = 0.0;
    Pose2d scan_pose;
    Pose2d scan_world_from_local;
    std::uint64_t path_map_sequence = 0;  ///< map_sequence at the last A* run
    std::uint64_t published = 0;          ///< snapshots published
    PipelineCounters counters;            ///< the mapping side's (merged into the caller's)
    PipelineStageTimes times;             ///< map_ms, plan_ms
  };

  static ScanSlot scan_slot() {
    ScanSlot s;
    s.points.reserve(kReservedScanPoints);
    return s;
  }
  static PipelineSnapshot empty_snapshot(const PipelineParams& params, const Mapper& mapper) {
    PipelineSnapshot s;
    const CostView c = mapper.cost_view();
    s.geometry = c.geometry();
    s.costs.resize(c.height(), c.width());
    s.costs.setZero();
    const std::size_t longest = detail::PipelinePlanner::longest_path(params, c);  // as the planner's buffers
    detail::PipelinePlanner::reserve(s.path.result, params, longest);
    s.first_path.reserve(longest);
    return s;
  }

  bool mapping_idle() const {
    const std::lock_guard<std::mutex> lock(mutex_);
    return done_ == submitted_;
  }

  void rethrow_mapping_error() {
    if (!failed_.load(std::memory_order_acquire)) return;
    std::exception_ptr e;
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      e = error_;
    }
    std::rethrow_exception(e);
  }

  void show_snapshot_plans() {
    const PipelineSnapshot& s = snapshots_.front();
    this->show_plans(s.path, s.first_path, s.last_search);
  }

  /// Caller's thread: the newest snapshot becomes front(); merges its counters and times.
  void take_snapshot() {
    if (!snapshots_.acquire()) return;
    show_snapshot_plans();
    const PipelineSnapshot& s = snapshots_.front();
    if (s.sequence > last_sequence_ + 1) stats_.snapshots_skipped += s.sequence - last_sequence_ - 1;
    last_sequence_ = s.sequence;
    ++stats_.snapshots_taken;
    PipelineCounters& k = this->counters_;
    k.scans_mapped = s.counters.scans_mapped;
    k.scans_without_data = s.counters.scans_without_data;
    k.plans = s.counters.plans;
    k.replans_on_demand = s.counters.replans_on_demand;
    k.plans_budget_exhausted = s.counters.plans_budget_exhausted;
    k.plans_kept = s.counters.plans_kept;
    this->times_.map_ms = s.times.map_ms;
    this->times_.plan_ms = s.times.plan_ms;
  }

  // ---- the mapping thread ------------------------------------------------------------------------
  void run() {
    std::unique_lock<std::mutex> lock(mutex_);
    for (;;) {
      work_cv_.wait(lock, [this] { return stop_ || done_ != submitted_; });
      if (stop_) return;
      const std::uint64_t job = submitted_;
      const Request request = request_;
      lock.unlock();
      try {
        work(request);
      } catch (...) {
        lock.lock();
        error_ = std::current_exception();
        failed_.store(true, std::memory_order_release);
        done_ = submitted_;
        idle_cv_.notify_all();
        return;
      }
      lock.lock();
      done_ = job;
      idle_cv_.notify_all();
    }
  }

  /// Everything new since the last call: clear, goal, the newest scan; then A* when due, then a
  /// snapshot. Mapping thread only.
  void work(const Request& request) {
    const bool cleared = apply_requests(request);
    const bool mapped = map_newest_scan();
    bool planned = false;
    WorkerState& w = worker_state_;
    // A* on the scan clock: when asked, or when a new scan finds its astar_rate_hz grid due.
    if (w.mapping.has_map && w.goal &&
        (w.mapping.replan.requested || (mapped && w.mapping.replan.grid_due(w.scan_t_s)))) {
      this->plan(w.scan_pose, *w.goal, w.scan_world_from_local, w.scan_t_s, w.mapping, w.counters, w.times);
      w.path_map_sequence = w.mapping.map_sequence;
      planned = true;
    }
    if (mapped || planned || cleared) publish(mapped, planned);
  }

  /// A new clear() and a new goal; returns whether the map was cleared. A new goal is planned in
  /// work() when there is a map, else on the first scan.
  bool apply_requests(const Request& request) {
    WorkerState& w = worker_state_;
    bool cleared = false;
    if (request.clear_version != w.clear_version) {
      w.clear_version = request.clear_version;
      this->clear_map(w.mapping);
      cleared = true;
    }
    if (request.goal_version != w.goal_version) {
      w.goal_version = request.goal_version;
      w.goal = request.goal;
      this->plan_for_new_goal(w.mapping);
    }
    return cleared;
  }

  /// Maps the newest scan handed over, unless a clear() came after it; returns whether it did.
  bool map_newest_scan() {
    WorkerState& w = worker_state_;
    if (!scans_.acquire() || scans_.front().clear_version != w.clear_version) return false;
    const ScanSlot& scan = scans_.front();
    const auto t0 = detail::PipelineClock::now();
    // The path is checked after every scan, with data or without: the window moves with the pose.
    this->map_scan(scan.points, scan.world_from_sensor, scan.pose, true, w.mapping, w.counters);
    w.scan_t_s = scan.t_s;
    w.scan_pose = scan.pose;
    w.scan_world_from_local = scan.world_from_local;
    w.times.map_ms = detail::pipeline_ms_since(t0);
    return true;
  }

  /// Writes the mapping side's state into the back snapshot and publishes it.
  void publish(bool mapped, bool planned) {
    WorkerState& w = worker_state_;
    PipelineSnapshot& b = snapshots_.back();  // an older snapshot: every field is rewritten
    b.sequence = ++w.published;
    b.map_sequence = w.mapping.map_sequence;
    b.path_map_sequence = w.path_map_sequence;
    b.has_map = w.mapping.has_map;
    b.mapped = mapped;
    b.planned = planned;
    b.scan_time_s = w.scan_t_s;
    b.scan_pose = w.scan_pose;
    b.scan_world_from_local = w.scan_world_from_local;
    const CostView c = this->mapper_.cost_view();
    b.geometry = c.geometry();
    if (b.costs.rows() != c.height() || b.costs.cols() != c.width()) b.costs.resize(c.height(), c.width());
    for (int iy = 0; iy < c.height(); ++iy) std::copy(c.row(iy), c.row(iy) + c.width(), &b.costs(iy, 0));
    b.path = this->planner_.path();  // vector copy-assignment reuses the slot's capacity
    b.first_path = this->planner_.first_path();
    b.last_search = this->planner_.last_search();
    b.goal_version = w.goal_version;
    b.clear_version = w.clear_version;
    b.counters = w.counters;
    b.times = w.times;
    snapshots_.publish();
  }

  // ---- mapping thread only (with the core's mapper and planner) ----
  WorkerState worker_state_;

  // ---- caller's thread only (with the core's follower, EKF, frames, counters) ----
  SnapshotPolicy policy_ = SnapshotPolicy::kLatest;
  std::uint64_t goal_version_ = 0;
  std::uint64_t clear_version_ = 0;
  std::uint64_t plans_reported_ = 0;  ///< plans counted in the snapshot last reported as `planned`
  std::uint64_t last_sequence_ = 0;   ///< sequence of the snapshot taken last
  ThreadedPipelineStats stats_;

  // ---- hand-over (each buffer: the caller and the mapping thread on opposite ends) ----
  TripleBuffer<ScanSlot> scans_;              ///< caller produces, mapping thread consumes
  TripleBuffer<PipelineSnapshot> snapshots_;  ///< mapping thread produces, caller consumes
  mutable std::mutex mutex_;                  ///< guards request_, submitted_, done_, stop_, error_
  std::condition_variable work_cv_;           ///< "something to do" for the mapping thread
  std::condition_variable idle_cv_;           ///< "done with everything submitted" for wait_for_mapping()
  Request request_;
  std::uint64_t submitted_ = 0;
  std::uint64_t done_ = 0;
  bool stop_ = false;
  std::exception_ptr error_;
  std::atomic<bool> failed_{false};
  std::thread worker_;  ///< last: started after every member above exists
};

}  // namespace offroad
