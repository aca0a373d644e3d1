#pragma once
/// \file
/// Scoring the sampler's prefix tree depth first (not API: included only from planning/).

#include <algorithm>
#include <cstddef>
#include <limits>

#include "offroad/core/math.hpp"
#include "offroad/planning/detail/arc_cell_walk.hpp"
#include "offroad/planning/detail/arc_prefix_tree.hpp"
#include "offroad/planning/detail/arc_scratch.hpp"

namespace offroad::detail {

/// Walks every (family, omega) group of an ArcPrefixTree depth first with one ArcMarkVisitor, so
/// each shared prefix (A1 up to a node, then the straight up to a leaf) is walked once while
/// "each cell once" stays exact along every root-to-leaf path. A lethal cell on a prefix rejects
/// every trajectory below it at once; a leaf whose prefix sum plus non-map cost exceeds the
/// bound is pruned without walking its A3.
///
/// The seeds (scores.scored) are skipped; lethal and pruned trajectories are recorded in
/// `scores`; complete(i, map_sum) receives each trajectory walked to its end (a template
/// parameter, so no virtual call per trajectory), and may lower scores.bound.
template <typename Visitor, typename Complete>
class ArcTreeWalk {
 public:
  ArcTreeWalk(const ArcPrefixTree& tree, const ArcCellFrame& frame, double speed_mps, Visitor& visitor,
              ArcTrajectoryScores& scores, Complete& complete)
      : tree_(tree), frame_(frame), speed_mps_(speed_mps), visitor_(visitor), scores_(scores), complete_(complete) {}

  void run() {
    const double start_u = frame_.u(0.0, 0.0);
    const double start_v = frame_.v(0.0, 0.0);
    for (const ArcTreeGroup& group : tree_.groups) {
      if (group.members == 0) continue;
      walk_group(group, start_u, start_v);
    }
    visitor_.unwind(0);
  }

 private:
  static constexpr double kInfinity = std::numeric_limits<double>::infinity();

  // A1 node by node; below each node, its straights and last arcs.
  void walk_group(const ArcTreeGroup& group, double start_u, double start_v) {
    visitor_.unwind(0);
    visitor_.sum = 0.0;
    visitor_.bound = kInfinity;
    visitor_.lethal = false;
    if (!visitor_(floor_to_int(start_u), floor_to_int(start_v))) {
      reject_nodes_from(group, 0, 0.0);
      return;
    }
    for (int k = 0; k < group.node_count; ++k) {
      const ArcTreeNode& node = tree_.node(group, k);
      if (node.members_from == 0) break;
      if (k > 0) {
        const ArcTreeNode& previous = tree_.node(group, k - 1);
        double stop_cells = 0.0;
        if (!walk_piece(frame_, previous.pose.x, previous.pose.y, node.pose.x, node.pose.y, group.omega1_rps == 0.0,
                        group.center_x_m, group.center_y_m, group.radius_m, previous.angle_rad,
                        group.omega1_rps * (node.t1_s - previous.t1_s), visitor_, &stop_cells)) {
          reject_nodes_from(
              group, k,
              previous.distance_m + std::min(stop_cells * frame_.resolution_m, node.distance_m - previous.distance_m));
          return;
        }
      }
      const int top = visitor_.top;
      const double sum = visitor_.sum;
      walk_node(node);
      visitor_.unwind(top);
      visitor_.sum = sum;
      visitor_.lethal = false;
    }
  }

  // The straight from `node` leaf by leaf; from each leaf its last arc.
  void walk_node(const ArcTreeNode& node) {
    for (int j = 0; j < node.leaf_count; ++j) {
      const ArcTreeLeaf& leaf = tree_.leaf(node, j);
      if (leaf.members_from == 0) break;
      if (j > 0) {
        const ArcTreeLeaf& previous = tree_.leaf(node, j - 1);
        double stop_cells = 0.0;
        if (!walk_line(frame_.u(previous.start.x, previous.start.y), frame_.v(previous.start.x, previous.start.y),
                       frame_.u(leaf.start.x, leaf.start.y), frame_.v(leaf.start.x, leaf.start.y), visitor_,
                       &stop_cells)) {
          reject_leaves_from(
              node, j,
              previous.distance_m + std::min(stop_cells * frame_.resolution_m, leaf.distance_m - previous.distance_m));
          return;
        }
      }
      if (leaf.trajectory < 0) continue;
      const auto i = static_cast<std::size_t>(leaf.trajectory);
      if (scores_.scored[i] != 0) continue;
      const double non_map = scores_.non_map_cost[i];
      if (non_map + visitor_.sum > scores_.bound) {
        ++scores_.pruned;
        continue;
      }
      score_last_arc(leaf, i, non_map);
    }
  }

  // A3 of trajectory i from its leaf, bounded by what it may still cost; the visitor is restored
  // to the leaf afterwards.
  void score_last_arc(const ArcTreeLeaf& leaf, std::size_t i, double non_map) {
    const int top = visitor_.top;
    const double sum = visitor_.sum;
    visitor_.bound = scores_.bound - non_map;
    double stop_cells = 0.0;
    const bool completed =
        !(leaf.t3_s > 0.0) || walk_piece(frame_, leaf.start.x, leaf.start.y, leaf.end_x_m, leaf.end_y_m,
                                         leaf.radius_m == 0.0, leaf.center_x_m, leaf.center_y_m, leaf.radius_m,
                                         leaf.angle_rad, leaf.sweep_rad, visitor_, &stop_cells);
    if (completed) {
      complete_(i, visitor_.sum);
    } else if (visitor_.lethal) {
      scores_.reject_lethal(i, leaf.distance_m + std::min(stop_cells * frame_.resolution_m, speed_mps_ * leaf.t3_s),
                            visitor_.sum);
    } else {
      ++scores_.pruned;
    }
    visitor_.unwind(top);
    visitor_.sum = sum;
    visitor_.bound = kInfinity;
    visitor_.lethal = false;
  }

  // Every trajectory below nodes k.. of `group` shares a lethal prefix of free_length_m.
  void reject_nodes_from(const ArcTreeGroup& group, int k, double free_length_m) {
    for (int k2 = k; k2 < group.node_count; ++k2) reject_leaves_from(tree_.node(group, k2), 0, free_length_m);
  }

  void reject_leaves_from(const ArcTreeNode& node, int j, double free_length_m) {
    for (int j2 = j; j2 < node.leaf_count; ++j2) {
      const int trajectory = tree_.leaf(node, j2).trajectory;
      if (trajectory < 0 || scores_.scored[static_cast<std::size_t>(trajectory)] != 0) continue;
      scores_.reject_lethal(static_cast<std::size_t>(trajectory), free_length_m, visitor_.sum);
    }
  }

  const ArcPrefixTree& tree_;
  const ArcCellFrame& frame_;
  double speed_mps_;
  Visitor& visitor_;
  ArcTrajectoryScores& scores_;
  Complete& complete_;
};

/// Scores every trajectory of `tree` that is not a seed (see ArcTreeWalk).
template <typename Visitor, typename Complete>
void walk_prefix_tree(const ArcPrefixTree& tree, const ArcCellFrame& frame, double speed_mps, Visitor& visitor,
                      ArcTrajectoryScores& scores, Complete complete) {
  ArcTreeWalk<Visitor, Complete>(tree, frame, speed_mps, visitor, scores, complete).run();
}

}  // namespace offroad::detail
