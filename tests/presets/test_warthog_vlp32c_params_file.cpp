// The Warthog preset through a parameter file: the documented example file is exactly the preset
// (every bound field, every value), a file changes only what it names, and malformed or invalid
// settings are ParseErrors naming the file, the line and the field.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "offroad/core/error.hpp"
#include "offroad/io/params_binding.hpp"
#include "offroad/io/params_reader.hpp"
#include "offroad/presets/warthog_vlp32c/params_file.hpp"
#include "offroad/presets/warthog_vlp32c/pipeline.hpp"

namespace {

using offroad::ParamsBinding;
using offroad::ParamsFile;
using offroad::ParseError;
using offroad::WarthogVlp32cPipelineParams;

const std::string kExample = std::string(OFFROAD_SOURCE_DIR) + "/examples/params/warthog_vlp32c.params";

/// Every bound field of `w` as "section key = value" lines (the binding's own formatting).
std::vector<std::string> values_of(WarthogVlp32cPipelineParams w) {
  ParamsBinding b;
  offroad::bind_warthog_vlp32c_params(b, w);
  std::vector<std::string> out;
  for (const auto& s : b.slots()) out.push_back(s.section + " " + s.key + " = " + s.get());
  return out;
}

WarthogVlp32cPipelineParams apply(const std::string& text) {
  return offroad::apply_warthog_vlp32c_params_file(ParamsFile::parse(text, "w.params"));
}

std::string error_of(const std::string& text) {
  try {
    apply(text);
  } catch (const ParseError& e) {
    return e.what();
  }
  return "";
}

TEST(WarthogParamsFile, TheExampleFileIsThePresetAndNamesEveryField) {
  const ParamsFile f = ParamsFile::read(kExample);
  // Every bound key appears in the example file once (the parser rejects duplicates) ...
  WarthogVlp32cPipelineParams preset = offroad::warthog_vlp32c_pipeline_params();
  ParamsBinding b;
  offroad::bind_warthog_vlp32c_params(b, preset);
  std::set<std::pair<std::string, std::string>> in_file;
  for (const auto& e : f.entries()) in_file.insert({e.section, e.key});
  for (const auto& s : b.slots()) EXPECT_TRUE(in_file.count({s.section, s.key})) << s.section << " " << s.key;
  EXPECT_EQ(in_file.size(), b.slots().size());
  EXPECT_GT(b.slots().size(), 100u);
  // ... and applying it to a preset whose every bound field differs gives the preset back.
  WarthogVlp32cPipelineParams scrambled = offroad::warthog_vlp32c_pipeline_params(4.0);
  scrambled.mapper.grid.size_cells = 64;
  scrambled.mapper.cost_map.inflation.robot_radius_m = 0.1;
  scrambled.pipeline.astar.heuristic = offroad::AStarHeuristic::kZero;
  scrambled.pipeline.map_frame = offroad::PipelineMapFrame::kWorld;
  scrambled.pipeline.tracker.solver.max_iterations = 3;
  scrambled.pipeline.fusion.gps_antenna_offset_m = Eigen::Vector2d(1.0, 2.0);
  scrambled.pipeline.base_from_sensor = Eigen::Isometry3d::Identity();
  const WarthogVlp32cPipelineParams read = offroad::apply_warthog_vlp32c_params_file(f, scrambled);
  EXPECT_EQ(values_of(read), values_of(offroad::warthog_vlp32c_pipeline_params()));
  EXPECT_EQ(read.pipeline.base_from_sensor.matrix(),
            offroad::warthog_vlp32c_pipeline_params().pipeline.base_from_sensor.matrix());
  // And the generated text (offroad_demo --print-params) reads back to the same values.
  EXPECT_EQ(values_of(apply(offroad::warthog_vlp32c_params_text(read))), values_of(read));
  offroad::WarthogVlp32cPipeline pipeline(read);  // and it constructs
  EXPECT_EQ(pipeline.params().speed_mps, 3.0);
}

TEST(WarthogParamsFile, EmptyFileIsThePreset) {
  EXPECT_EQ(values_of(apply("")), values_of(offroad::warthog_vlp32c_pipeline_params()));
  EXPECT_EQ(values_of(apply("# nothing\r\n\r\n[astar]\r\n")), values_of(offroad::warthog_vlp32c_pipeline_params()));
}

TEST(WarthogParamsFile, AFileChangesOnlyWhatItNames) {
  const WarthogVlp32cPipelineParams w = apply(
      "[mapper]\ngrid.size_cells = 256\ncost_map.inflation.robot_radius_m = 0.8\nlethal_slope = inf\r\n"
      "[astar]\nheuristic = octile\nmax_expansions = 0\n[tracker]\nsolver.max_iterations = 5\n"
      "[fusion]\ngps_antenna_offset_m = 0.25, -0.1\n[pipeline]\ncontroller = pure_pursuit\nspeed_mps = 4\n"
      "map_frame = world\n"
      "base_from_sensor = 0 -1 0 0.5  1 0 0 0  0 0 1 1.5\n");
  EXPECT_EQ(w.mapper.grid.size_cells, 256);
  EXPECT_EQ(w.mapper.cost_map.inflation.robot_radius_m, 0.8);
  EXPECT_TRUE(std::isinf(w.lethal_slope));
  EXPECT_EQ(w.pipeline.astar.heuristic, offroad::AStarHeuristic::kOctile);
  EXPECT_EQ(w.pipeline.astar.max_expansions, 0u);
  EXPECT_EQ(w.pipeline.tracker.solver.max_iterations, 5);
  EXPECT_EQ(w.pipeline.fusion.gps_antenna_offset_m, Eigen::Vector2d(0.25, -0.1));
  EXPECT_EQ(w.pipeline.controller, offroad::PipelineController::kPurePursuit);
  EXPECT_EQ(w.pipeline.map_frame, offroad::PipelineMapFrame::kWorld);
  EXPECT_EQ(w.pipeline.speed_mps, 4.0);
  EXPECT_EQ(w.pipeline.base_from_sensor.translation(), Eigen::Vector3d(0.5, 0.0, 1.5));
  EXPECT_EQ(w.pipeline.base_from_sensor.linear()(0, 1), -1.0);
  // Everything else is the preset's.
  const auto got = values_of(w);
  const auto preset = values_of(offroad::warthog_vlp32c_pipeline_params());
  ASSERT_EQ(got.size(), preset.size());
  int changed = 0;
  for (std::size_t i = 0; i < got.size(); ++i) changed += got[i] != preset[i] ? 1 : 0;
  EXPECT_EQ(changed, 11);  // the eleven keys the file names
}

TEST(WarthogParamsFile, ValidateCatchesOutOfRangeValuesWithFieldAndLine) {
  // Each value parses; the component's validate() rejects it; the error names the line and field.
  const std::pair<std::string, std::string> cases[] = {
      {"[mapper]\n\ngrid.resolution_m = 0\n", "w.params:3: [mapper] invalid parameter 'resolution_m'"},
      {"[mapper]\ngrid.roi_size_cells = 600\n", "w.params:2: [mapper] invalid parameter 'roi_size_cells'"},
      {"[mapper]\nscans = 0\n", "w.params:2: [mapper] invalid parameter 'scans'"},
      {"[mapper]\nlethal_slope = -1\n", "w.params:2: [mapper] invalid parameter 'lethal_slope'"},
      {"[mapper]\ncost_map.inflation.robot_radius_m = 100\n",
       "w.params:2: [mapper] invalid parameter 'robot_radius_m'"},
      {"[sampler]\nomega_samples = 0\n", "w.params:2: [sampler] invalid parameter 'omega_samples'"},
      {"[sampler]\nt2_samples = 0\n", "w.params:2: [sampler] invalid parameter 't2_samples'"},
      {"[astar]\ndistance_weight = 0\n", "w.params:2: [astar] invalid parameter 'distance_weight'"},
      {"[tracker]\nsolver.line_search_factor = 1\n", "w.params:2: [tracker] invalid parameter 'line_search_factor'"},
      {"[tracker]\nvehicle.min_speed_mps = 1\n", "w.params:2: [tracker] invalid parameter 'min_speed_mps'"},
      {"[fusion]\nhistory_size = 1\n", "w.params:2: [fusion] invalid parameter 'history_size'"},
      {"[pipeline]\nastar_rate_hz = 0\n", "w.params:2: [pipeline] invalid parameter 'astar_rate_hz'"},
      {"[pipeline]\nspeed_mps = 9\n", "w.params:2: [pipeline] invalid parameter 'speed_mps'"},
      // A default made invalid by another setting: the field is named, no line.
      {"[sampler]\nmax_speed_mps = 2\n", "w.params: [pipeline] invalid parameter 'speed_mps'"},
  };
  for (const auto& [text, want] : cases) {
    const std::string got = error_of(text);
    EXPECT_EQ(got.rfind(want, 0), 0u) << "got: " << got << "\nwant: " << want;
  }
}

TEST(WarthogParamsFile, ASlowerVehicleLowersBothSpeeds) {
  // The sampler runs at [pipeline] speed_mps: lowering V_max with it must validate.
  const WarthogVlp32cPipelineParams w = apply("[sampler]\nmax_speed_mps = 2\n[pipeline]\nspeed_mps = 1.5\n");
  EXPECT_EQ(w.pipeline.sampler.max_speed_mps, 2.0);
  EXPECT_EQ(w.pipeline.sampler.speed_mps, 1.5);
  offroad::WarthogVlp32cPipeline pipeline(w);
  EXPECT_EQ(pipeline.sampler().speed_mps(), 1.5);
}

TEST(WarthogParamsFile, NonFiniteValuesAreRejectedWhereTheFieldMustBeFinite) {
  EXPECT_NE(error_of("[mapper]\ngrid.resolution_m = inf\n")
                .find("w.params:2: 'grid.resolution_m' in [mapper]: 'inf' must be finite"),
            std::string::npos);
  EXPECT_NE(error_of("[pipeline]\nspeed_mps = nan\n").find("w.params:2:"), std::string::npos);
  EXPECT_NE(error_of("[fusion]\ngps_antenna_offset_m = 0 inf\n").find("must be finite"), std::string::npos);
  EXPECT_NE(error_of("[fusion]\ngps_gate_chi2 = nan\n").find("NaN"), std::string::npos);
  // Where infinity means "no limit" it is accepted.
  EXPECT_TRUE(std::isinf(apply("[fusion]\ngps_gate_chi2 = inf\n").pipeline.fusion.gps_gate_chi2));
  EXPECT_TRUE(std::isinf(apply("[astar]\nmax_start_escape_m = inf\n").pipeline.astar.max_start_escape_m));
  // A matrix that is not a rotation.
  EXPECT_NE(error_of("[pipeline]\nbase_from_sensor = 2 0 0 0  0 1 0 0  0 0 1 0\n").find("not a rotation"),
            std::string::npos);
  EXPECT_NE(error_of("[pipeline]\nbase_from_sensor = 1 0 0\n").find("expected 12 numbers, got 3"), std::string::npos);
}

TEST(WarthogParamsFile, UnknownSectionsAndKeysAreErrors) {
  EXPECT_EQ(error_of("[mapper]\nscans = 5\n[mapping]\n").rfind("w.params:3: unknown section [mapping]", 0), 0u);
  EXPECT_EQ(error_of("[mapper]\ngrid.size = 5\n").rfind("w.params:2: unknown key 'grid.size' in [mapper]", 0), 0u);
  // Fields the pipeline overwrites are not settable (they would be silently ignored).
  EXPECT_NE(error_of("[sampler]\nspeed_mps = 2\n").find("unknown key 'speed_mps' in [sampler]"), std::string::npos);
  EXPECT_NE(error_of("[tracker]\nvehicle.dt_s = 0.1\n").find("unknown key"), std::string::npos);
}

}  // namespace
