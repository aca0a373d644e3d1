<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>offroad</name>
  <version>0.1.0</version>
  <description>Header-only C++17 local mapping and planning for ground robots in unknown off-road terrain
    (wrapping grid maps, normalized-convolution hole filling, cost maps, A*, arc-segment sampling, EKF, iLQR).</description>
  <maintainer email="maintainers@offroad.invalid">offroad maintainers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>cmake</buildtool_depend>
  <depend>eigen</depend>
  <test_depend>gtest</test_depend>
  <test_depend>benchmark</test_depend>
  <test_depend>libboost-graph-dev</test_depend>
  <test_depend>libpng-dev</test_depend>

  <export>
    <build_type>cmake</build_type>
  </export>
</package>
