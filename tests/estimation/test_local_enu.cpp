// LocalEnuFrame (WGS-84) against independently computed and published reference values.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <utility>

#include "offroad/estimation/planar_fusion.hpp"

namespace {

using offroad::LocalEnuFrame;

TEST(LocalEnu, EcefOfAxisPointsIsTheEllipsoidGeometry) {
  const double a = 6378137.0;
  const double b = a * (1.0 - 1.0 / 298.257223563);  // WGS-84 semi-minor axis 6356752.3142 m
  EXPECT_NEAR(b, 6356752.3142, 1e-4);
  const Eigen::Vector3d equator = LocalEnuFrame::geodetic_to_ecef(0.0, 0.0, 0.0);
  EXPECT_NEAR(equator.x(), a, 1e-6);
  EXPECT_NEAR(equator.y(), 0.0, 1e-6);
  EXPECT_NEAR(equator.z(), 0.0, 1e-6);
  const Eigen::Vector3d east = LocalEnuFrame::geodetic_to_ecef(0.0, 90.0, 100.0);
  EXPECT_NEAR(east.y(), a + 100.0, 1e-6);
  const Eigen::Vector3d pole = LocalEnuFrame::geodetic_to_ecef(90.0, 0.0, 0.0);
  EXPECT_NEAR(pole.z(), b, 1e-4);
  EXPECT_NEAR(std::hypot(pole.x(), pole.y()), 0.0, 1e-6);
}

TEST(LocalEnu, EcefMatchesPublishedExamples) {
  // The npm package geodetic-to-ecef's documented outputs (WGS-84, height 0).
  const Eigen::Vector3d oakland = LocalEnuFrame::geodetic_to_ecef(37.8043722, -122.2708026, 0.0);
  EXPECT_NEAR(oakland.x(), -2694044.4111565403, 1e-3);
  EXPECT_NEAR(oakland.y(), -4266368.805493665, 1e-3);
  EXPECT_NEAR(oakland.z(), 3888310.602276871, 1e-3);
  const Eigen::Vector3d auckland = LocalEnuFrame::geodetic_to_ecef(-36.867, 174.767, 0.0);
  EXPECT_NEAR(auckland.x(), -5087568.564323121, 1e-3);
  EXPECT_NEAR(auckland.y(), 465959.663344287, 1e-3);
  EXPECT_NEAR(auckland.z(), -3805595.1124150762, 1e-3);
  // MATLAB geodetic2ecef documentation: Paris (48.8562, 2.3508, 67.4 m) -> y = 172.4603 km.
  const Eigen::Vector3d paris = LocalEnuFrame::geodetic_to_ecef(48.8562, 2.3508, 67.4);
  EXPECT_NEAR(paris.y(), 172460.3, 0.05);
  EXPECT_NEAR(paris.x(), 4201.0e3, 50.0);
  EXPECT_NEAR(paris.z(), 4780.1e3, 50.0);
}

TEST(LocalEnu, MatchesThePublishedZermattMatterhornExample) {
  // MATLAB geodetic2enu documentation: the Matterhorn relative to Zermatt on WGS-84 is
  // (-7134.8, -4556.3, 2852.4) m, printed to 0.1 m.
  const LocalEnuFrame zermatt(46.017, 7.750, 1673.0);
  const Eigen::Vector3d enu = zermatt.to_enu(45.976, 7.658, 4531.0);
  EXPECT_NEAR(enu.x(), -7134.8, 0.06);
  EXPECT_NEAR(enu.y(), -4556.3, 0.06);
  EXPECT_NEAR(enu.z(), 2852.4, 0.06);
}

TEST(LocalEnu, SmallDistancesMatchFlatEarthWithTheEllipsoidRadiiOfCurvature) {
  // Within ~100 m, north = M(lat0) dlat and east = N(lat0) cos(lat0) dlon (M meridian, N prime
  // vertical radius of curvature), to within d² / R ≈ 2 mm. Origin: RELLIS campus, Texas.
  const double lat0 = 30.5925, lon0 = -96.3498, h0 = 80.0;
  const LocalEnuFrame frame(lat0, lon0, h0);
  const double a = 6378137.0, f = 1.0 / 298.257223563, e2 = f * (2 - f);
  const double phi = lat0 * offroad::kPi<double> / 180.0;
  const double w = std::sqrt(1 - e2 * std::sin(phi) * std::sin(phi));
  const double N = a / w;
  const double M = a * (1 - e2) / (w * w * w);
  const std::array<std::pair<double, double>, 4> offsets{{{50.0, 0.0}, {0.0, 50.0}, {-70.0, 60.0}, {30.0, -90.0}}};
  for (const auto& [dn, de] : offsets) {
    const double lat = lat0 + (dn / (M + h0)) * 180.0 / offroad::kPi<double>;
    const double lon = lon0 + (de / ((N + h0) * std::cos(phi))) * 180.0 / offroad::kPi<double>;
    const Eigen::Vector3d enu = frame.to_enu(lat, lon, h0);
    EXPECT_NEAR(enu.x(), de, 3e-3) << dn << " " << de;
    EXPECT_NEAR(enu.y(), dn, 3e-3) << dn << " " << de;
    // The tangent plane drops below the ellipsoid by about d² / (2R).
    const double d2 = dn * dn + de * de;
    EXPECT_NEAR(enu.z(), -d2 / (2 * 6.37e6), 2e-4) << dn << " " << de;
  }
  EXPECT_NEAR(frame.to_enu(lat0, lon0, h0 + 12.5).z(), 12.5, 1e-8);  // ECEF differencing: ~1e-9 m
  EXPECT_LE(frame.to_enu(lat0, lon0, h0).norm(), 1e-8);
}

TEST(LocalEnu, RejectsABadOriginAndPropagatesNonFiniteFixes) {
  EXPECT_THROW(LocalEnuFrame(91.0, 0.0, 0.0), offroad::InvalidParameter);
  EXPECT_THROW(LocalEnuFrame(0.0, std::nan(""), 0.0), offroad::InvalidParameter);
  const LocalEnuFrame frame(10.0, 20.0, 0.0);
  EXPECT_FALSE(frame.to_enu(std::nan(""), 20.0, 0.0).allFinite());
}

}  // namespace
