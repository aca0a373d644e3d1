#pragma once
/// \file
/// `WarthogVlp32cOpenLoopPipeline`: WarthogVlp32cPipeline's components and parameters on recorded
/// poses (OpenLoopPipeline): the replay of a real drive with the paper's robot. The map is in the
/// world frame of the recording.

#include <utility>

#include "offroad/compose/open_loop_pipeline.hpp"
#include "offroad/presets/warthog_vlp32c/pipeline.hpp"

namespace offroad {

/// The paper's Warthog + VLP-32C loop on recorded poses (see OpenLoopPipeline for the calls);
/// `params.pipeline.map_frame` is set to kWorld.
class WarthogVlp32cOpenLoopPipeline : public OpenLoopPipeline<WarthogTerrainMapper> {
 public:
  explicit WarthogVlp32cOpenLoopPipeline(const WarthogVlp32cPipelineParams& params = warthog_vlp32c_pipeline_params())
      : OpenLoopPipeline<WarthogTerrainMapper>(world_frame(detail::validated(params).pipeline), std::in_place,
                                               params.mapper, SlopeLimitedCost(params.cost_params())) {}
};

}  // namespace offroad
