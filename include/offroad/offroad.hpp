#pragma once
/// \file
/// Umbrella header: the whole library. Prefer the component headers in your own translation
/// units; this one is for quick starts and for checking that every header compiles together.

#include "offroad/core/assert.hpp"
#include "offroad/core/error.hpp"
#include "offroad/core/grid_geometry.hpp"
#include "offroad/core/grid_view.hpp"
#include "offroad/core/math.hpp"
#include "offroad/core/pose2.hpp"
#include "offroad/costmap/cost_map.hpp"
#include "offroad/costmap/default_cost.hpp"
#include "offroad/costmap/inflation.hpp"
#include "offroad/filters/distance_transform.hpp"
#include "offroad/filters/gradient.hpp"
#include "offroad/filters/normalized_convolution.hpp"
#include "offroad/version.hpp"
