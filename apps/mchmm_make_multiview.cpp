// mchmm_make_multiview: synthetic turntable scan sets with exact ground truth (issue
// #18 item 4), so that registration defaults can be chosen on many objects, not on the
// bunny alone.
//
// The model is scaled to a physical size and centred; a virtual range scanner (the
// z-buffer pinhole scanner of recognition/scene_generator.h, with its depth noise and
// grazing-angle drop-outs) looks at it from N azimuths around the model's up axis, at
// alternating elevations (as turntable scans plus a few higher views are taken). Each
// view is written in its own camera frame (scanner at the origin, looking along +z) as
// an organized PCD in metres, like a real range image, and the true poses as a Stanford
// .conf (p_world = scan_to_world * p_scan, world = the scaled, centred model).
#include <pcl_mchmm/common/atomic_write.h>
#include <pcl_mchmm/common/data_directory.h>
#include <pcl_mchmm/io/mesh_io.h>
#include <pcl_mchmm/mesh/stanford_conf.h>
#include <pcl_mchmm/recognition/scene_generator.h>

#include <pcl/console/print.h>
#include <pcl/io/pcd_io.h>

#include <Eigen/Geometry>

#include "app_common.h"

#include <cmath>
#include <filesystem>
#include <iostream>
#include <sstream>

using namespace pcl_mchmm;
namespace po = boost::program_options;
namespace fs = std::filesystem;

namespace {

bool
parseList (const std::string& text, std::vector<double>& out)
{
  out.clear();
  std::stringstream ss (text);
  std::string item;
  while (std::getline (ss, item, ',')) {
    char* end = nullptr;
    const double v = std::strtod (item.c_str(), &end);
    if (item.empty() || *end != '\0' || !std::isfinite (v))
      return false;
    out.push_back (v);
  }
  return !out.empty();
}

/// world_from_camera (mm) of a camera at `distance` from the origin, at azimuth `az`
/// about `up` and elevation `el` above the plane normal to it, looking at the origin
/// with `up` pointing up in the image (camera frame: x right, y down, z forward).
Eigen::Matrix4d
orbitCamera (double az_deg,
             double el_deg,
             double distance,
             const Eigen::Vector3d& up,
             const Eigen::Vector3d& front)
{
  const double az = az_deg * M_PI / 180.0, el = el_deg * M_PI / 180.0;
  const Eigen::Vector3d side = up.cross (front).normalized();
  const Eigen::Vector3d centre =
      distance * (std::cos (el) * (std::cos (az) * front + std::sin (az) * side) +
                  std::sin (el) * up);
  const Eigen::Vector3d z = (-centre).normalized();
  const Eigen::Vector3d x = z.cross (up).normalized();
  const Eigen::Vector3d y = z.cross (x);
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.block<3, 1> (0, 0) = x;
  m.block<3, 1> (0, 1) = y;
  m.block<3, 1> (0, 2) = z;
  m.block<3, 1> (0, 3) = centre;
  return m;
}

} // namespace

int
run (int argc, char** argv)
{
  apps::CommandLine cli (
      "--model NAME|PATH -o OUT_DIR [options]",
      "Renders a synthetic turntable scan set of one model with the virtual range "
      "scanner of\nmchmm_make_scenes: N views around the model's up axis at "
      "alternating elevations, each an\norganized PCD in its camera frame (metres; "
      "scanner at the origin looking along +z; register\nwith mchmm_register "
      "--viewpoint 0,0,0), plus views.txt and the true poses as truth.conf.");
  std::string model_name, out_dir, elevations_text = "15,40", up_text = "y";
  int views = 12;
  double size_mm = 250.0, standoff = 1000.0, azimuth_offset = 0.0;
  recognition::SceneSettings scanner;
  scanner.focal_length_px = 1200.0;
  scanner.noise_sigma = 0.2;
  std::uint64_t seed = 1;
  cli.add() ("model",
             apps::optional (model_name, "NAME|PATH"),
             "model file, or a name in DATA/models (required)") (
      "out,o", apps::optional (out_dir, "DIR"), "output folder (required)") (
      "views", apps::bound (views, "N"), "number of views (3..360)") (
      "size-mm",
      apps::bound (size_mm, "D"),
      "bounding-box diagonal the model is scaled to, mm") (
      "standoff",
      apps::bound (standoff, "D"),
      "distance from the scanner to the model centre, mm (at 1000 mm and focal "
      "1200 px: 0.83 mm between range points, the bunny scans at --grid-stride 2)") (
      "elevations",
      apps::bound (elevations_text, "E1,E2,..."),
      "view k looks from elevation E[k mod count] degrees") (
      "azimuth-offset",
      apps::bound (azimuth_offset, "DEG"),
      "azimuth of view 0; view k is at offset + 360 k / N") (
      "up",
      apps::bound (up_text, "x|y|z"),
      "the model's up axis (the turntable axis)") (
      "seed", apps::bound (seed, "S"), "noise seed (view k uses its own stream)");
  apps::addScannerOptions (cli, scanner);
  if (const auto status = cli.parse (argc, argv))
    return *status;
  std::vector<double> elevations;
  if (model_name.empty() || out_dir.empty()) {
    pcl::console::print_error ("error: --model and -o are required (see --help)\n");
    return 2;
  }
  if (views < 3 || views > 360 || !(size_mm > 0.0) || !(standoff > size_mm) ||
      !parseList (elevations_text, elevations)) {
    pcl::console::print_error ("error: need 3 <= --views <= 360, --size-mm > 0, "
                               "--standoff > --size-mm and a list of elevations\n");
    return 2;
  }
  Eigen::Vector3d up, front;
  if (up_text == "y")
    up = Eigen::Vector3d::UnitY(), front = Eigen::Vector3d::UnitZ();
  else if (up_text == "z")
    up = Eigen::Vector3d::UnitZ(), front = Eigen::Vector3d::UnitX();
  else if (up_text == "x")
    up = Eigen::Vector3d::UnitX(), front = Eigen::Vector3d::UnitY();
  else {
    pcl::console::print_error ("error: --up must be x, y or z\n");
    return 2;
  }
  std::string error;
  if (!scanner.validate (&error)) {
    pcl::console::print_error ("error: %s\n", error.c_str());
    return 2;
  }
  const std::string path = apps::resolveModelPath (model_name);
  if (path.empty()) {
    pcl::console::print_error ("error: model '%s' not found\n", model_name.c_str());
    return 1;
  }
  mesh::TriangleMesh model;
  if (!io::loadTriangleMesh (path, model, &error)) {
    pcl::console::print_error ("error: %s\n", error.c_str());
    return 1;
  }
  const double scale = size_mm / model.boundingBoxDiagonal();
  const Eigen::Vector3d centre = scale * model.boundingBox().center();
  std::error_code ec;
  fs::create_directories (out_dir, ec);

  const std::string stem = fs::path (path).stem().string();
  std::vector<mesh::ScanPose> truth;
  std::ostringstream list;
  nlohmann::json jviews = nlohmann::json::array();
  for (int k = 0; k < views; ++k) {
    const double az = azimuth_offset + 360.0 * k / views;
    const double el = elevations[k % elevations.size()];
    const Eigen::Matrix4d world_from_camera = orbitCamera (az, el, standoff, up, front);
    // The scaled model, centred: p_world = scale * p_model - centre.
    Eigen::Matrix4d centring = Eigen::Matrix4d::Identity();
    centring.topRightCorner<3, 1>() = -centre;
    recognition::SceneObject object;
    object.name = stem;
    object.mesh = &model;
    object.scale = scale;
    object.model_to_scene = world_from_camera.inverse() * centring;
    recognition::GeneratedScene scene;
    if (!recognition::renderScene ({object},
                                   scanner,
                                   nullptr,
                                   recognition::sceneSeed (seed, k),
                                   scene,
                                   &error)) {
      pcl::console::print_error ("error: view %d: %s\n", k, error.c_str());
      return 1;
    }
    pcl::PointCloud<pcl::PointXYZ> cloud (scene.camera.width, scene.camera.height);
    cloud.is_dense = false;
    for (std::size_t p = 0; p < cloud.size(); ++p)
      cloud[p].getVector3fMap() = (scene.points[p] / 1000.0).cast<float>(); // metres
    char name[64];
    std::snprintf (name, sizeof (name), "%s_%03d.pcd", stem.c_str(), k);
    const std::string file = out_dir + "/" + name;
    if (!writeFileAtomically (
            file,
            [&] (const std::string& tmp) {
              return pcl::io::savePCDFileBinary (tmp, cloud) == 0;
            },
            &error)) {
      pcl::console::print_error ("error: %s\n", error.c_str());
      return 1;
    }
    mesh::ScanPose pose;
    pose.file = name;
    Eigen::Matrix4d metres = world_from_camera;
    metres.topRightCorner<3, 1>() /= 1000.0;
    pose.scan_to_world = Eigen::Isometry3d (metres);
    truth.push_back (pose);
    list << file << "\n";
    jviews.push_back ({{"file", name},
                       {"azimuth_deg", az},
                       {"elevation_deg", el},
                       {"points", scene.valid_points},
                       {"visible_area_mm2", scene.models[0].visible_area}});
    std::cerr << "  " << name << ": " << scene.valid_points << " points\n";
  }
  if (!mesh::writeStanfordConf (out_dir + "/truth.conf", truth, &error) ||
      !writeTextAtomically (out_dir + "/views.txt", list.str(), &error)) {
    pcl::console::print_error ("error: %s\n", error.c_str());
    return 1;
  }
  apps::writeJson (out_dir + "/set.json",
                   {{"model", path},
                    {"scale_mm_per_unit", scale},
                    {"size_mm", size_mm},
                    {"standoff_mm", standoff},
                    {"focal_px", scanner.focal_length_px},
                    {"noise_mm", scanner.noise_sigma},
                    {"max_incidence_deg", scanner.max_incidence_deg},
                    {"seed", seed},
                    {"units",
                     "metres; each view in its camera frame (scanner at the "
                     "origin, +z forward); truth.conf: Stanford convention"},
                    {"views", jviews}});
  std::cerr << "wrote " << views << " views of " << stem << " to " << out_dir << "\n";
  return 0;
}

int
main (int argc, char** argv)
{
  return apps::guardedMain (argc, argv, run);
}
