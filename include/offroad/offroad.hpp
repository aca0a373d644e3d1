#pragma once
/// \file
/// Umbrella header: the whole library. Prefer the component headers in your own translation
/// units; this one is for quick starts and for checking that every header compiles together.

#include "offroad/core/assert.hpp"
#include "offroad/core/error.hpp"
#include "offroad/core/grid_geometry.hpp"
#include "offroad/core/grid_view.hpp"
#include "offroad/core/math.hpp"
#include "offroad/core/point_access.hpp"
#include "offroad/core/pose2.hpp"
#include "offroad/io/esri_ascii_reader.hpp"
#include "offroad/io/kitti_reader.hpp"
#include "offroad/io/npy_writer.hpp"
#include "offroad/io/pcd_reader.hpp"
#include "offroad/io/point_cloud.hpp"
#include "offroad/planning/arc_segment_sampler.hpp"
#include "offroad/planning/pure_pursuit.hpp"
#include "offroad/grid/circular_map_buffer.hpp"
#include "offroad/grid/grid_index.hpp"
#include "offroad/grid/scan_layers.hpp"
#include "offroad/grid/wrapping_grid_map.hpp"
#include "offroad/mapping/scan_rasterizer.hpp"
#include "offroad/io/movingai.hpp"
#include "offroad/planning/astar_grid.hpp"
#include "offroad/version.hpp"
