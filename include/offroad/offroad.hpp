#pragma once
/// \file
/// Umbrella header: the whole library. Prefer the component headers in your own translation
/// units; this one is for quick starts and for checking that every header compiles together.

#include "offroad/control/diff_drive.hpp"
#include "offroad/control/diff_drive_cost.hpp"
#include "offroad/control/diff_drive_tracker.hpp"
#include "offroad/control/ilqr.hpp"
#include "offroad/core/assert.hpp"
#include "offroad/core/error.hpp"
#include "offroad/core/grid_geometry.hpp"
#include "offroad/core/grid_view.hpp"
#include "offroad/core/math.hpp"
#include "offroad/core/pose2.hpp"
#include "offroad/version.hpp"
