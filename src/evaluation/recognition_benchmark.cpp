#include <pcl_mchmm/evaluation/recognition_benchmark.h>
#include <pcl_mchmm/evaluation/stopwatch.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <ostream>
#include <sstream>

namespace pcl_mchmm {
namespace evaluation {

namespace {

bool
fail (std::string* error, const std::string& message)
{
  if (error)
    *error = message;
  return false;
}

} // namespace

nlohmann::json
diagnoseInstance (const recognition::RecognitionByFitting& rec,
                  const pcl::KdTreeFLANN<pcl::PointXYZ>& scene_tree,
                  int model,
                  const Eigen::Matrix4d& model_to_scene)
{
  const Eigen::Matrix4d& T = model_to_scene;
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

RecognitionMethodRun::RecognitionMethodRun (
    recognition::DescriptorType descriptor,
    recognition::GroupingType grouping,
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
RecognitionMethodRun::runScene (const std::string& name,
                                const recognition::SceneTruth& truth,
                                const std::shared_ptr<const mesh::TriangleMesh>& scene,
                                double load_seconds,
                                std::string* error,
                                std::ostream* log)
{
  std::ostringstream discard;
  std::ostream& out = log ? *log : discard;
  std::string why;
  Stopwatch run;
  std::vector<recognition::RecognitionHypothesis> found;
  if (!rec_.setScene (scene, &why))
    return fail (error, name + ": " + why);
  std::vector<nlohmann::json> diagnostics;
  double diagnose_seconds = 0.0;
  if (diagnose_) {
    Stopwatch dclock;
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
        out << "  diagnose " << gt.name << " (occlusion " << gt.occlusion
            << "): " << d.dump() << "\n";
      diagnostics.push_back (d);
    }
    diagnose_seconds = dclock.seconds();
  }
  if (!rec_.recognize (found, &why))
    return fail (error, name + ": " + why);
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
    ScoredInstance inst;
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
  out << label_ << " " << name << ": " << ok << "/" << truth.models.size()
      << " correct, " << fp << " false positive(s), " << s << " s (load "
      << load_seconds << " s; setup " << t.scene_setup << ", describe "
      << t.scene_describe << ", match " << t.matching << ", hypotheses " << t.hypotheses
      << ", icp+verify " << t.icp_verify << ")\n";
  per_scene_.push_back ({{"scene", name},
                         {"seconds", s},
                         {"scene_keypoints", rec_.sceneKeypoints().size()},
                         {"instances", gts},
                         {"reported", reported}});
  return true;
}

nlohmann::json
RecognitionMethodRun::finish (double model_size,
                              std::vector<double>& curve_x,
                              std::vector<double>& curve_y,
                              std::ostream* log) const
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
  curve_x.clear();
  curve_y.clear();
  for (double lo = 0.55; lo < 0.949; lo += 0.05) {
    int n = 0;
    const double r = rate (lo, lo + 0.05, n);
    bins.push_back ({{"occlusion", {lo, lo + 0.05}}, {"n", n}, {"rate", r}});
    if (n > 0) {
      curve_x.push_back (100.0 * (lo + 0.025));
      curve_y.push_back (100.0 * r);
    }
  }
  int n84 = 0, n92 = 0, nall = 0;
  const double r84 = rate (-1.0, 0.84, n84);
  const double r92 = rate (0.84, 0.92, n92);
  const double rall = rate (-1.0, 1.0, nall);
  const double ns = std::max<std::size_t> (1, per_scene_.size());
  if (log)
    *log << label_ << ": rate <= 84% " << r84 << " (" << n84 << "), 84-92% " << r92
         << " (" << n92 << "), all " << rall << ", false positives " << false_positives_
         << ", " << seconds_ / ns << " s/scene\n";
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

} // namespace evaluation
} // namespace pcl_mchmm
