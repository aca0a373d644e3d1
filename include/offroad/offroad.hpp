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
#include "offroad/hardware/warthog_vlp32c.hpp"
#include "offroad/sim/height_field.hpp"
#include "offroad/sim/lidar_simulator.hpp"
#include "offroad/sim/obstacle.hpp"
#include "offroad/sim/scenario.hpp"
#include "offroad/sim/sim_random.hpp"
#include "offroad/sim/terrain_world.hpp"
#include "offroad/sim/vehicle_simulator.hpp"
#include "offroad/version.hpp"
