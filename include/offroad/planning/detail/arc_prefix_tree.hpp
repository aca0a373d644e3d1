#pragma once
/// \file
/// The sampler's trajectory set as a tree of shared prefixes, its closed-form geometry at a
/// speed, and the canonical control sequences that identify duplicates (not API: included only
/// from planning/).

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <vector>

#include "offroad/core/math.hpp"
#include "offroad/core/pose2.hpp"
#include "offroad/planning/detail/arc_geometry.hpp"

namespace offroad::detail {

/// The end of a trajectory's straight and its last arc A3, in the vehicle frame. Every trajectory
/// of the set is one leaf; a leaf whose control sequence repeats an earlier one has trajectory -1.
struct ArcTreeLeaf {
  int trajectory = -1;
  double t2_s = 0.0;
  double t3_s = 0.0;
  double distance_m = 0.0;  ///< arc length at `start`
  Pose2d start;             ///< end of the straight, start of A3
  double center_x_m = 0.0;  ///< A3's centre; radius 0: A3 is straight or empty
  double center_y_m = 0.0;
  double radius_m = 0.0;
  double angle_rad = 0.0;  ///< of `start` about the centre
  double sweep_rad = 0.0;
  double end_x_m = 0.0;
  double end_y_m = 0.0;
  int members_from = 0;  ///< trajectories at this leaf and the following ones of its node
};

/// A point of the first arc A1 after t1_s, where the straights of that T1 sample start.
struct ArcTreeNode {
  double t1_s = 0.0;
  double distance_m = 0.0;
  Pose2d pose;             ///< end of A1
  double angle_rad = 0.0;  ///< of `pose` about the A1 centre
  int first_leaf = 0;
  int leaf_count = 0;
  int members_from = 0;  ///< trajectories in this node and the following ones of its group
};

/// One (family, omega) pair: the first arc A1, shared by all its trajectories.
struct ArcTreeGroup {
  double omega1_rps = 0.0;
  double center_x_m = 0.0;
  double center_y_m = 0.0;
  double radius_m = 0.0;
  int first_node = 0;
  int node_count = 0;
  int members = 0;
};

/// Groups hold [first_node, first_node + node_count) of nodes, nodes [first_leaf, first_leaf +
/// leaf_count) of leaves, in the order of the samples, so a depth-first walk reads them in order.
struct ArcPrefixTree {
  std::vector<ArcTreeGroup> groups;
  std::vector<ArcTreeNode> nodes;
  std::vector<ArcTreeLeaf> leaves;

  const ArcTreeNode& node(const ArcTreeGroup& group, int k) const {
    return nodes[static_cast<std::size_t>(group.first_node + k)];
  }
  const ArcTreeLeaf& leaf(const ArcTreeNode& node, int j) const {
    return leaves[static_cast<std::size_t>(node.first_leaf + j)];
  }
};

/// Fills the members counts of `group`, whose nodes and leaves are the last ones of `tree`:
/// suffix counts let the walk stop where no trajectory of the set remains.
inline void count_tree_members(ArcPrefixTree& tree, ArcTreeGroup& group) {
  for (int k = group.node_count - 1; k >= 0; --k) {
    ArcTreeNode& node = tree.nodes[static_cast<std::size_t>(group.first_node + k)];
    int in_node = 0;
    for (int j = node.leaf_count - 1; j >= 0; --j) {
      ArcTreeLeaf& leaf = tree.leaves[static_cast<std::size_t>(node.first_leaf + j)];
      in_node += leaf.trajectory >= 0 ? 1 : 0;
      leaf.members_from = in_node;
    }
    group.members += in_node;
    node.members_from = group.members;
  }
}

/// The straight from `node` and the last arc at speed v (omega3: A3's signed turn rate);
/// cos_yaw, sin_yaw: of the node's heading, which the straight keeps.
inline void place_tree_leaf(ArcTreeLeaf& leaf, const ArcTreeNode& node, double cos_yaw, double sin_yaw,
                            double omega3_rps, double v) {
  const double straight_m = v * leaf.t2_s;
  leaf.distance_m = node.distance_m + straight_m;
  leaf.start = straight_end(node.pose, cos_yaw, sin_yaw, straight_m);
  leaf.sweep_rad = omega3_rps * leaf.t3_s;
  if (omega3_rps == 0.0 || leaf.t3_s == 0.0) {
    leaf.radius_m = 0.0;
    const Pose2d end = straight_end(leaf.start, cos_yaw, sin_yaw, v * leaf.t3_s);
    leaf.end_x_m = end.x;
    leaf.end_y_m = end.y;
  } else {
    const ArcTurn turn = arc_turn(leaf.start, cos_yaw, sin_yaw, v, omega3_rps);
    leaf.radius_m = std::abs(turn.signed_radius_m);
    leaf.center_x_m = turn.center_x_m;
    leaf.center_y_m = turn.center_y_m;
    leaf.angle_rad = turn.start_angle_rad;
    const Pose2d end = turn.pose_at_yaw(leaf.start.yaw + leaf.sweep_rad);
    leaf.end_x_m = end.x;
    leaf.end_y_m = end.y;
  }
}

/// Closed-form geometry of every group, node and leaf at speed v (no allocation). A1 starts at
/// the origin heading +x, so its centre is (0, v / omega1); A3 turns the other way.
inline void place_prefix_tree(ArcPrefixTree& tree, double v) {
  for (ArcTreeGroup& group : tree.groups) {
    const double omega1 = group.omega1_rps;
    const double signed_radius1 = omega1 == 0.0 ? 0.0 : v / omega1;
    group.center_x_m = 0.0;
    group.center_y_m = signed_radius1;
    group.radius_m = std::abs(signed_radius1);
    for (int k = 0; k < group.node_count; ++k) {
      ArcTreeNode& node = tree.nodes[static_cast<std::size_t>(group.first_node + k)];
      node.distance_m = v * node.t1_s;
      if (omega1 == 0.0) {
        node.pose = {node.distance_m, 0.0, 0.0};
      } else {
        const double yaw = omega1 * node.t1_s;
        node.pose = {signed_radius1 * std::sin(yaw), signed_radius1 - signed_radius1 * std::cos(yaw), yaw};
        node.angle_rad = yaw + (omega1 > 0.0 ? -0.5 : 0.5) * kPi<double>;
      }
      const double cos_yaw = std::cos(node.pose.yaw);
      const double sin_yaw = std::sin(node.pose.yaw);
      for (int j = 0; j < node.leaf_count; ++j) {
        place_tree_leaf(tree.leaves[static_cast<std::size_t>(node.first_leaf + j)], node, cos_yaw, sin_yaw, -omega1, v);
      }
    }
  }
}

/// One constant-turn-rate piece of a control sequence.
struct ArcControlPiece {
  double omega_rps = 0.0;
  double duration_s = 0.0;
};

/// A trajectory's control sequence without empty pieces and with equal neighbours merged: equal
/// sequences drive the same curve, so this is what identifies a duplicate.
struct ArcControlSequence {
  std::array<ArcControlPiece, 3> pieces{};
  int count = 0;
};

/// The canonical sequence of (omega1, t1), (0, t2), (-omega1, t3); pieces of at most
/// min_duration_s are dropped.
inline ArcControlSequence canonical_controls(double omega1_rps, double t1_s, double t2_s, double t3_s,
                                             double min_duration_s) {
  ArcControlSequence sequence;
  const std::array<ArcControlPiece, 3> raw{{{omega1_rps, t1_s}, {0.0, t2_s}, {-omega1_rps, t3_s}}};
  for (const ArcControlPiece& piece : raw) {
    if (piece.duration_s <= min_duration_s) continue;
    if (sequence.count > 0 &&
        sequence.pieces[static_cast<std::size_t>(sequence.count - 1)].omega_rps == piece.omega_rps) {
      sequence.pieces[static_cast<std::size_t>(sequence.count - 1)].duration_s += piece.duration_s;
    } else {
      sequence.pieces[static_cast<std::size_t>(sequence.count++)] = piece;
    }
  }
  return sequence;
}

/// A canonical sequence rounded to 1e-9 of omega_max and of T, two entries per piece: sequences
/// that differ only by rounding in the sample arithmetic compare equal.
using ArcControlKey = std::array<long long, 6>;

inline ArcControlKey control_key(const ArcControlSequence& sequence, double max_omega_rps, double horizon_s) {
  ArcControlKey key{};
  key.fill(0);
  for (int i = 0; i < sequence.count; ++i) {
    const ArcControlPiece& piece = sequence.pieces[static_cast<std::size_t>(i)];
    key[static_cast<std::size_t>(2 * i)] =
        std::llround(piece.omega_rps / max_omega_rps * 1e9) * 4 + 1;  // +1: a piece exists
    key[static_cast<std::size_t>(2 * i + 1)] = std::llround(piece.duration_s / horizon_s * 1e9);
  }
  return key;
}

/// The sample grid of the set: omega = linspace(0, max_omega, omega_samples) (one sample: max),
/// T1, T2 = linspace(0, T, n) (one sample: 0).
struct ArcSampleGrid {
  double horizon_s;
  double max_omega_rps;
  int omega_samples;
  int t1_samples;
  int t2_samples;
};

/// One sample of the grid, with T3 = T - T1 - T2 >= 0.
struct ArcSample {
  int omega_index = 0;
  int t1_index = 0;
  int t2_index = 0;
  double omega_rps = 0.0;
  double t1_s = 0.0;
  double t2_s = 0.0;
  double t3_s = 0.0;
};

/// Sample i of linspace(0, hi, n); a single sample is hi or 0.
inline double arc_linspace(double hi, int n, int i, bool single_is_hi) {
  if (n == 1) return single_is_hi ? hi : 0.0;
  return hi * static_cast<double>(i) / static_cast<double>(n - 1);
}

/// Appends the group of A1 turn rate first_sign * omega (sample omega_index) to `tree`: a node per
/// T1 sample, a leaf per T2 sample with T3 >= -1e-9 T. add(sample, controls) is called for every
/// leaf with a non-empty canonical control sequence and returns the leaf's trajectory index, or
/// -1 for a duplicate.
template <typename AddTrajectory>
void add_tree_group(ArcPrefixTree& tree, const ArcSampleGrid& grid, double first_sign, int omega_index,
                    AddTrajectory& add) {
  const double horizon = grid.horizon_s;
  const double min_duration = 1e-9 * horizon;
  ArcSample sample;
  sample.omega_index = omega_index;
  sample.omega_rps = arc_linspace(grid.max_omega_rps, grid.omega_samples, omega_index, true);
  ArcTreeGroup group;
  group.omega1_rps = first_sign * sample.omega_rps;
  group.first_node = static_cast<int>(tree.nodes.size());
  for (sample.t1_index = 0; sample.t1_index < grid.t1_samples; ++sample.t1_index) {
    sample.t1_s = arc_linspace(horizon, grid.t1_samples, sample.t1_index, false);
    if (horizon - sample.t1_s < -min_duration) continue;
    ArcTreeNode node;
    node.t1_s = sample.t1_s;
    node.first_leaf = static_cast<int>(tree.leaves.size());
    for (sample.t2_index = 0; sample.t2_index < grid.t2_samples; ++sample.t2_index) {
      sample.t2_s = arc_linspace(horizon, grid.t2_samples, sample.t2_index, false);
      const double t3 = horizon - sample.t1_s - sample.t2_s;
      if (t3 < -min_duration) continue;
      sample.t3_s = std::max(0.0, t3);
      ArcTreeLeaf leaf;
      leaf.t2_s = sample.t2_s;
      leaf.t3_s = sample.t3_s;
      const ArcControlSequence controls =
          canonical_controls(group.omega1_rps, sample.t1_s, sample.t2_s, sample.t3_s, min_duration);
      if (controls.count > 0) leaf.trajectory = add(sample, controls);
      tree.leaves.push_back(leaf);
      ++node.leaf_count;
    }
    tree.nodes.push_back(node);
    ++group.node_count;
  }
  count_tree_members(tree, group);
  tree.groups.push_back(group);
}

}  // namespace offroad::detail
