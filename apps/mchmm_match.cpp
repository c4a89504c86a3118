// mchmm_match: matches two signature files written by mchmm_describe; writes the
// correspondences (CSV or JSON) and, given the keypoint clouds, the rigid RANSAC pose.
#include <pcl_mchmm/common/atomic_write.h>
#include <pcl_mchmm/io/checked_io.h>
#include <pcl_mchmm/point_types.h>
#include <pcl_mchmm/registration/correspondence_estimation_mchmm.h>
#include <pcl_mchmm/registration/correspondence_rejection_one_to_one_assignment.h>
#include <pcl_mchmm/registration/correspondence_rejection_rigid_ransac.h>

#include <pcl/common/common.h>
#include <pcl/console/print.h>

#include "app_common.h"

#include <filesystem>
#include <iostream>
#include <sstream>

using namespace pcl_mchmm;
namespace po = boost::program_options;

namespace {

template <typename PointT>
typename pcl::PointCloud<PointT>::Ptr
loadCloud (const std::string& path, const char* what)
{
  auto cloud = pcl::make_shared<pcl::PointCloud<PointT>>();
  std::string why;
  if (!io::loadPCDFileWithEveryField (path, *cloud, &why) || cloud->empty()) {
    // `why` names the file when the reader gave a reason.
    pcl::console::print_error (
        "error: cannot read %s: %s\n", what, why.empty() ? path.c_str() : why.c_str());
    return nullptr;
  }
  return cloud;
}

} // namespace

int
run (int argc, char** argv)
{
  apps::CommandLine cli (
      "SOURCE.pcd TARGET.pcd -o MATCHES.csv|.json [options]",
      "Matches the MC-HMM signatures of two meshes (mchmm_describe's output; describe "
      "both with the same\n--support-radius): each source keypoint's --top-k "
      "lowest-cost targets, then the optimal one-to-one\nassignment. Given both "
      "keypoint clouds (mchmm_describe's SIGNATURES_keypoints.pcd), rigid RANSAC "
      "adds\nthe pose (target <- source) and marks the inliers. Writes JSON when the "
      "output ends in .json, CSV\n(source,target,cost[,inlier]) otherwise; exit 1 when "
      "nothing matched.");
  std::vector<std::string> inputs;
  std::string out, source_kp_path, target_kp_path;
  int top_k = 5;
  bool all_candidates = false;
  double ransac_threshold = 0.0;
  registration::AssignmentSettings assignment;
  hmm::ScoreMatrixSettings score;
  cli.setPositionals ("SIGNATURES", inputs, 2, 2);
  cli.add() ("out,o",
             po::value (&out)->required()->value_name ("FILE"),
             "correspondences: .json, or CSV otherwise (required)") (
      "top-k",
      apps::bound (top_k, "K"),
      "candidate targets per source keypoint before the assignment") (
      "all-candidates",
      po::bool_switch (&all_candidates),
      "write every candidate instead of the one-to-one assignment") (
      "dummy-quantile",
      apps::bound (assignment.dummy_quantile, "Q"),
      "cost quantile above which a keypoint stays unmatched in the assignment") (
      "source-keypoints",
      apps::optional (source_kp_path, "KP.pcd"),
      "source keypoint cloud (with --target-keypoints: RANSAC pose)") (
      "target-keypoints",
      apps::optional (target_kp_path, "KP.pcd"),
      "target keypoint cloud") (
      "ransac-threshold",
      apps::bound (ransac_threshold, "D"),
      "RANSAC inlier distance in mesh units (0 = a quarter of 5% of the source "
      "keypoints' bounding-box diagonal, the default d_K / 4)");
  cli.addThreads (score.num_threads);
  apps::addScoreOptions (cli, score);
  if (const auto status = cli.parse (argc, argv))
    return *status;
  if (top_k < 1 || source_kp_path.empty() != target_kp_path.empty()) {
    pcl::console::print_error (
        "error: --top-k must be >= 1, and the keypoint clouds come in pairs\n");
    return 2;
  }
  if (!apps::prepareOutputPath (out))
    return 1;

  const auto source = loadCloud<MCHMMSignature> (inputs[0], "signatures");
  const auto target = loadCloud<MCHMMSignature> (inputs[1], "signatures");
  if (!source || !target)
    return 1;
  registration::CorrespondenceEstimationMCHMM matcher;
  matcher.setScoreSettings (score);
  matcher.setInputSource (source);
  matcher.setInputTarget (target);
  pcl::Correspondences candidates, matches, inliers;
  matcher.determineTopKCorrespondences (candidates, top_k);
  if (all_candidates)
    matches = candidates;
  else
    registration::CorrespondenceRejectorOneToOneAssignment (assignment)
        .getRemainingCorrespondences (candidates, matches);
  std::cerr << source->size() << " and " << target->size()
            << " signatures: " << candidates.size() << " candidates, " << matches.size()
            << (all_candidates ? " written\n" : " one-to-one\n");

  nlohmann::json ransac_json;
  std::vector<char> is_inlier;
  if (!source_kp_path.empty()) {
    const auto source_kp = loadCloud<pcl::PointXYZ> (source_kp_path, "keypoints");
    const auto target_kp = loadCloud<pcl::PointXYZ> (target_kp_path, "keypoints");
    if (!source_kp || !target_kp)
      return 1;
    if (source_kp->size() != source->size() || target_kp->size() != target->size()) {
      pcl::console::print_error (
          "error: the keypoint clouds do not have one point per signature\n");
      return 1;
    }
    if (!(ransac_threshold > 0.0)) {
      pcl::PointXYZ lo, hi;
      pcl::getMinMax3D (*source_kp, lo, hi);
      ransac_threshold =
          0.25 * 0.05 * (hi.getVector3fMap() - lo.getVector3fMap()).norm();
    }
    registration::CorrespondenceRejectorRigidRANSAC ransac;
    ransac.setInputSource (source_kp);
    ransac.setInputTarget (target_kp);
    ransac.setInlierThreshold (ransac_threshold);
    ransac.getRemainingCorrespondences (matches, inliers);
    pcl::Indices inlier_positions;
    ransac.getInliersIndices (inlier_positions);
    is_inlier.assign (matches.size(), 0);
    for (const auto k : inlier_positions)
      is_inlier[k] = 1;
    ransac_json = {{"converged", ransac.hasConverged()},
                   {"inlier_threshold", ransac_threshold},
                   {"inliers", inliers.size()},
                   {"target_from_source_row_major",
                    apps::rowMajor (ransac.getBestTransformationDouble())},
                   {"message", ransac.getResult().message}};
    std::cerr << "RANSAC (threshold " << ransac_threshold << "): " << inliers.size()
              << " inliers" << (ransac.hasConverged() ? "" : ", no pose") << "\n";
  }

  std::string text;
  if (std::filesystem::path (out).extension() == ".json") {
    nlohmann::json list = nlohmann::json::array();
    for (std::size_t k = 0; k < matches.size(); ++k) {
      list.push_back ({{"source", matches[k].index_query},
                       {"target", matches[k].index_match},
                       {"cost", matches[k].distance}});
      if (!is_inlier.empty())
        list.back()["inlier"] = is_inlier[k] != 0;
    }
    nlohmann::json json = {{"source", inputs[0]},
                           {"target", inputs[1]},
                           {"score", hmm::toString (score.type)},
                           {"normalized", score.normalized},
                           {"one_to_one", !all_candidates},
                           {"correspondences", list}};
    if (!ransac_json.is_null())
      json["ransac"] = ransac_json;
    text = json.dump (2) + "\n";
  }
  else {
    std::ostringstream csv;
    csv << "source,target,cost" << (is_inlier.empty() ? "\n" : ",inlier\n");
    for (std::size_t k = 0; k < matches.size(); ++k) {
      csv << matches[k].index_query << "," << matches[k].index_match << ","
          << matches[k].distance;
      if (!is_inlier.empty())
        csv << "," << int (is_inlier[k]);
      csv << "\n";
    }
    text = csv.str();
  }
  std::string error;
  if (!writeTextAtomically (out, text, &error)) {
    pcl::console::print_error ("error: %s\n", error.c_str());
    return 1;
  }
  std::cerr << "wrote " << out << "\n";
  if (matches.empty()) {
    pcl::console::print_error ("error: no correspondence\n");
    return 1;
  }
  return 0;
}

int
main (int argc, char** argv)
{
  return apps::guardedMain (argc, argv, run);
}
