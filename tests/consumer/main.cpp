// Includes the whole library through the umbrella header and exercises a little of it, so a
// consumer build proves that the installed or fetched headers, Eigen and the version file resolve.
#include <offroad/offroad.hpp>

#include <cstdio>

int main() {
  const auto view = offroad::GridGeometry::centred_on(1.0, 2.0, 64, 0.25);
  const Eigen::Vector2i cell = view.cell_of(1.0, 2.0);
  if (cell.x() != 32 || cell.y() != 32) {
    std::fprintf(stderr, "unexpected cell (%d, %d)\n", cell.x(), cell.y());
    return 1;
  }
  std::printf("consumer built against offroad %s\n", OFFROAD_VERSION_STRING);
  return 0;
}
