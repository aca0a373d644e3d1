// C++ reference of the Python part "planning" (tests/python/test_planning.py): runs the same
// AStarGrid, PurePursuit and ArcSegmentSampler calls on the inputs the pytest wrote and prints
// what they returned, for a bit-for-bit comparison.
//
//   offroad_pyref_planning movingai MAP OUT.npy         MovingAiMap::cost_grid() as .npy
//   offroad_pyref_planning astar COSTS.npy QUERIES      one record per plan / plan_world
//   offroad_pyref_planning sampler COSTS.npy QUERIES    one record per evaluate / table
//   offroad_pyref_planning pursuit QUERIES              one record per target / command / ...
//
// QUERIES is whitespace-separated text: a command word and its arguments, floats as C99 hex
// (Python's float.hex(), 'inf', 'nan') so that they are read exactly. Output: records of lines
// "key value ...", floats printed with %a (exact), each record ended by "end".

#include <cstdio>
#include <cstdlib>
#include <exception>
#include <fstream>
#include <iterator>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "offroad/core/grid_geometry.hpp"
#include "offroad/core/grid_view.hpp"
#include "offroad/core/pose2.hpp"
#include "offroad/io/movingai.hpp"
#include "offroad/io/npy_writer.hpp"
#include "offroad/planning/arc_segment_sampler.hpp"
#include "offroad/planning/astar_grid.hpp"
#include "offroad/planning/pure_pursuit.hpp"

namespace {

using offroad::Pose2d;

/// Tokens of a QUERIES file, read in order; a missing or malformed token throws.
class Tokens {
 public:
  explicit Tokens(const std::string& path) {
    std::ifstream in(path);
    if (!in) throw std::runtime_error("cannot open " + path);
    words_.assign(std::istream_iterator<std::string>(in), std::istream_iterator<std::string>());
  }
  bool done() const { return next_ == words_.size(); }
  std::string word() {
    if (done()) throw std::runtime_error("unexpected end of the queries");
    return words_[next_++];
  }
  double real() {
    const std::string w = word();
    char* end = nullptr;
    const double v = std::strtod(w.c_str(), &end);
    if (end == w.c_str() || *end != '\0') throw std::runtime_error("not a number: " + w);
    return v;
  }
  long long integer() { return std::stoll(word()); }
  int small() { return static_cast<int>(integer()); }
  Eigen::Vector2i cell() {
    const int x = small();
    return {x, small()};
  }
  Eigen::Vector2d point() {
    const double x = real();
    return {x, real()};
  }
  Pose2d pose() {
    Pose2d p;
    p.x = real();
    p.y = real();
    p.yaw = real();
    return p;
  }
  std::vector<Eigen::Vector2d> path() {
    std::vector<Eigen::Vector2d> points(static_cast<std::size_t>(integer()));
    for (Eigen::Vector2d& p : points) {
      p.x() = real();
      p.y() = real();
    }
    return points;
  }
  offroad::GridGeometry geometry() {
    offroad::GridGeometry g;
    g.width = small();
    g.height = small();
    g.resolution_m = real();
    g.origin_gx = integer();
    g.origin_gy = integer();
    return g;
  }

 private:
  std::vector<std::string> words_;
  std::size_t next_ = 0;
};

/// One output line "key v1 v2 ...": integers as integers, doubles exactly (%a).
class Line {
 public:
  explicit Line(const char* key) { std::printf("%s", key); }
  ~Line() { std::printf("\n"); }
  Line(const Line&) = delete;
  Line& operator=(const Line&) = delete;
  Line& operator<<(double v) {
    std::printf(" %a", v);
    return *this;
  }
  Line& operator<<(long long v) {
    std::printf(" %lld", v);
    return *this;
  }
  Line& operator<<(int v) { return *this << static_cast<long long>(v); }
  Line& operator<<(std::size_t v) { return *this << static_cast<long long>(v); }
  Line& operator<<(bool v) { return *this << static_cast<long long>(v); }
  Line& operator<<(const Pose2d& p) { return *this << p.x << p.y << p.yaw; }
  Line& operator<<(const Eigen::Vector2i& c) { return *this << c.x() << c.y(); }
  Line& operator<<(const Eigen::Vector2d& c) { return *this << c.x() << c.y(); }
  Line& operator<<(const offroad::PathTarget& t) {
    return *this << t.point << t.heading_rad << t.segment << t.at_path_end;
  }
  Line& operator<<(const offroad::ArcCandidate& c) {
    const offroad::ArcCostTerms& t = c.cost;
    return *this << c.index << t.map << t.curvature << t.distance << t.heading << t.total << t.distance_m
                 << t.heading_error_rad << c.lethal << c.free_length_m;
  }
  template <typename T>
  Line& operator<<(const std::vector<T>& items) {
    for (const T& item : items) *this << item;
    return *this;
  }
};

void end_record() { std::printf("end\n"); }

offroad::AStarGridParams read_astar_params(Tokens& in) {
  offroad::AStarGridParams p;
  p.heuristic = static_cast<offroad::AStarHeuristic>(in.small());
  p.corner_cutting = static_cast<offroad::CornerCutting>(in.small());
  p.distance_weight = in.real();
  p.cost_weight = in.real();
  p.min_cell_cost = in.real();
  p.fallback_to_closest = in.small() != 0;
  p.max_start_escape_m = in.real();
  p.max_expansions = static_cast<std::size_t>(in.integer());
  p.shortcut = in.small() != 0;
  p.unreachable_probe_cells = static_cast<std::size_t>(in.integer());
  return p;
}

void print_astar(const offroad::AStarResult& r) {
  Line("status") << static_cast<int>(r.status);
  Line("cells") << r.cells;
  Line("points") << r.points;
  Line("shortcut") << r.shortcut;
  Line("cost") << r.cost;
  Line("expansions") << r.expansions;
  Line("start_cell") << r.start_cell;
  Line("goal_cell") << r.goal_cell;
  Line("end_cell") << r.end_cell;
  Line("start_escaped") << r.start_escaped;
  Line("goal_projected") << r.goal_projected;
  end_record();
}

/// Queries: "geometry w h res ogx ogy", "params <AStarGridParams fields in order>" (again later:
/// set_params), then "cell sx sy gx gy" (plan) or "world sx sy gx gy" (plan_world), in any order.
/// The by-value forms, as the bindings: the out-parameter forms leave the cells of a previous
/// result in a kInvalidStart one.
int run_astar(const std::string& costs_path, const std::string& queries_path) {
  const offroad::GridArray<float> costs = offroad::read_npy_float32(costs_path);
  Tokens in(queries_path);
  std::optional<offroad::CostView> view;
  offroad::AStarGrid astar;
  while (!in.done()) {
    const std::string command = in.word();
    if (command == "geometry") {
      view.emplace(costs, in.geometry());
    } else if (command == "params") {
      astar.set_params(read_astar_params(in));
    } else if (command == "cell") {
      const Eigen::Vector2i start = in.cell();
      const Eigen::Vector2i goal = in.cell();
      print_astar(astar.plan(view.value(), start, goal));
    } else if (command == "world") {
      const Eigen::Vector2d start = in.point();
      const Eigen::Vector2d goal = in.point();
      print_astar(astar.plan_world(view.value(), start, goal));
    } else {
      throw std::runtime_error("unknown astar query " + command);
    }
  }
  return 0;
}

offroad::ArcSegmentSamplerParams read_sampler_params(Tokens& in) {
  offroad::ArcSegmentSamplerParams p;
  p.speed_mps = in.real();
  p.max_speed_mps = in.real();
  p.horizon_s = in.real();
  p.max_omega_rps = in.real();
  p.omega_samples = in.small();
  p.t1_samples = in.small();
  p.t2_samples = in.small();
  p.remove_duplicates = in.small() != 0;
  p.lookahead_m = in.real();
  p.curvature_weight = in.real();
  p.distance_weight = in.real();
  p.heading_weight = in.real();
  p.heading_reference = static_cast<offroad::HeadingReference>(in.small());
  p.keep_best = in.small();
  p.outside_map_cost = static_cast<float>(in.real());
  p.slow_down_fraction = in.real();
  p.min_speed_mps = in.real();
  return p;
}

/// The result of evaluate, then what the bindings give about its best trajectory.
void print_sampler(const offroad::ArcSegmentSampler& s, const offroad::ArcSamplerResult& r,
                   const offroad::GridGeometry& geometry) {
  Line("status") << static_cast<int>(r.status);
  Line("best") << r.best;
  Line("candidates") << r.candidates.size();
  for (const offroad::ArcCandidate& c : r.candidates) Line("candidate") << c;
  Line("advice") << static_cast<int>(r.advice) << r.suggested_speed_mps;
  Line("target") << r.target;
  Line("pose") << r.pose;
  Line("counts") << r.completed << r.lethal << r.pruned;
  if (r.best.index >= 0) {
    std::vector<offroad::TimedPose> timed;
    s.sample(r.best.index, r.pose, 0.1, timed);
    Line line("sample");
    for (const offroad::TimedPose& t : timed) line << t.t_s << t.pose << t.v_mps << t.omega_rps;
  }
  if (r.best.index >= 0) {
    Line("traverse_cells") << s.traverse_cells(r.best.index, r.pose, geometry);
    const offroad::ControlProfile profile = s.control_profile(r.best.index);
    Line line("control_profile");
    for (int i = 0; i < profile.count; ++i) {
      const offroad::ControlSegment& c = profile.segments[static_cast<std::size_t>(i)];
      line << c.t_start_s << c.duration_s << c.v_mps << c.omega_rps;
    }
  }
  if (r.best.index >= 0) {
    Line("pose_at") << s.pose_at(r.best.index, r.pose, 1.3) << s.end_pose(r.best.index, r.pose);
  }
  end_record();
}

/// The whole set from `start`: what trajectories(), segments(), end_poses() and sample_poses() give.
void print_tables(const offroad::ArcSegmentSampler& s, const Pose2d& start, double dt_s) {
  {
    Line traj("trajectories");
    for (const offroad::ArcTrajectory& t : s.trajectories()) {
      traj << static_cast<int>(t.family) << t.omega_index << t.t1_index << t.t2_index << t.omega_rps << t.t1_s << t.t2_s
           << t.t3_s << t.end << static_cast<long long>(t.first_segment) << static_cast<long long>(t.segment_count);
    }
  }
  {
    Line seg("segments");
    for (const offroad::ArcSegment& g : s.segments()) {
      seg << g.t_start_s << g.duration_s << g.omega_rps << g.start_distance_m << g.length_m << g.start << g.end
          << g.center_x_m << g.center_y_m << g.radius_m << g.start_angle_rad;
    }
  }
  {
    Line ends("end_poses");
    for (std::size_t i = 0; i < s.size(); ++i) ends << s.end_pose(static_cast<int>(i), start);
  }
  Line poses("sample_poses");
  std::vector<offroad::TimedPose> timed;
  for (std::size_t i = 0; i < s.size(); ++i) {
    s.sample(static_cast<int>(i), start, dt_s, timed);
    for (const offroad::TimedPose& t : timed) poses << t.pose;
  }
}

/// Queries: "geometry ...", "params <ArcSegmentSamplerParams fields in order>" (builds the
/// sampler), "speed v" (set_speed), "path POSE N x y ..." and "target POSE x y heading segment
/// at_end" (evaluate), "table POSE dt" (the set's arrays).
int run_sampler(const std::string& costs_path, const std::string& queries_path) {
  const offroad::GridArray<float> costs = offroad::read_npy_float32(costs_path);
  Tokens in(queries_path);
  std::optional<offroad::CostView> view;
  std::optional<offroad::ArcSegmentSampler> sampler;
  while (!in.done()) {
    const std::string command = in.word();
    if (command == "geometry") {
      view.emplace(costs, in.geometry());
    } else if (command == "params") {
      sampler.emplace(read_sampler_params(in));
    } else if (command == "speed") {
      sampler.value().set_speed(in.real());
    } else if (command == "path") {
      const Pose2d pose = in.pose();
      const std::vector<Eigen::Vector2d> path = in.path();
      print_sampler(*sampler, sampler.value().evaluate(view.value(), pose, path), view->geometry());
    } else if (command == "target") {
      const Pose2d pose = in.pose();
      offroad::PathTarget target;
      target.point = in.point();
      target.heading_rad = in.real();
      target.segment = static_cast<std::size_t>(in.integer());
      target.at_path_end = in.small() != 0;
      print_sampler(*sampler, sampler.value().evaluate(view.value(), pose, target), view->geometry());
    } else if (command == "table") {
      const Pose2d start = in.pose();
      print_tables(sampler.value(), start, in.real());
      end_record();
    } else {
      throw std::runtime_error("unknown sampler query " + command);
    }
  }
  return 0;
}

void print_target(const std::optional<offroad::PathTarget>& t) {
  if (t) {
    Line("target") << *t;
  } else {
    Line("none");
  }
  end_record();
}

/// Queries: "params lookahead max_omega", "target POSE N x y ...", "command POSE v N x y ...",
/// "curvature POSE x y", "target_point POSE lookahead N x y ...".
int run_pursuit(const std::string& queries_path) {
  Tokens in(queries_path);
  offroad::PurePursuit pursuit;
  while (!in.done()) {
    const std::string command = in.word();
    if (command == "params") {
      offroad::PurePursuitParams p;
      p.lookahead_m = in.real();
      p.max_omega_rps = in.real();
      pursuit = offroad::PurePursuit(p);
    } else if (command == "target") {
      const Pose2d pose = in.pose();
      print_target(pursuit.target(pose, in.path()));
    } else if (command == "command") {
      const Pose2d pose = in.pose();
      const double v = in.real();
      const std::optional<offroad::PurePursuitCommand> c = pursuit.command(pose, in.path(), v);
      if (c) Line("command") << c->curvature_1pm << c->v_mps << c->omega_rps;
      print_target(c ? std::optional<offroad::PathTarget>(c->target) : std::nullopt);
    } else if (command == "curvature") {
      const Pose2d pose = in.pose();
      const Eigen::Vector2d point = in.point();
      Line("curvature") << offroad::PurePursuit::curvature_to(pose, point);
      end_record();
    } else if (command == "target_point") {
      const Pose2d pose = in.pose();
      const double lookahead = in.real();
      print_target(offroad::PurePursuit::target_point(pose, in.path(), lookahead));
    } else {
      throw std::runtime_error("unknown pursuit query " + command);
    }
  }
  return 0;
}

int run(const std::vector<std::string>& args) {
  const std::string mode = args.empty() ? "" : args[0];
  if (mode == "movingai" && args.size() == 3) {
    offroad::write_npy(args[2], offroad::read_movingai_map(args[1]).cost_grid());
    return 0;
  }
  if (mode == "astar" && args.size() == 3) return run_astar(args[1], args[2]);
  if (mode == "sampler" && args.size() == 3) return run_sampler(args[1], args[2]);
  if (mode == "pursuit" && args.size() == 2) return run_pursuit(args[1]);
  std::fprintf(stderr,
               "usage: offroad_pyref_planning movingai MAP OUT.npy | astar COSTS.npy QUERIES | "
               "sampler COSTS.npy QUERIES | pursuit QUERIES\n");
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run(std::vector<std::string>(argv + 1, argv + argc));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "offroad_pyref_planning: %s\n", e.what());
    return 1;
  }
}
