#pragma once
/// \file
/// The Warthog / VLP-32C preset read from a parameter file (docs/params.md,
/// examples/params/warthog_vlp32c.params): the `[mapper]` section binds TerrainMapperParams
/// (nested as `grid.`, `rasterizer.`, `fill.`, `cost.`, `cost_map.`) plus the preset's
/// `lethal_slope` and `lethal_obstacles`; the other sections are PipelineParams'
/// (presets/warthog_vlp32c/pipeline_params_file.hpp). A file sets only what it names: every other field keeps
/// the value of the base preset. `cost_map.inflation.resolution_m` is not bound (TerrainMapper
/// overwrites it with `grid.resolution_m`).

#include <string>
#include <string_view>

#include "offroad/compose/terrain_mapper.hpp"
#include "offroad/io/params_binding.hpp"
#include "offroad/io/params_reader.hpp"
#include "offroad/presets/warthog_vlp32c/pipeline.hpp"
#include "offroad/presets/warthog_vlp32c/pipeline_params_file.hpp"

namespace offroad {

/// Adds the `[mapper]` section (`w.mapper` and the Warthog cost extras `lethal_slope`,
/// `lethal_obstacles`) to `b`.
inline void bind_warthog_mapper_params(ParamsBinding& b, WarthogVlp32cPipelineParams& w) {
  constexpr ParamsNumber kInf = ParamsNumber::kInfAllowed;
  TerrainMapperParams& m = w.mapper;
  const std::string s = "mapper";
  b.add(s, "grid.size_cells", m.grid.size_cells);
  b.add(s, "grid.resolution_m", m.grid.resolution_m);
  b.add(s, "grid.roi_size_cells", m.grid.roi_size_cells);
  b.add(s, "scans", m.scans);
  b.add(s, "rasterizer.roi_radius_m", m.rasterizer.roi_radius_m);
  b.add(s, "rasterizer.obstacle_threshold_m", m.rasterizer.obstacle_threshold_m);
  b.add(s, "rasterizer.max_abs_coordinate_m", m.rasterizer.max_abs_coordinate_m);
  b.add(s, "fill.sigma_cells", m.fill.sigma_cells);
  b.add(s, "fill.radius_cells", m.fill.radius_cells);
  b.add(s, "fill.min_support", m.fill.min_support);
  b.add(s, "fill.observed_min_certainty", m.fill.observed_min_certainty);
  b.add(s, "cost.slope_weight", m.cost.slope_weight);
  b.add(s, "cost.uncertainty_weight", m.cost.uncertainty_weight);
  b.add(s, "cost.obstacle_cost", m.cost.obstacle_cost);
  b.add(s, "cost.obstacle_step_height_m", m.cost.obstacle_step_height_m);
  b.add(s, "cost.lethal_step_height_m", m.cost.lethal_step_height_m, kInf);
  b.add(s, "cost.unknown_cost", m.cost.unknown_cost, kInf);
  b.add(s, "cost_map.inflate", m.cost_map.inflate);
  b.add(s, "cost_map.inflation.robot_radius_m", m.cost_map.inflation.robot_radius_m);
  b.add(s, "cost_map.inflation.obstacle_min_cost", m.cost_map.inflation.obstacle_min_cost, kInf);
  b.add(s, "cost_map.inflation.inflated_cost", m.cost_map.inflation.inflated_cost);
  b.add(s, "cost_map.inflation.decay_distance_m", m.cost_map.inflation.decay_distance_m);
  b.add(s, "cost_map.inflation.decay_rate_per_m", m.cost_map.inflation.decay_rate_per_m);
  b.add(s, "obstacle_fraction", m.obstacle_fraction);
  b.add(s, "rise_edge_m", m.rise_edge_m, kInf);
  b.add(s, "min_push_distance_m", m.min_push_distance_m);
  b.add(s, "max_replacements", m.max_replacements);
  b.add(s, "lethal_memory_radius_m", m.lethal_memory_radius_m);
  b.add(s, "lethal_slope", w.lethal_slope, kInf);
  b.add(s, "lethal_obstacles", w.lethal_obstacles);
  b.add_check(s, [&w] {
    w.mapper.validate();
    w.cost_params().validate();
  });
}

/// Every section of the Warthog preset, bound to `w`.
inline void bind_warthog_vlp32c_params(ParamsBinding& b, WarthogVlp32cPipelineParams& w) {
  bind_warthog_mapper_params(b, w);
  bind_pipeline_params(b, w.pipeline);
}

/// `file` applied to a copy of `base`, validated. Throws ParseError naming the file and line.
inline WarthogVlp32cPipelineParams apply_warthog_vlp32c_params_file(
    const ParamsFile& file, const WarthogVlp32cPipelineParams& base = warthog_vlp32c_pipeline_params()) {
  WarthogVlp32cPipelineParams w = base;
  ParamsBinding b;
  bind_warthog_vlp32c_params(b, w);
  b.apply(file);
  sync_sampler_speed(w.pipeline);
  b.validate(file);
  return w;
}

/// Reads `path` (ParamsFile::read) and applies it to `base`.
inline WarthogVlp32cPipelineParams read_warthog_vlp32c_params(
    const std::string& path, const WarthogVlp32cPipelineParams& base = warthog_vlp32c_pipeline_params()) {
  return apply_warthog_vlp32c_params_file(ParamsFile::read(path), base);
}

/// The preset `w` as a parameter file (every bound field, no comments).
inline std::string warthog_vlp32c_params_text(WarthogVlp32cPipelineParams w) {
  ParamsBinding b;
  bind_warthog_vlp32c_params(b, w);
  return b.to_text();
}

}  // namespace offroad
