// mchmm_eval_recognition: recognition rate vs occlusion on generated scenes (GitHub
// issues #7, #17), MC-HMM recognition by fitting against PCL's SHOT + GC, RoPS + GC and
// FPFH + SampleConsensusPrerejective pipelines (same ICP and verification) in the same
// run.
#include <pcl_mchmm/recognition/scene_truth.h>

#include <pcl/kdtree/kdtree_flann.h>

#include "app_common.h"
#include "recognition_app_common.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>

using namespace pcl_mchmm;
namespace po = boost::program_options;
using recognition::DescriptorType;
using recognition::GroupingType;

namespace {

struct Instance {
  std::string scene, name;
  double occlusion = 1.0;
  bool correct = false;
  double rot_err = -1.0, trans_err = -1.0, diag = 0.0;
};

/** Stage-by-stage account of one ground-truth instance, before the loop runs:
 *  - keypoints: scene keypoints on the instance (a model keypoint, posed by the truth,
 *    within the RANSAC inlier threshold: a correct pair exists) out of the model
 *    keypoints visible in the scene (posed within d_K / 4 of a scene vertex);
 *  - signatures: for each such scene keypoint, the rank of its best correct model
 *    keypoint in its cost column (rank 0: the descriptor alone finds a correct pair;
 *    costs outside the pre-filter's top k are +inf, so rank >= k = filtered out);
 *  - matching: geometrically correct pairs among the correspondences given to the
 *    grouping;
 *  - verification: whether the true pose itself is accepted (before / after ICP). */
nlohmann::json
diagnoseInstance (const recognition::RecognitionByFitting& rec,
                  const pcl::KdTreeFLANN<pcl::PointXYZ>& scene_tree,
                  int model,
                  const Eigen::Matrix4d& T)
{
  const auto& m = rec.model (model);
  const auto& skp = rec.sceneKeypoints();
  const double dk = rec.getSettings().support_radius;
  const double thr = rec.getSettings().ransac.inlier_threshold > 0.0
                         ? rec.getSettings().ransac.inlier_threshold
                         : 0.5 * dk;
  std::vector<Eigen::Vector3d> posed;
  for (const auto& p : m.keypoints)
    posed.push_back (T.topLeftCorner<3, 3>() * p + T.topRightCorner<3, 1>());
  int visible = 0;
  pcl::Indices nn (1);
  std::vector<float> d2 (1);
  for (const auto& q : posed) {
    const pcl::PointXYZ p (q.x(), q.y(), q.z());
    visible +=
        scene_tree.nearestKSearch (p, 1, nn, d2) == 1 && d2[0] < 0.0625 * dk * dk;
  }
  const Eigen::MatrixXd& C = rec.costMatrix (model);
  std::vector<int> ranks;
  for (std::size_t j = 0; j < skp.size(); ++j) {
    double best_good = std::numeric_limits<double>::infinity();
    bool on_instance = false;
    for (std::size_t i = 0; i < posed.size(); ++i)
      if ((posed[i] - skp[j]).norm() < thr) {
        on_instance = true;
        best_good = std::min (best_good, C (i, j));
      }
    if (!on_instance)
      continue;
    int rank = 0;
    for (std::size_t i = 0; i < posed.size(); ++i)
      rank += (posed[i] - skp[j]).norm() >= thr && C (i, j) < best_good;
    ranks.push_back (rank);
  }
  std::sort (ranks.begin(), ranks.end());
  const auto rankFraction = [&] (int below) {
    if (ranks.empty())
      return 0.0;
    const auto n = std::lower_bound (ranks.begin(), ranks.end(), below) - ranks.begin();
    return static_cast<double> (n) / ranks.size();
  };
  pcl::Correspondences corr;
  rec.correspondences (model, corr);
  int right = 0;
  for (const auto& c : corr)
    right += (posed[c.index_query] - skp[c.index_match]).norm() < thr;
  const auto v0 = rec.verifyPose (model, T, false);
  const auto v1 = rec.verifyPose (model, T, true);
  return {{"model_keypoints_visible", visible},
          {"scene_keypoints", skp.size()},
          {"scene_keypoints_on_instance", ranks.size()},
          {"true_rank_median", ranks.empty() ? -1 : ranks[ranks.size() / 2]},
          {"true_rank0", rankFraction (1)},
          {"true_rank_lt5", rankFraction (5)},
          {"true_rank_lt20", rankFraction (20)},
          {"correspondences", corr.size()},
          {"correspondences_right", right},
          {"truth_accepted", v0.accepted},
          {"truth_visible_fraction", v0.visible_fraction},
          {"truth_model_fraction", v0.model_fraction},
          {"truth_icp_accepted", v1.accepted}};
}

/** One method (descriptor + grouping) over the scenes, one scene at a time, so that
 * main() can interleave it with the baseline: both then see the same machine load,
 * which drifts by 10-20% over a 50-scene run here. */
class MethodRun {
public:
  MethodRun (DescriptorType descriptor,
             GroupingType grouping,
             const recognition::RecognitionSettings& settings,
             bool diagnose)
  : diagnose_ (diagnose)
  , label_ (recognition::toString (descriptor) + "+" + recognition::toString (grouping))
  {
    rec_.setSettings (settings);
    rec_.setDescriptor (descriptor);
    rec_.setGrouping (grouping);
  }

  bool
  loadLibrary (const std::vector<std::string>& model_names,
               double model_size,
               const std::string& cache)
  {
    return apps::loadLibrary (rec_, model_names, model_size, cache);
  }

  /** Recognises one scene and scores it against `truth`; false (message printed) on
   * an error. */
  bool
  runScene (const std::string& name,
            const recognition::SceneTruth& truth,
            const std::shared_ptr<const mesh::TriangleMesh>& scene,
            double load_seconds)
  {
    std::string error;
    apps::Stopwatch run;
    std::vector<recognition::RecognitionHypothesis> found;
    if (!rec_.setScene (scene, &error)) {
      std::cerr << "error: " << name << ": " << error << "\n";
      return false;
    }
    std::vector<nlohmann::json> diagnostics;
    double diagnose_seconds = 0.0;
    if (diagnose_) {
      apps::Stopwatch dclock;
      pcl::PointCloud<pcl::PointXYZ>::Ptr vertices (new pcl::PointCloud<pcl::PointXYZ>);
      for (const auto& v : scene->vertices())
        vertices->push_back (pcl::PointXYZ (v.x(), v.y(), v.z()));
      pcl::KdTreeFLANN<pcl::PointXYZ> tree;
      tree.setInputCloud (vertices);
      for (const auto& gt : truth.models) {
        int index = -1;
        for (int k = 0; k < rec_.numModels(); ++k)
          if (rec_.model (k).name == gt.name)
            index = k;
        nlohmann::json d;
        if (index >= 0)
          d = diagnoseInstance (rec_, tree, index, gt.model_to_scene);
        if (!d.is_null())
          std::cerr << "  diagnose " << gt.name << " (occlusion " << gt.occlusion
                    << "): " << d.dump() << "\n";
        diagnostics.push_back (d);
      }
      diagnose_seconds = dclock.seconds();
    }
    if (!rec_.recognize (found, &error)) {
      std::cerr << "error: " << name << ": " << error << "\n";
      return false;
    }
    const double s = run.seconds() - diagnose_seconds;
    seconds_ += s;
    const auto& t = rec_.timings();
    sum_.scene_setup += t.scene_setup;
    sum_.scene_describe += t.scene_describe;
    sum_.matching += t.matching;
    sum_.hypotheses += t.hypotheses;
    sum_.icp_verify += t.icp_verify;
    nlohmann::json reported = nlohmann::json::array();
    std::vector<char> used (found.size(), 0);
    const std::size_t first = instances_.size();
    for (const auto& gt : truth.models) {
      Instance inst;
      inst.scene = name;
      inst.name = gt.name;
      inst.occlusion = gt.occlusion;
      inst.diag = gt.bbox_diagonal;
      const Eigen::Matrix4d& T = gt.model_to_scene;
      for (std::size_t k = 0; k < found.size(); ++k)
        if (found[k].name == inst.name) {
          recognition::poseError (found[k].pose, T, inst.rot_err, inst.trans_err);
          inst.correct = inst.rot_err < 7.5 && inst.trans_err < 0.1 * inst.diag;
          used[k] = inst.correct;
        }
      instances_.push_back (inst);
    }
    int fp = 0;
    for (std::size_t k = 0; k < found.size(); ++k) {
      if (!used[k])
        ++fp;
      reported.push_back ({{"model", found[k].name},
                           {"correct", used[k] != 0},
                           {"inliers", found[k].pose_inliers},
                           {"correspondences", found[k].correspondences},
                           {"visible_fraction", found[k].verification.visible_fraction},
                           {"model_fraction", found[k].verification.model_fraction},
                           {"explained", found[k].verification.explained}});
    }
    false_positives_ += fp;
    int ok = 0;
    nlohmann::json gts = nlohmann::json::array();
    for (std::size_t i = first; i < instances_.size(); ++i) {
      ok += instances_[i].correct;
      gts.push_back (
          {{"model", instances_[i].name},
           {"occlusion", instances_[i].occlusion},
           {"correct", instances_[i].correct},
           {"rotation_error_deg", instances_[i].rot_err},
           {"translation_error", instances_[i].trans_err},
           {"diagnosis", diagnose_ ? diagnostics[i - first] : nlohmann::json()}});
    }
    std::cerr << label_ << " " << name << ": " << ok << "/" << truth.models.size()
              << " correct, " << fp << " false positive(s), " << s << " s (load "
              << load_seconds << " s; setup " << t.scene_setup << ", describe "
              << t.scene_describe << ", match " << t.matching << ", hypotheses "
              << t.hypotheses << ", icp+verify " << t.icp_verify << ")\n";
    per_scene_.push_back ({{"scene", name},
                           {"seconds", s},
                           {"scene_keypoints", rec_.sceneKeypoints().size()},
                           {"instances", gts},
                           {"reported", reported}});
    return true;
  }

  double
  seconds () const
  {
    return seconds_;
  }

  /** The summary JSON over the scenes run so far; adds this method's rate curve. */
  nlohmann::json
  finish (double model_size, std::vector<apps::Curve>& curves) const
  {
    auto rate = [&] (double lo, double hi, int& n) {
      int c = 0;
      n = 0;
      for (const auto& i : instances_)
        if (i.occlusion > lo && i.occlusion <= hi) {
          ++n;
          c += i.correct;
        }
      return n > 0 ? static_cast<double> (c) / n : 0.0;
    };
    nlohmann::json bins = nlohmann::json::array();
    apps::Curve curve;
    curve.name = label_;
    for (double lo = 0.55; lo < 0.949; lo += 0.05) {
      int n = 0;
      const double r = rate (lo, lo + 0.05, n);
      bins.push_back ({{"occlusion", {lo, lo + 0.05}}, {"n", n}, {"rate", r}});
      if (n > 0) {
        curve.x.push_back (100.0 * (lo + 0.025));
        curve.y.push_back (100.0 * r);
      }
    }
    curves.push_back (curve);
    int n84 = 0, n92 = 0, nall = 0;
    const double r84 = rate (-1.0, 0.84, n84);
    const double r92 = rate (0.84, 0.92, n92);
    const double rall = rate (-1.0, 1.0, nall);
    const double ns = std::max<std::size_t> (1, per_scene_.size());
    std::cerr << label_ << ": rate <= 84% " << r84 << " (" << n84 << "), 84-92% " << r92
              << " (" << n92 << "), all " << rall << ", false positives "
              << false_positives_ << ", " << seconds_ / ns << " s/scene\n";
    return {{"descriptor", recognition::toString (rec_.getDescriptor())},
            {"grouping", recognition::toString (rec_.getGrouping())},
            {"scenes", per_scene_.size()},
            {"instances", instances_.size()},
            {"rate_le_84", r84},
            {"instances_le_84", n84},
            {"rate_84_92", r92},
            {"instances_84_92", n92},
            {"rate_all", rall},
            {"bins", bins},
            {"false_positives", false_positives_},
            {"seconds_per_scene", seconds_ / ns},
            {"seconds_breakdown_per_scene",
             {{"scene_setup", sum_.scene_setup / ns},
              {"scene_describe", sum_.scene_describe / ns},
              {"matching", sum_.matching / ns},
              {"hypotheses", sum_.hypotheses / ns},
              {"icp_verify", sum_.icp_verify / ns}}},
            {"threads", rec_.getSettings().num_threads},
            {"support_radius", rec_.getSettings().support_radius},
            {"model_size", model_size},
            {"per_scene", per_scene_}};
  }

private:
  bool diagnose_;
  std::string label_;
  recognition::RecognitionByFitting rec_;
  std::vector<Instance> instances_;
  int false_positives_ = 0;
  double seconds_ = 0.0;
  recognition::RecognitionTimings sum_;
  nlohmann::json per_scene_ = nlohmann::json::array();
};

} // namespace

int
run (int argc, char** argv)
{
  apps::CommandLine cli (
      "--scenes DIR --models M... -o RESULT.json [options]",
      "Runs recognition on every DIR/scene_*.ply with its ground truth "
      "DIR/scene_*.json "
      "(from mchmm_make_scenes)\nand writes rates per 5% occlusion bin, the rate at <= "
      "84% occlusion, false positives and timings, plus\nRESULT.png (rate vs "
      "occlusion). Correct = right model, rotation error < 7.5 deg, translation error "
      "<\n10% of its bounding-box diagonal. A reported model absent from the scene or "
      "in a wrong pose is a false\npositive.");
  std::string dir, out, desc_name = "mchmm", group_name,
                        baseline_names = "shot,rops,fpfh",
                        cache = apps::defaultCacheDir();
  std::vector<std::string> models;
  int max_scenes = -1;
  double model_size = recognition::kDefaultModelDiagonal;
  bool no_baseline = false, diagnose = false;
  recognition::RecognitionSettings settings;
  cli.add() ("scenes",
             po::value (&dir)->required()->value_name ("DIR"),
             "folder of mchmm_make_scenes (required)") (
      "models",
      po::value (&models)->multitoken()->required()->value_name ("M..."),
      "model files or bare names looked up in $PCL_MCHMM_DATA_DIR/models and /uwa "
      "(required)") ("out,o",
                     po::value (&out)->required()->value_name ("FILE"),
                     "result JSON (required)") (
      "descriptor", apps::bound (desc_name, "mchmm|shot|rops|fpfh"), "main method") (
      "grouping",
      apps::optional (group_name, "fitting|gc|hough|prerejective"),
      "grouping of the main method (default fitting for mchmm, gc for shot and rops, "
      "prerejective for fpfh)") (
      "baselines",
      apps::bound (baseline_names, "LIST"),
      "PCL baselines run on the same scenes, each with its own grouping: any of shot "
      "(SHOT + GC), rops (RoPS + GC), fpfh (FPFH + SampleConsensusPrerejective), "
      "comma-separated, or none") (
      "no-baseline", po::bool_switch (&no_baseline), "same as --baselines none") (
      "max-scenes", apps::bound (max_scenes, "N"), "first N scenes only (-1 = all)") (
      "diagnose",
      po::bool_switch (&diagnose),
      "per instance, where the pipeline loses it: is the true pose accepted by "
      "verification (before/after ICP), how many model keypoints repeat in the scene, "
      "how many correspondences are geometrically right");
  apps::addRecognitionOptions (cli, settings, model_size, cache);
  if (const auto status = cli.parse (argc, argv))
    return *status;
  DescriptorType descriptor;
  if (!recognition::parseDescriptorType (desc_name, descriptor)) {
    std::cerr << "error: --descriptor must be mchmm, shot, rops or fpfh\n";
    return 2;
  }
  GroupingType grouping = recognition::defaultGrouping (descriptor);
  if (!group_name.empty() && !recognition::parseGroupingType (group_name, grouping)) {
    std::cerr << "error: --grouping must be fitting, gc, hough or prerejective\n";
    return 2;
  }
  std::vector<DescriptorType> baselines;
  if (!no_baseline && baseline_names != "none") {
    std::stringstream list (baseline_names);
    for (std::string name; std::getline (list, name, ',');) {
      DescriptorType b;
      if (!recognition::parseDescriptorType (name, b) || b == DescriptorType::MCHMM) {
        std::cerr << "error: --baselines takes shot, rops and fpfh (or none), not '"
                  << name << "'\n";
        return 2;
      }
      if (!(b == descriptor && grouping == recognition::defaultGrouping (b)))
        baselines.push_back (b);
    }
  }
  if (!apps::prepareOutputPath (out))
    return 1;
  std::vector<std::string> scenes;
  for (const auto& e : std::filesystem::directory_iterator (dir))
    if (e.path().extension() == ".json" &&
        e.path().stem().string().rfind ("scene_", 0) == 0)
      scenes.push_back (e.path().stem().string());
  std::sort (scenes.begin(), scenes.end());
  if (max_scenes > 0 && static_cast<int> (scenes.size()) > max_scenes)
    scenes.resize (max_scenes);
  if (scenes.empty()) {
    std::cerr << "error: no scene_*.json in " << dir << "\n";
    return 1;
  }
  // The method and the baselines, interleaved scene by scene.
  std::vector<std::unique_ptr<MethodRun>> runs;
  runs.push_back (
      std::make_unique<MethodRun> (descriptor, grouping, settings, diagnose));
  for (DescriptorType b : baselines)
    runs.push_back (std::make_unique<MethodRun> (
        b, recognition::defaultGrouping (b), settings, diagnose));
  // Every scene's ground truth, read and validated by the library before any work: a
  // missing field, a wrong type, an occlusion outside [0, 1] or a non-rigid pose is an
  // error, never an exception or a scored truth. A model has one physical size: an
  // instance placed at another size than the library's would be scored against the
  // wrong scale (issue #17: 0.28 instead of 0.96), so that is an error too.
  std::vector<recognition::SceneTruth> truths (scenes.size());
  for (std::size_t i = 0; i < scenes.size(); ++i) {
    std::string error;
    if (!recognition::readSceneTruth (
            dir + "/" + scenes[i] + ".json", truths[i], &error)) {
      std::cerr << "error: " << error << "\n";
      return 1;
    }
    for (const auto& m : truths[i].models)
      if (model_size > 0.0 &&
          std::abs (m.bbox_diagonal - model_size) > 1e-6 * model_size) {
        std::cerr << "error: " << scenes[i] << ".json places " << m.name << " at "
                  << m.bbox_diagonal << " mm but the library is scaled to "
                  << model_size
                  << " mm (--model-size); generate the scenes with --size-range "
                  << model_size << "," << model_size << " or pass the matching "
                  << "--model-size\n";
        return 2;
      }
  }
  for (auto& r : runs)
    if (!r->loadLibrary (models, model_size, cache))
      return 1;
  for (std::size_t i = 0; i < scenes.size(); ++i) {
    std::string error;
    apps::Stopwatch clock;
    const std::shared_ptr<const mesh::TriangleMesh> scene = apps::loadScene (
        dir + "/" + truths[i].mesh, settings.verification.viewpoint, error);
    if (!scene) {
      std::cerr << "error: " << error << "\n";
      return 1;
    }
    const double load_seconds = clock.seconds();
    for (auto& r : runs)
      if (!r->runScene (scenes[i], truths[i], scene, load_seconds))
        return 1;
  }
  std::vector<apps::Curve> curves;
  nlohmann::json result = runs[0]->finish (model_size, curves);
  result["baselines"] = nlohmann::json::array();
  for (std::size_t k = 1; k < runs.size(); ++k) {
    nlohmann::json b = runs[k]->finish (model_size, curves);
    // All ran on each scene back to back, so this ratio is what the machine's load
    // drift leaves least touched.
    b["seconds_ratio_of_main_method"] = runs[0]->seconds() / runs[k]->seconds();
    std::cerr << "time ratio of the main method to "
              << b["descriptor"].get<std::string>()
              << " (interleaved per scene): " << runs[0]->seconds() / runs[k]->seconds()
              << "\n";
    result["baselines"].push_back (b);
  }
  if (!apps::writeJson (out, result))
    return 1;
  const std::string png =
      std::filesystem::path (out).replace_extension (".png").string();
  apps::plotCurves (
      png,
      "Recognition rate vs occlusion (" + std::to_string (scenes.size()) + " scenes)",
      "occlusion (%)",
      "recognition rate (%)",
      curves,
      "set yrange [0:105]\nset xrange [55:95]\nset key bottom left\nset grid");
  std::cerr << "wrote " << out << " and " << png << "\n";
  return 0;
}

int
main (int argc, char** argv)
{
  return apps::guardedMain (argc, argv, run);
}
