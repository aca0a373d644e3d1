#pragma once
/// \file
/// Procedural ground for the simulated worlds: smooth hills (a sum of plane waves), roughness
/// (value noise) and explicit Gaussian mounds, sampled on a fine grid from a seed.

#include <cmath>
#include <cstdint>
#include <vector>

#include "offroad/core/error.hpp"
#include "offroad/core/grid_geometry.hpp"
#include "offroad/core/math.hpp"
#include "offroad/sim/sim_random.hpp"

namespace offroad::sim {

/// A Gaussian bump h * exp(-r^2 / (2 sigma^2)) (negative height: a pit). Its steepest slope is
/// h / sigma * exp(-1/2) at r = sigma.
struct Mound {
  double x_m = 0.0;
  double y_m = 0.0;
  double height_m = 1.0;
  double sigma_m = 3.0;
};

/// Parameters of generate_height_field().
struct HeightFieldParams {
  /// Standard deviation of the smooth hills (0: flat).
  double hill_amplitude_m = 0.3;
  /// Mean wavelength of the hills.
  double hill_wavelength_m = 30.0;
  /// Number of plane waves summed for the hills.
  int hill_waves = 6;
  /// Peak amplitude of the small-scale roughness (0: smooth).
  double roughness_amplitude_m = 0.03;
  /// Lattice spacing of the roughness noise.
  double roughness_wavelength_m = 0.8;
  std::vector<Mound> mounds;
  std::uint64_t seed = 1;

  void validate() const {
    require(hill_amplitude_m >= 0.0 && std::isfinite(hill_amplitude_m), "hill_amplitude_m", "must be >= 0");
    require(hill_wavelength_m > 0.0, "hill_wavelength_m", "must be > 0");
    require(hill_waves >= 0, "hill_waves", "must be >= 0");
    require(roughness_amplitude_m >= 0.0 && std::isfinite(roughness_amplitude_m), "roughness_amplitude_m",
            "must be >= 0");
    require(roughness_wavelength_m > 0.0, "roughness_wavelength_m", "must be > 0");
    for (const auto& m : mounds) require(m.sigma_m > 0.0 && std::isfinite(m.height_m), "mounds", "sigma_m must be > 0");
  }
};

/// Heights at the grid corners: element (iy, ix) is the ground height at world
/// (origin_x_m + ix * res, origin_y_m + iy * res), the layout TerrainWorld takes.
inline GridArray<float> generate_height_field(const HeightFieldParams& params, const GridGeometry& nodes) {
  params.validate();
  require(nodes.width >= 2 && nodes.height >= 2, "nodes", "need at least 2 x 2 height samples");
  SimRandom rng(params.seed);
  struct Wave {
    double kx, ky, phase, amplitude;
  };
  std::vector<Wave> waves;
  const double per_wave = params.hill_waves > 0 ? params.hill_amplitude_m * std::sqrt(2.0 / params.hill_waves) : 0.0;
  for (int i = 0; i < params.hill_waves; ++i) {
    const double heading = rng.uniform(0.0, 2.0 * kPi<double>);
    const double wavelength = params.hill_wavelength_m * rng.uniform(0.6, 1.4);
    const double k = 2.0 * kPi<double> / wavelength;
    waves.push_back({k * std::cos(heading), k * std::sin(heading), rng.uniform(0.0, 2.0 * kPi<double>), per_wave});
  }
  const std::uint64_t noise_seed = rng.next();
  // Value noise: a hashed random value per lattice point, blended with smoothstep weights.
  const auto lattice = [noise_seed](std::int64_t i, std::int64_t j) {
    std::uint64_t h = noise_seed ^ (static_cast<std::uint64_t>(i) * 0x9e3779b97f4a7c15ULL) ^
                      (static_cast<std::uint64_t>(j) * 0xc2b2ae3d27d4eb4fULL);
    h ^= h >> 33;
    h *= 0xff51afd7ed558ccdULL;
    h ^= h >> 33;
    h *= 0xc4ceb9fe1a85ec53ULL;
    h ^= h >> 33;
    return static_cast<double>(h >> 11) * 0x1.0p-53 * 2.0 - 1.0;
  };
  const auto smooth = [](double f) { return f * f * (3.0 - 2.0 * f); };

  GridArray<float> heights(nodes.height, nodes.width);
  const double res = nodes.resolution_m;
  for (int iy = 0; iy < nodes.height; ++iy) {
    const double y = nodes.origin_y_m() + iy * res;
    for (int ix = 0; ix < nodes.width; ++ix) {
      const double x = nodes.origin_x_m() + ix * res;
      double h = 0.0;
      for (const auto& w : waves) h += w.amplitude * std::cos(w.kx * x + w.ky * y + w.phase);
      if (params.roughness_amplitude_m > 0.0) {
        const double u = x / params.roughness_wavelength_m, v = y / params.roughness_wavelength_m;
        const auto i0 = floor_to_int<std::int64_t>(u), j0 = floor_to_int<std::int64_t>(v);
        const double fu = smooth(u - static_cast<double>(i0)), fv = smooth(v - static_cast<double>(j0));
        const double n0 = lattice(i0, j0) + fu * (lattice(i0 + 1, j0) - lattice(i0, j0));
        const double n1 = lattice(i0, j0 + 1) + fu * (lattice(i0 + 1, j0 + 1) - lattice(i0, j0 + 1));
        h += params.roughness_amplitude_m * (n0 + fv * (n1 - n0));
      }
      for (const auto& m : params.mounds) {
        const double r2 = square(x - m.x_m) + square(y - m.y_m);
        h += m.height_m * std::exp(-r2 / (2.0 * m.sigma_m * m.sigma_m));
      }
      heights(iy, ix) = static_cast<float>(h);
    }
  }
  return heights;
}

}  // namespace offroad::sim
