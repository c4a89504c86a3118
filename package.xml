<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>pcl_mchmm</name>
  <version>0.2.0</version>
  <description>
    MC-HMM local generative shape descriptors (Castellani, Cristani, Murino, TPAMI 2011) for the Point Cloud
    Library: mesh saliency keypoints, geodesic rings, circular Gaussian HMMs, a pcl::Feature, probabilistic
    correspondence estimation and a rigid RANSAC rejector, with command-line apps.
  </description>
  <maintainer email="pcl-mchmm@users.noreply.github.com">pcl_mchmm maintainers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>cmake</buildtool_depend>
  <buildtool_depend>pkg-config</buildtool_depend>

  <!-- Library and apps: PCL 1.13 (with its VTK and OpenMP), Eigen, Boost.Program_options, nlohmann-json,
       tinyobjloader (OBJ files). -->
  <depend>libpcl-all-dev</depend>
  <depend>eigen</depend>
  <depend>boost</depend>
  <build_depend>nlohmann-json-dev</build_depend>
  <depend>tinyobjloader</depend>
  <!-- The apps' plots (PNG curves and heat maps) run gnuplot. -->
  <exec_depend>gnuplot</exec_depend>

  <test_depend>gtest</test_depend>
  <test_depend>libxml2-utils</test_depend>
  <test_depend>xvfb</test_depend>
  <!-- Optional: the multi-view benchmark's Open3D baseline (Debian libopen3d-dev). -->
  <test_depend>open3d</test_depend>
  <!-- Optional: the benchmarks are built when Google Benchmark is found. -->
  <test_depend>benchmark</test_depend>

  <export>
    <build_type>cmake</build_type>
  </export>
</package>
