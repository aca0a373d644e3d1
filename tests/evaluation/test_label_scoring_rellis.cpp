// LabelScorer on the real labelled RELLIS-3D OS1 frame 000104, mapped by a TerrainMapper<> at the
// identity pose (one scan): the counts equal a brute-force recomputation written here (std::map of
// cells, the local ground by scanning every ground point), and the obstacle cells lie within
// bounds derived from the README's facts (point counts per class, the ground at z = -1.28 m).
// Skipped when the shared data is absent.

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "offroad/compose/terrain_mapper.hpp"
#include "offroad/evaluation/label_scoring.hpp"
#include "offroad/io/kitti_reader.hpp"
#include "offroad/io/label_reader.hpp"
#include "offroad_test_data.hpp"

namespace offroad {
namespace {

std::vector<char> file_bytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::vector<char>(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

/// An independent check of read_semantic_labels: the .label's uint32 per record (low 16 bits the
/// class), dropping the records whose x, y, z are all exactly zero, in step with read_kitti_scan.
std::vector<std::uint16_t> kept_labels(const std::filesystem::path& bin, const std::filesystem::path& label) {
  const std::vector<char> points = file_bytes(bin), labels = file_bytes(label);
  EXPECT_EQ(points.size() / 16, labels.size() / 4);
  std::vector<std::uint16_t> out;
  for (std::size_t i = 0; i < points.size() / 16 && i < labels.size() / 4; ++i) {
    float xyz[3];
    std::memcpy(xyz, points.data() + 16 * i, sizeof xyz);
    if (xyz[0] == 0.0f && xyz[1] == 0.0f && xyz[2] == 0.0f) continue;
    std::uint32_t raw;
    std::memcpy(&raw, labels.data() + 4 * i, sizeof raw);
    out.push_back(static_cast<std::uint16_t>(raw & 0xffffu));
  }
  return out;
}

struct Reference {
  long obstacle = 0, free = 0, lethal_true = 0, lethal_false = 0, flagged_true = 0, flagged_false = 0;
};

/// The definitions of docs/evaluation.md written out directly. `ground_z`: NaN for the local
/// ground (median of every ground point within 2 m), else that constant ground height.
Reference brute_force(const PointCloud& cloud, const std::vector<std::uint16_t>& labels, const TerrainMapper<>& mapper,
                      double ground_z) {
  const LabelClasses classes = LabelClasses::rellis3d();
  const auto in = [](const std::vector<std::uint16_t>& v, std::uint16_t c) {
    return std::find(v.begin(), v.end(), c) != v.end();
  };
  const GridGeometry& g = mapper.geometry();
  std::map<std::pair<int, int>, std::vector<std::size_t>> cells;  // (ix, iy) -> points
  std::vector<std::size_t> ground;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const Eigen::Vector3f p = cloud.xyz(i);
    if (in(classes.ground, labels[i])) ground.push_back(i);
    const Eigen::Vector2i c = g.cell_of(p.x(), p.y());
    if (g.contains(c.x(), c.y()) && g.cell_center(c.x(), c.y()).norm() <= 20.0) cells[{c.x(), c.y()}].push_back(i);
  }
  Reference r;
  for (const auto& [cell, members] : cells) {
    const Eigen::Vector2d centre = g.cell_center(cell.first, cell.second);
    long n_ground = 0, n_obstacle = 0;
    for (const std::size_t i : members) {
      n_ground += in(classes.ground, labels[i]);
      n_obstacle += in(classes.obstacle, labels[i]);
    }
    bool obstacle = false;
    if (n_obstacle >= 2) {
      double floor_z = ground_z;
      if (std::isnan(ground_z)) {
        std::vector<double> zs;
        for (const std::size_t i : ground) {
          const Eigen::Vector3f p = cloud.xyz(i);
          if (std::hypot(p.x() - centre.x(), p.y() - centre.y()) <= 2.0) zs.push_back(p.z());
        }
        std::sort(zs.begin(), zs.end());
        const std::size_t n = zs.size();
        floor_z = n == 0 ? std::nan("") : n % 2 == 1 ? zs[n / 2] : 0.5 * (zs[n / 2 - 1] + zs[n / 2]);
      }
      long band = 0;
      for (const std::size_t i : members) {
        const double h = cloud.xyz(i).z() - floor_z;
        band += in(classes.obstacle, labels[i]) && h >= 0.3 && h <= 2.0;
      }
      obstacle = band >= 2;
    }
    const bool free = !obstacle && 2 * n_ground > static_cast<long>(members.size());
    if (!obstacle && !free) continue;
    const bool lethal = is_lethal(mapper.cost()(cell.second, cell.first));
    const bool flagged = mapper.obstacle_mask()(cell.second, cell.first) != 0;
    (obstacle ? r.obstacle : r.free) += 1;
    (obstacle ? r.lethal_true : r.lethal_false) += lethal;
    (obstacle ? r.flagged_true : r.flagged_false) += flagged;
  }
  return r;
}

TEST(LabelScorerRellis3d, Os1Frame104MatchesTheDefinitionAndTheReadme) {
  OFFROAD_REQUIRE_DATA(bin, "lidar/rellis3d_os1_000104.bin");
  OFFROAD_REQUIRE_DATA(label, "lidar/rellis3d_os1_000104.label");
  const PointCloudRead read = read_kitti_scan(bin.string());
  const std::vector<std::uint16_t> labels = read_semantic_labels(label.string(), read);
  ASSERT_EQ(read.cloud.size(), 77708u);  // README: valid points
  ASSERT_EQ(labels.size(), read.cloud.size());
  ASSERT_EQ(labels, kept_labels(bin, label));

  TerrainMapperParams p;
  p.scans = 1;
  TerrainMapper<> mapper(p);
  const Eigen::Isometry3f identity = Eigen::Isometry3f::Identity();
  mapper.update(read.cloud.points(), identity);
  ASSERT_TRUE(mapper.stats().updated);

  LabelScorer scorer(LabelScoringParams{}, LabelClasses::rellis3d());
  const LabelCounts c =
      scorer.score(read.cloud.points(), labels, identity, mapper.cost_view(),
                   GridView<const std::uint8_t>(mapper.obstacle_mask(), mapper.geometry()), Eigen::Vector2d::Zero());
  std::printf(
      "[ rellis3d ] cells_obstacle=%ld cells_free=%ld no_ground=%ld lethal_recall=%.3f lethal_precision=%.3f "
      "obstacle_recall=%.3f obstacle_precision=%.3f\n",
      c.cells_obstacle, c.cells_free, c.cells_no_ground, c.lethal_recall(), c.lethal_precision(), c.obstacle_recall(),
      c.obstacle_precision());

  const Reference ref = brute_force(read.cloud, labels, mapper, std::nan(""));
  EXPECT_EQ(c.cells_obstacle, ref.obstacle);
  EXPECT_EQ(c.cells_free, ref.free);
  EXPECT_EQ(c.lethal_true, ref.lethal_true);
  EXPECT_EQ(c.lethal_false, ref.lethal_false);
  EXPECT_EQ(c.obstacle_true, ref.flagged_true);
  EXPECT_EQ(c.obstacle_false, ref.flagged_false);

  // README facts: 17872 tree + 1310 person + 595 fence points in the whole scan, 2 per obstacle
  // cell at least. The ground sits near z = -1.28 m: with that constant ground the same rule finds
  // an upper bound in practice, since the local rule also drops the candidate cells with no ground
  // point within 2 m (under the canopy, where the ground is void or bush).
  EXPECT_LE(c.cells_obstacle, (17872 + 1310 + 595) / 2);
  const Reference flat = brute_force(read.cloud, labels, mapper, -1.28);
  std::printf("[ rellis3d ] obstacle cells with the ground at -1.28 m: %ld\n", flat.obstacle);
  EXPECT_LE(c.cells_obstacle, flat.obstacle);
  EXPECT_GE(c.cells_obstacle, flat.obstacle / 4);
  EXPECT_GE(c.cells_obstacle + c.cells_no_ground, flat.obstacle);
  // Grass, concrete, puddle and mud make 39651 points; within 20 m they cover thousands of cells.
  EXPECT_GT(c.cells_free, 1000);
  EXPECT_GT(c.lethal_recall(), 0.0);
  EXPECT_LT(c.lethal_recall(), 1.0);
}

}  // namespace
}  // namespace offroad
