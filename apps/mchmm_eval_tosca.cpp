// mchmm_eval_tosca: the paper's TOSCA matching protocol (§4.1) for MC-HMM signatures.
#include "app_common.h"

#include <pcl_mchmm/common/data_directory.h>
#include <pcl_mchmm/features/mchmm_signature.h>
#include <pcl_mchmm/mesh/primitives.h>

#include <pcl/console/parse.h>
#include <pcl/console/print.h>

#include <algorithm>
#include <dirent.h>
#include <iostream>
#include <map>
#include <regex>
#include <sstream>

using namespace pcl_mchmm;
using nlohmann::json;

namespace {

void
printHelp (const char* program)
{
  std::cout
      << "Usage: " << program << " --out RESULT.json [options]\n\n"
      << "TOSCA point-to-point matching (Castellani et al. 2011, §4.1): keypoints are detected on each\n"
      << "class's pose 0; their correspondents on the other poses are the same vertex indices. Each\n"
      << "reference keypoint ranks all test keypoints by the score; precision(P) is the fraction whose\n"
      << "true correspondent ranks within the first P, averaged over the test poses.\n\n"
      << "Options:\n"
      << "  --data DIR         TOSCA folder (default $PCL_MCHMM_DATA_DIR/tosca)\n"
      << "  --out FILE         result JSON (required)\n"
      << "  --classes LIST     comma-separated classes (default cat,centaur,david,dog)\n"
      << "  --descriptor NAME  mchmm (default; the only one this build knows)\n"
      << "  --score NAME       jr (default), smyth or one-sided\n"
      << "  --unnormalized     rank by Eq. 3 as printed (no tr(A^T) normalisation)\n"
      << "  --plot FILE.png    precision curves, one per class\n"
      << "  --noise LIST       noise experiment instead: david0 against seeded noisy copies, sigma in\n"
      << "                     TOSCA units (e.g. 0.25,0.5,0.75,1.0)\n"
      << "  --noise-class C    class of the noise experiment (default david)\n"
      << apps::descriptorSettingsHelp () << "  -h, --help         this text\n";
}

std::vector<std::string>
splitList (const std::string& text)
{
  std::vector<std::string> out;
  std::stringstream ss (text);
  std::string item;
  while (std::getline (ss, item, ','))
    if (!item.empty ())
      out.push_back (item);
  return out;
}

/// Pose files of a class, sorted by pose number: "david0.off", "david1.off", "david6.off", ...
std::vector<std::pair<int, std::string>>
poseFiles (const std::string& dir, const std::string& cls)
{
  std::vector<std::pair<int, std::string>> poses;
  const std::regex pattern (cls + "([0-9]+)\\.off");
  if (DIR* d = opendir (dir.c_str ())) {
    while (dirent* e = readdir (d)) {
      std::smatch m;
      const std::string name = e->d_name;
      if (std::regex_match (name, m, pattern))
        poses.emplace_back (std::stoi (m[1]), dir + "/" + name);
    }
    closedir (d);
  }
  std::sort (poses.begin (), poses.end ());
  return poses;
}

/// Signatures of a mesh at the given vertices, as the library ships them (float-rounded).
struct DescribedMesh {
  std::vector<hmm::CircularGaussianHMM> models;
  std::vector<hmm::MultiSequence> observations;
  std::vector<char> valid;
  std::vector<float> self_score[2];
  std::vector<int> detected; ///< keypoints the detector found (reference pose only)

  std::vector<hmm::ScoredKeypoint>
  keys (bool normalized) const
  {
    std::vector<hmm::ScoredKeypoint> out (models.size ());
    for (std::size_t i = 0; i < models.size (); ++i)
      if (valid[i]) {
        out[i].model = &models[i];
        out[i].observations = &observations[i];
        out[i].self_term = self_score[normalized ? 1 : 0][i];
        out[i].self_term_normalized = normalized;
        out[i].has_self_term = true;
      }
    return out;
  }
};

bool
describe (std::shared_ptr<const mesh::TriangleMesh> mesh,
          const features::MCHMMSettings& settings,
          const std::vector<int>* vertices,
          DescribedMesh& out,
          features::DescriberTimings& timings,
          std::size_t& described)
{
  features::MCHMMDescriber describer (settings);
  std::string error;
  if (!describer.setMesh (mesh, &error)) {
    pcl::console::print_error ("error: %s\n", error.c_str ());
    return false;
  }
  out.detected = describer.saliency ().keypoints;
  const std::vector<int>& ids = vertices != nullptr ? *vertices : out.detected;
  std::vector<features::KeypointDescription> descriptions;
  describer.describe (ids, descriptions);
  const std::size_t n = ids.size ();
  out.models.assign (n, hmm::CircularGaussianHMM ());
  out.observations.assign (n, hmm::MultiSequence ());
  out.valid.assign (n, 0);
  out.self_score[0].assign (n, 0.f);
  out.self_score[1].assign (n, 0.f);
  for (std::size_t i = 0; i < n; ++i) {
    MCHMMSignature signature;
    if (!descriptions[i].valid ||
        !toSignature (descriptions[i].model, descriptions[i].observations, signature))
      continue;
    out.valid[i] = fromSignature (signature, out.models[i], out.observations[i]);
    out.self_score[0][i] = signature.self_score[0];
    out.self_score[1][i] = signature.self_score[1];
  }
  const auto& t = describer.timings ();
  timings.curvature += t.curvature;
  timings.saliency += t.saliency;
  timings.rings += t.rings;
  timings.observations += t.observations;
  timings.hmm += t.hmm;
  described += n;
  return true;
}

/// Mean log-likelihoods per observation, forward L(O_test_j | λ_ref_i) and backward L(O_ref_i | λ_test_j).
struct CrossLikelihoods {
  Eigen::MatrixXd forward, backward;
};

CrossLikelihoods
crossLikelihoods (const DescribedMesh& ref, const DescribedMesh& test, bool normalized, int threads)
{
  hmm::ScoreMatrixSettings one_sided;
  one_sided.type = hmm::ScoreType::OneSided;
  one_sided.normalized = normalized;
  one_sided.num_threads = threads;
  CrossLikelihoods out;
  Eigen::MatrixXd cost;
  hmm::computeCostMatrix (ref.keys (normalized), test.keys (normalized), one_sided, cost);
  out.forward = -cost;
  hmm::computeCostMatrix (test.keys (normalized), ref.keys (normalized), one_sided, cost);
  out.backward = -cost.transpose ();
  return out;
}

Eigen::MatrixXd
costFrom (const CrossLikelihoods& l,
          const DescribedMesh& ref,
          const DescribedMesh& test,
          hmm::ScoreType type,
          bool normalized)
{
  const Eigen::Index m = l.forward.rows (), n = l.forward.cols ();
  Eigen::MatrixXd cost (m, n);
  const int s = normalized ? 1 : 0;
  for (Eigen::Index i = 0; i < m; ++i)
    for (Eigen::Index j = 0; j < n; ++j) {
      const double f = l.forward (i, j), b = l.backward (i, j);
      double c;
      if (type == hmm::ScoreType::OneSided)
        c = -f;
      else if (type == hmm::ScoreType::Smyth)
        c = -0.5 * (f + b);
      else
        c = hmm::JuangRabinerDistance::fromTerms (f, b, ref.self_score[s][i], test.self_score[s][j]);
      cost (i, j) = std::isfinite (c) ? c : std::numeric_limits<double>::infinity ();
    }
  return cost;
}

/// rank_i = 1 + number of test keypoints strictly better than the true one (ties count against it).
std::vector<int>
trueRanks (const Eigen::MatrixXd& cost, const std::vector<char>& ref_valid)
{
  std::vector<int> ranks;
  for (Eigen::Index i = 0; i < cost.rows (); ++i) {
    if (!ref_valid[i])
      continue;
    const double truth = cost (i, i);
    int rank = 1;
    for (Eigen::Index j = 0; j < cost.cols (); ++j)
      if (j != i && !(cost (i, j) > truth))
        ++rank;
    ranks.push_back (rank);
  }
  return ranks;
}

std::vector<double>
precisionCurve (const std::vector<int>& ranks, int length)
{
  std::vector<double> curve (length, 0.0);
  for (int p = 1; p <= length; ++p) {
    int hits = 0;
    for (int r : ranks)
      hits += r <= p;
    curve[p - 1] = ranks.empty () ? 0.0 : static_cast<double> (hits) / ranks.size ();
  }
  return curve;
}

struct Variant {
  hmm::ScoreType type;
  bool normalized;
};

/// One class (or noise level): the reference against each test mesh, every score variant.
struct ClassResult {
  int keypoints = 0, valid_reference = 0;
  std::map<std::string, std::vector<double>> curves; ///< variant name -> mean precision curve
};

std::string
variantName (const Variant& v)
{
  return hmm::toString (v.type) + (v.normalized ? "" : "-unnormalized");
}

ClassResult
evaluate (const DescribedMesh& ref,
          const std::vector<DescribedMesh>& tests,
          const std::vector<Variant>& variants,
          int threads,
          double& match_seconds)
{
  ClassResult result;
  result.keypoints = static_cast<int> (ref.models.size ());
  result.valid_reference = static_cast<int> (std::count (ref.valid.begin (), ref.valid.end (), 1));
  const int length = std::max (1, result.keypoints);
  for (const auto& v : variants)
    result.curves[variantName (v)].assign (length, 0.0);
  for (const auto& test : tests) {
    apps::Stopwatch watch;
    std::map<bool, CrossLikelihoods> cross;
    for (bool normalized : {true, false})
      cross[normalized] = crossLikelihoods (ref, test, normalized, threads);
    match_seconds += watch.seconds ();
    for (const auto& v : variants) {
      const auto curve =
          precisionCurve (trueRanks (costFrom (cross[v.normalized], ref, test, v.type, v.normalized),
                                     ref.valid),
                          length);
      auto& acc = result.curves[variantName (v)];
      for (int p = 0; p < length; ++p)
        acc[p] += curve[p] / tests.size ();
    }
  }
  return result;
}

json
classJson (const ClassResult& r, const std::string& variant)
{
  const auto& c = r.curves.at (variant);
  auto at = [&] (int p) { return c[std::min<int> (p, c.size ()) - 1]; };
  return {{"keypoints", r.keypoints}, {"valid_reference_keypoints", r.valid_reference},
          {"p1", at (1)},           {"p5", at (5)},
          {"p15", at (15)},         {"curve", c}};
}

} // namespace

int
main (int argc, char** argv)
{
  if (apps::wantsHelp (argc, argv) || argc < 2) {
    printHelp (argv[0]);
    return argc < 2 ? 1 : 0;
  }
  std::string data_dir = dataPath ("tosca"), out_path, plot_path, classes_arg = "cat,centaur,david,dog";
  std::string descriptor = "mchmm", noise_arg, noise_class = "david";
  pcl::console::parse_argument (argc, argv, "--data", data_dir);
  pcl::console::parse_argument (argc, argv, "--out", out_path);
  pcl::console::parse_argument (argc, argv, "--plot", plot_path);
  pcl::console::parse_argument (argc, argv, "--classes", classes_arg);
  pcl::console::parse_argument (argc, argv, "--descriptor", descriptor);
  pcl::console::parse_argument (argc, argv, "--noise", noise_arg);
  pcl::console::parse_argument (argc, argv, "--noise-class", noise_class);
  if (out_path.empty ()) {
    pcl::console::print_error ("error: --out RESULT.json is required (see --help)\n");
    return 1;
  }
  if (descriptor != "mchmm") {
    pcl::console::print_error ("error: --descriptor %s is not available in this build (mchmm)\n",
                               descriptor.c_str ());
    return 1;
  }
  const features::MCHMMSettings settings = apps::parseDescriptorSettings (argc, argv);
  hmm::ScoreMatrixSettings score;
  if (!apps::parseScoreSettings (argc, argv, score))
    return 1;
  const std::vector<Variant> variants = {
      {hmm::ScoreType::JuangRabiner, true}, {hmm::ScoreType::JuangRabiner, false},
      {hmm::ScoreType::Smyth, true},        {hmm::ScoreType::Smyth, false},
      {hmm::ScoreType::OneSided, true},     {hmm::ScoreType::OneSided, false}};
  const std::string primary = variantName ({score.type, score.normalized});

  features::DescriberTimings timings;
  std::size_t described = 0;
  double match_seconds = 0.0;
  apps::Stopwatch total, describe_watch;
  double describe_seconds = 0.0;
  std::map<std::string, ClassResult> results;
  std::vector<std::string> order;
  json noise_levels = json::array ();

  const bool noise_mode = !noise_arg.empty ();
  const std::vector<std::string> classes = noise_mode ? std::vector<std::string>{noise_class}
                                                      : splitList (classes_arg);
  for (const auto& cls : classes) {
    const auto poses = poseFiles (data_dir, cls);
    if (poses.empty () || (!noise_mode && poses.size () < 2)) {
      pcl::console::print_error ("error: no %s poses (%s0.off, ...) in %s\n", cls.c_str (), cls.c_str (),
                                 data_dir.c_str ());
      return 1;
    }
    auto ref_mesh = std::make_shared<mesh::TriangleMesh> ();
    if (!apps::loadMesh (poses[0].second, *ref_mesh, false))
      return 1;
    std::cerr << "[" << cls << "] reference " << poses[0].second << ": " << ref_mesh->numVertices ()
              << " vertices\n";
    apps::Stopwatch watch;
    DescribedMesh ref;
    if (!describe (ref_mesh, settings, nullptr, ref, timings, described))
      return 1;
    std::cerr << "  " << ref.detected.size () << " keypoints, "
              << std::count (ref.valid.begin (), ref.valid.end (), 1) << " valid (" << watch.seconds ()
              << " s)\n";

    std::vector<std::pair<std::string, std::shared_ptr<mesh::TriangleMesh>>> test_meshes;
    if (noise_mode) {
      for (const auto& s : splitList (noise_arg))
        test_meshes.emplace_back (
            "sigma" + s, std::make_shared<mesh::TriangleMesh> (mesh::addVertexNoise (
                             *ref_mesh, std::stod (s), 1000 + test_meshes.size ())));
    }
    else
      for (std::size_t p = 1; p < poses.size (); ++p) {
        auto m = std::make_shared<mesh::TriangleMesh> ();
        if (!apps::loadMesh (poses[p].second, *m, false))
          return 1;
        if (m->numVertices () != ref_mesh->numVertices ()) {
          pcl::console::print_error ("error: %s has %d vertices, the reference %d: TOSCA poses must "
                                     "share vertex indexing\n",
                                     poses[p].second.c_str (), m->numVertices (),
                                     ref_mesh->numVertices ());
          return 1;
        }
        test_meshes.emplace_back (poses[p].second, m);
      }

    std::vector<DescribedMesh> tests;
    for (const auto& [name, m] : test_meshes) {
      apps::Stopwatch w;
      tests.emplace_back ();
      if (!describe (m, settings, &ref.detected, tests.back (), timings, described))
        return 1;
      std::cerr << "  test " << name << ": "
                << std::count (tests.back ().valid.begin (), tests.back ().valid.end (), 1)
                << " valid (" << w.seconds () << " s)\n";
      if (noise_mode) {
        const ClassResult r =
            evaluate (ref, {tests.back ()}, variants, settings.num_threads, match_seconds);
        json level = {{"sigma", std::stod (name.substr (5))},
                      {"descriptor", descriptor},
                      {"score", primary},
                      {"classes", {{cls, classJson (r, primary)}}}};
        level["mean"] = {{"p1", level["classes"][cls]["p1"]},
                         {"p5", level["classes"][cls]["p5"]},
                         {"p15", level["classes"][cls]["p15"]}};
        json ablation = json::object ();
        for (const auto& v : variants)
          ablation[variantName (v)] = {{"p1", r.curves.at (variantName (v))[0]},
                                       {"p15", r.curves.at (variantName (v))[std::min<int> (
                                                   14, r.curves.at (variantName (v)).size () - 1)]}};
        level["ablation"] = ablation;
        noise_levels.push_back (level);
        results[name] = r;
        order.push_back (name);
        tests.clear ();
      }
    }
    if (!noise_mode) {
      results[cls] = evaluate (ref, tests, variants, settings.num_threads, match_seconds);
      order.push_back (cls);
    }
  }
  describe_seconds = total.seconds () - match_seconds;

  // Report.
  json out = {{"descriptor", descriptor}, {"score", primary}, {"normalized", score.normalized}};
  out["settings"] = {{"support_ratio", settings.support_ratio},
                     {"support_radius", settings.support_radius},
                     {"use_saliency", settings.observations.use_saliency},
                     {"max_keypoints", settings.saliency.max_keypoints},
                     {"threads", settings.num_threads},
                     {"seed", settings.seed}};
  out["classes"] = json::object ();
  std::printf ("\n%-14s %5s %7s %7s %7s\n", "class", "kp", "P@1", "P@5", "P@15");
  std::map<std::string, double> mean_sum;
  for (const auto& name : order) {
    const json c = classJson (results[name], primary);
    out["classes"][name] = c;
    std::printf ("%-14s %5d %7.3f %7.3f %7.3f\n", name.c_str (), results[name].keypoints,
                 c["p1"].get<double> (), c["p5"].get<double> (), c["p15"].get<double> ());
    for (const char* k : {"p1", "p5", "p15"})
      mean_sum[k] += c[k].get<double> () / order.size ();
  }
  out["mean"] = {{"p1", mean_sum["p1"]}, {"p5", mean_sum["p5"]}, {"p15", mean_sum["p15"]}};
  std::printf ("%-14s %5s %7.3f %7.3f %7.3f   (score %s)\n", "mean", "", mean_sum["p1"],
               mean_sum["p5"], mean_sum["p15"], primary.c_str ());

  // Ablation: every score x normalisation on the same descriptors.
  json ablation = json::object ();
  std::printf ("\nablation (mean over %s):\n%-24s %7s %7s %7s\n", noise_mode ? "noise levels" : "classes",
               "score", "P@1", "P@5", "P@15");
  for (const auto& v : variants) {
    double p1 = 0, p5 = 0, p15 = 0;
    for (const auto& name : order) {
      const json c = classJson (results[name], variantName (v));
      p1 += c["p1"].get<double> () / order.size ();
      p5 += c["p5"].get<double> () / order.size ();
      p15 += c["p15"].get<double> () / order.size ();
    }
    ablation[variantName (v)] = {{"p1", p1}, {"p5", p5}, {"p15", p15}};
    std::printf ("%-24s %7.3f %7.3f %7.3f\n", variantName (v).c_str (), p1, p5, p15);
  }
  out["ablation"] = ablation;
  if (noise_mode)
    out["noise_levels"] = noise_levels;
  out["seconds"] = {{"describe", describe_seconds},
                    {"match", match_seconds},
                    {"total", total.seconds ()},
                    {"describe_ms_per_keypoint", 1000.0 * describe_seconds / std::max<std::size_t> (1, described)},
                    {"stages_cpu",
                     {{"curvature", timings.curvature},
                      {"saliency", timings.saliency},
                      {"rings", timings.rings},
                      {"observations", timings.observations},
                      {"hmm", timings.hmm}}}};
  std::printf ("\ndescribe %.1f s (%zu keypoint descriptions, %.1f ms each), match %.1f s\n",
               describe_seconds, described, 1000.0 * describe_seconds / std::max<std::size_t> (1, described),
               match_seconds);
  if (!apps::writeJson (out_path, out))
    return 1;
  if (!plot_path.empty ()) {
    std::vector<apps::Curve> curves;
    for (const auto& name : order) {
      apps::Curve c;
      c.name = name;
      const auto& y = results[name].curves.at (primary);
      for (std::size_t p = 0; p < y.size (); ++p) {
        c.x.push_back (p + 1);
        c.y.push_back (y[p]);
      }
      curves.push_back (c);
    }
    if (!apps::plotCurves (plot_path, "MC-HMM precision on TOSCA (" + primary + ")", "rank P",
                           "precision(P)", curves, "set yrange [0:1.02]\nset xrange [1:30]"))
      return 1;
  }
  return 0;
}
