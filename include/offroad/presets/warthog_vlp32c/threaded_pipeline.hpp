#pragma once
/// \file
/// `WarthogVlp32cThreadedPipeline`: WarthogVlp32cPipeline with mapping and A* on a thread of their
/// own (ThreadedPipeline): the same components and parameters, the same calls, plus
/// wait_for_mapping() and snapshot(). See docs/threading.md.

#include <utility>

#include "offroad/compose/threaded_pipeline.hpp"
#include "offroad/presets/warthog_vlp32c/pipeline.hpp"

namespace offroad {

/// The paper's Warthog + VLP-32C loop, threaded (see ThreadedPipeline for the calls).
class WarthogVlp32cThreadedPipeline : public ThreadedPipeline<WarthogTerrainMapper> {
 public:
  explicit WarthogVlp32cThreadedPipeline(const WarthogVlp32cPipelineParams& params = warthog_vlp32c_pipeline_params())
      : ThreadedPipeline<WarthogTerrainMapper>(detail::validated(params).pipeline, std::in_place, params.mapper,
                                               SlopeLimitedCost(params.cost_params())) {}
};

}  // namespace offroad
