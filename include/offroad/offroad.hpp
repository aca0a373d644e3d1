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
#include "offroad/estimation/ekf.hpp"
#include "offroad/estimation/planar_fusion.hpp"
#include "offroad/version.hpp"
