<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>pcl_mchmm</name>
  <version>0.1.0</version>
  <description>
    MC-HMM local generative shape descriptors (Castellani, Cristani, Murino, TPAMI 2011) for the Point Cloud
    Library: mesh saliency keypoints, geodesic rings, circular Gaussian HMMs, a pcl::Feature, probabilistic
    correspondence estimation and a rigid RANSAC rejector.
  </description>
  <maintainer email="pcl-mchmm@users.noreply.github.com">pcl_mchmm maintainers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>cmake</buildtool_depend>

  <depend>libpcl-all-dev</depend>
  <depend>eigen</depend>
  <depend>boost</depend>

  <test_depend>gtest</test_depend>

  <export>
    <build_type>cmake</build_type>
  </export>
</package>
