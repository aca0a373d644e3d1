// The smallest program that uses offroad: prints the version and where a vehicle-centred map
// of the Warthog preset (512 x 512 cells of 0.2 m) sits around a pose.
#include <cstdio>

#include "offroad/offroad.hpp"

int main() {
  const auto view = offroad::GridGeometry::centred_on(12.3, -4.5, 512, 0.2);
  std::printf("offroad %s: a 512x512 map at 0.2 m around (12.3, -4.5) spans x [%.1f, %.1f) y [%.1f, %.1f)\n",
              OFFROAD_VERSION_STRING, view.origin_x_m(), view.origin_x_m() + 512 * 0.2, view.origin_y_m(),
              view.origin_y_m() + 512 * 0.2);
  return 0;
}
