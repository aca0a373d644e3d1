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

#include "offroad/core/assert.hpp"
#include "offroad/core/error.hpp"
#include "offroad/core/grid_geometry.hpp"
#include "offroad/core/grid_view.hpp"
#include "offroad/core/point_access.hpp"
#include "offroad/core/pose2.hpp"
#include "offroad/estimation/planar_fusion.hpp"
#include "offroad/compose/pipeline.hpp"
#include "offroad/compose/triple_buffer.hpp"
#include "offroad/planning/astar_grid.hpp"
#include "offroad/planning/pure_pursuit.hpp"

namespace offroad {

/// One published state of the mapping thread. Immutable for the caller once taken.
struct PipelineSnapshot {
  /// 1, 2, 3, ... in publication order (0: nothing published yet).
  std::uint64_t sequence = 0;
  /// Scans mapped into `costs` since construction (the mapper's update count).
  std::uint64_t map_sequence = 0;
  /// map_sequence of the map that `path` was planned on (== map_sequence when `planned`).
  std::uint64_t path_map_sequence = 0;
  bool has_map = false;
  bool mapped = false;   ///< this snapshot's map holds a scan the previous snapshot did not
  bool planned = false;  ///< A* ran on this snapshot's map
  bool has_path = false;
  double scan_time_s = 0.0;      ///< time of the newest scan in the map
  Pose2d scan_pose;              ///< pose the newest scan was placed with (and A* started from), map frame
  Pose2d scan_world_from_local;  ///< world_from_local at that scan (PipelineMapFrame)
  /// Copy of the mapper's cost_view() after the newest scan.
  GridGeometry geometry;
  GridArray<float> costs;
  /// The path the control side follows (points after the hysteresis, as Pipeline::path()).
  AStarResult path;
  std::vector<Eigen::Vector2d> first_path;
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
/// Mapper requirements and the same calls as Pipeline, plus wait_for_mapping() and snapshot().
template <typename Mapper, int N = 90>
class ThreadedPipeline {
 public:
  using Tracker = DiffDriveTracker<double, N>;
  /// Points per scan slot reserved at construction (a VLP-32C revolution is ~57,600; an
  /// OS1-128's 131,072). A larger scan grows its slot once.
  static constexpr std::size_t kReservedScanPoints = std::size_t{1} << 17;

  explicit ThreadedPipeline(const PipelineParams& params = PipelineParams(), Mapper mapper = Mapper())
      : params_(checked(params)),
        mapper_(std::move(mapper)),
        planner_(params_, mapper_.cost_view()),
        follower_(params_),
        fusion_(params_.fusion),
        frames_(params_.map_frame),
        scans_(&ThreadedPipeline::scan_slot),
        snapshots_([this] { return empty_snapshot(params_, mapper_); }) {
    start();
  }

  /// Builds the mapper in place from `mapper_args` (for mappers that are not movable).
  template <typename... MapperArgs>
  ThreadedPipeline(const PipelineParams& params, std::in_place_t, MapperArgs&&... mapper_args)
      : params_(checked(params)),
        mapper_(std::forward<MapperArgs>(mapper_args)...),
        planner_(params_, mapper_.cost_view()),
        follower_(params_),
        fusion_(params_.fusion),
        frames_(params_.map_frame),
        scans_(&ThreadedPipeline::scan_slot),
        snapshots_([this] { return empty_snapshot(params_, mapper_); }) {
    start();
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

  const PipelineParams& params() const { return params_; }
  /// The EKF, on the caller's thread only (see the file comment).
  PlanarFusion& fusion() { return fusion_; }
  const PlanarFusion& fusion() const { return fusion_; }
  const ArcSegmentSampler& sampler() const { return follower_.sampler(); }
  const Tracker& tracker() const { return follower_.tracker(); }
  /// The mapping thread's mapper: touch it only while the thread is idle, i.e. after
  /// wait_for_mapping() and before the next add_scan(), set_goal() or clear().
  Mapper& mapper() {
    OFFROAD_ASSERT(mapping_idle(), "mapper() while the mapping thread works");
    return mapper_;
  }
  const Mapper& mapper() const {
    OFFROAD_ASSERT(mapping_idle(), "mapper() while the mapping thread works");
    return mapper_;
  }

  /// When step() takes a newer snapshot (default kLatest).
  void set_snapshot_policy(SnapshotPolicy policy) { policy_ = policy; }
  SnapshotPolicy snapshot_policy() const { return policy_; }

  /// Sets the goal (world x, y; may lie far outside the map) and asks the mapping thread for a
  /// plan on its current map. Until a snapshot planned for this goal arrives, step() returns
  /// kWaitingForMap with a zero command.
  void set_goal(const Eigen::Vector2d& goal_xy) {
    require(goal_xy.allFinite(), "goal_xy", "must be finite");
    goal_ = goal_xy;
    ++goal_version_;
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      request_.goal = goal_xy;
      request_.goal_version = goal_version_;
      ++submitted_;
    }
    work_cv_.notify_one();
  }
  const std::optional<Eigen::Vector2d>& goal() const { return goal_; }

  /// One scan (points in the sensor frame at time t_s): placed with the EKF's pose at t_s, as in
  /// Pipeline::add_scan(), then copied and handed to the mapping thread; returns at once. A scan
  /// the mapping thread has not taken yet when the next one arrives is replaced by it
  /// (stats().scans_dropped). Returns false when the scan was skipped (too soon after the previous
  /// one, or the filter is not initialised). Rethrows an exception of the mapping thread.
  template <typename Points>
  bool add_scan(double t_s, const Points& points, double base_z_m = 0.0) {
    rethrow_mapping_error();
    if (!fusion_.initialized() || !std::isfinite(t_s) || t_s + kTimeEps < next_map_t_) {
      ++counters_.scans_skipped;
      return false;
    }
    next_map_t_ = detail::pipeline_advance(next_map_t_, t_s, 1.0 / params_.mapping_rate_hz);
    ScanSlot& slot = scans_.back();
    slot.t_s = t_s;
    const detail::PipelinePose at = frames_.at(fusion_, t_s);
    slot.pose = at.local;
    slot.world_from_local = at.world_from_local;
    const Eigen::Isometry3d world_from_base =
        PlanarFusion::pose3(slot.pose.x, slot.pose.y, base_z_m, fusion_.roll(), fusion_.pitch(), slot.pose.yaw);
    slot.world_from_sensor = (world_from_base * params_.base_from_sensor).template cast<float>();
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
    if (!goal_) return follower_.stop(cmd, PipelineStatus::kNoGoal);
    if (!s.has_map || s.clear_version != clear_version_ || !fusion_.initialized() || !std::isfinite(t_s)) {
      return follower_.stop(cmd, PipelineStatus::kWaitingForMap);
    }
    now_ = frames_.at(fusion_, t_s);
    local_goal_ = now_.to_local(*goal_);
    if (now_.within(*goal_, params_.goal_tolerance_m)) return follower_.stop(cmd, PipelineStatus::kArrived);
    if (s.counters.plans > plans_reported_) {
      plans_reported_ = s.counters.plans;
      cmd.planned = true;
    }
    // A path planned for an older goal is not followed.
    if (s.goal_version != goal_version_) return follower_.stop(cmd, PipelineStatus::kWaitingForMap);
    if (!s.has_path) return follower_.stop(cmd, PipelineStatus::kStopped);
    return follower_.follow(cmd, s.cost_view(), PathView(s.path.points), now_.local, local_goal_, t_s, counters_,
                            times_);
  }

  /// Forgets the map, the path and the reference (the goal and the EKF stay). The control side
  /// stops using the old map at once; the mapping thread clears the mapper and re-plans on the
  /// next scan. Scans handed in before clear() are discarded.
  void clear() {
    ++clear_version_;
    follower_.clear();
    frames_.reset();
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      request_.clear_version = clear_version_;
      ++submitted_;
    }
    work_cv_.notify_one();
  }

  // ---- what the last cycles did (caller's thread; from the snapshot in use) --------------------
  /// The snapshot step() uses (valid until the next step() / wait_for_mapping()).
  const PipelineSnapshot& snapshot() const { return snapshots_.front(); }
  /// Pose estimate used by the last step(), in the map's frame; the world estimate, the
  /// transform between them and the goal in the map's frame at that step (see Pipeline::pose()).
  const Pose2d& pose() const { return now_.local; }
  const Pose2d& world_pose() const { return now_.world; }
  const Pose2d& world_from_local() const { return now_.world_from_local; }
  const Eigen::Vector2d& local_goal() const { return local_goal_; }
  /// The snapshot's A* result (see Pipeline::path()).
  const AStarResult& path() const { return snapshots_.front().path; }
  bool has_path() const { return snapshots_.front().has_path; }
  const std::vector<Eigen::Vector2d>& first_path() const { return snapshots_.front().first_path; }
  const ArcSamplerResult& sampler_result() const { return follower_.sampler_result(); }
  bool has_sampler_result() const { return follower_.has_sampler_result(); }
  const std::vector<Pose2d>& reference() const { return follower_.reference(); }
  bool reference_valid() const { return follower_.reference_valid(); }
  double reference_start_s() const { return follower_.reference_start_s(); }
  /// map_ms and plan_ms of the snapshot in use, sample_ms and control_ms of the caller's thread.
  const PipelineStageTimes& times() const { return times_; }
  /// The caller's counters with the mapping side's (scans_mapped, plans, ...) as of the snapshot.
  const PipelineCounters& counters() const { return counters_; }
  const ThreadedPipelineStats& stats() const { return stats_; }

 private:
  using Clock = detail::PipelineClock;
  static constexpr double kTimeEps = detail::kPipelineTimeEps;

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

  static const PipelineParams& checked(const PipelineParams& p) {
    p.validate();
    return p;
  }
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
    for (auto* v : {&s.path.points, &s.path.shortcut, &s.first_path}) v->reserve(longest);
    s.path.cells.reserve(longest);
    return s;
  }

  void start() {
    worker_ = std::thread([this] { run(); });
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

  /// Caller's thread: the newest snapshot becomes front(); merges its counters and times.
  void take_snapshot() {
    if (!snapshots_.acquire()) return;
    const PipelineSnapshot& s = snapshots_.front();
    if (s.sequence > last_sequence_ + 1) stats_.snapshots_skipped += s.sequence - last_sequence_ - 1;
    last_sequence_ = s.sequence;
    ++stats_.snapshots_taken;
    counters_.scans_mapped = s.counters.scans_mapped;
    counters_.scans_without_data = s.counters.scans_without_data;
    counters_.plans = s.counters.plans;
    counters_.replans_on_demand = s.counters.replans_on_demand;
    counters_.plans_budget_exhausted = s.counters.plans_budget_exhausted;
    counters_.plans_kept = s.counters.plans_kept;
    times_.map_ms = s.times.map_ms;
    times_.plan_ms = s.times.plan_ms;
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
  /// snapshot. Mapping thread only: touches mapper_, planner_ and the m_* members.
  void work(const Request& request) {
    bool cleared = false;
    if (request.clear_version != m_clear_version_) {
      m_clear_version_ = request.clear_version;
      mapper_.clear();
      m_has_map_ = false;
      planner_.forget_path();
      m_replan_requested_ = true;
      cleared = true;
    }
    if (request.goal_version != m_goal_version_) {
      m_goal_version_ = request.goal_version;
      m_goal_ = request.goal;
      planner_.reset_first_path();
      m_replan_requested_ = true;  // planned below when there is a map, else on the first scan
    }
    bool mapped = false;
    if (scans_.acquire() && scans_.front().clear_version == m_clear_version_) {
      const ScanSlot& scan = scans_.front();
      const auto t0 = Clock::now();
      const bool updated = detail::pipeline_map_scan(mapper_, scan.points, scan.world_from_sensor);
      m_has_map_ = m_has_map_ || updated;  // as in Pipeline::add_scan
      ++m_map_sequence_;
      ++m_counters_.scans_mapped;
      if (!updated) ++m_counters_.scans_without_data;
      m_scan_t_ = scan.t_s;
      m_scan_pose_ = scan.pose;
      m_scan_world_from_local_ = scan.world_from_local;
      if (planner_.has_path() && planner_.invalidated(mapper_.cost_view(), m_scan_pose_)) {
        m_replan_requested_ = true;
        m_replan_on_demand_ = true;
      }
      m_times_.map_ms = detail::pipeline_ms_since(t0);
      mapped = true;
    }
    bool planned = false;
    if (m_has_map_ && m_goal_ && (m_replan_requested_ || (mapped && m_scan_t_ + kTimeEps >= m_next_plan_t_))) {
      const auto t0 = Clock::now();
      m_next_plan_t_ = detail::pipeline_advance(m_next_plan_t_, m_scan_t_, 1.0 / params_.astar_rate_hz);
      const bool on_demand = m_replan_on_demand_;
      if (on_demand) ++m_counters_.replans_on_demand;
      m_replan_requested_ = false;
      m_replan_on_demand_ = false;
      // The world goal in the map's frame as of the newest scan.
      const Eigen::Vector2d goal = transform_point(inverse(m_scan_world_from_local_), *m_goal_);
      planner_.plan(mapper_.cost_view(), m_scan_pose_, goal, on_demand, m_counters_);
      m_path_map_sequence_ = m_map_sequence_;
      m_times_.plan_ms = detail::pipeline_ms_since(t0);
      planned = true;
    }
    if (mapped || planned || cleared) publish(mapped, planned);
  }

  void publish(bool mapped, bool planned) {
    PipelineSnapshot& b = snapshots_.back();  // an older snapshot: every field is rewritten
    b.sequence = ++m_published_;
    b.map_sequence = m_map_sequence_;
    b.path_map_sequence = m_path_map_sequence_;
    b.has_map = m_has_map_;
    b.mapped = mapped;
    b.planned = planned;
    b.has_path = planner_.has_path();
    b.scan_time_s = m_scan_t_;
    b.scan_pose = m_scan_pose_;
    b.scan_world_from_local = m_scan_world_from_local_;
    const CostView c = mapper_.cost_view();
    b.geometry = c.geometry();
    if (b.costs.rows() != c.height() || b.costs.cols() != c.width()) b.costs.resize(c.height(), c.width());
    for (int iy = 0; iy < c.height(); ++iy) std::copy(c.row(iy), c.row(iy) + c.width(), &b.costs(iy, 0));
    b.path = planner_.result();  // vector copy-assignment reuses the slot's capacity
    b.first_path = planner_.first_path();
    b.goal_version = m_goal_version_;
    b.clear_version = m_clear_version_;
    b.counters = m_counters_;
    b.times = m_times_;
    snapshots_.publish();
  }

  // ---- shared setup (immutable after construction) ----
  PipelineParams params_;

  // ---- mapping thread only ----
  Mapper mapper_;
  detail::PipelinePlanner planner_;
  std::optional<Eigen::Vector2d> m_goal_;
  Pose2d m_scan_pose_;
  Pose2d m_scan_world_from_local_;
  double m_scan_t_ = 0.0;
  double m_next_plan_t_ = -std::numeric_limits<double>::infinity();
  std::uint64_t m_goal_version_ = 0;
  std::uint64_t m_clear_version_ = 0;
  std::uint64_t m_map_sequence_ = 0;
  std::uint64_t m_path_map_sequence_ = 0;
  std::uint64_t m_published_ = 0;
  bool m_has_map_ = false;
  bool m_replan_requested_ = true;
  bool m_replan_on_demand_ = false;
  PipelineCounters m_counters_;
  PipelineStageTimes m_times_;

  // ---- caller's thread only ----
  detail::PipelineFollower<N> follower_;
  PlanarFusion fusion_;
  detail::PipelineFrames frames_;
  SnapshotPolicy policy_ = SnapshotPolicy::kLatest;
  std::optional<Eigen::Vector2d> goal_;
  std::uint64_t goal_version_ = 0;
  std::uint64_t clear_version_ = 0;
  std::uint64_t plans_reported_ = 0;
  std::uint64_t last_sequence_ = 0;
  detail::PipelinePose now_;  // the last step()'s pose in both frames
  Eigen::Vector2d local_goal_ = Eigen::Vector2d::Zero();
  double next_map_t_ = -std::numeric_limits<double>::infinity();
  PipelineStageTimes times_;
  PipelineCounters counters_;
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
