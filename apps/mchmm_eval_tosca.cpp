// mchmm_eval_tosca: the paper's TOSCA matching protocol (§4.1) for MC-HMM and the
// baselines (method.md §8): geodesic spin images, the exponential map descriptor, and
// PCL's SHOT, FPFH, spin images and RoPS, all on the same keypoints, with the same
// support radius and the same ranking code. The protocol lives in the evaluation
// library (evaluation/tosca_protocol.h, descriptor_engines.h, ranking.h); this file
// parses the command line, runs it, prints and writes.
#include <pcl_mchmm/common/data_directory.h>
#include <pcl_mchmm/evaluation/tosca_protocol.h>

#include <pcl/console/print.h>

#include "app_common.h"
#include <sys/stat.h>

#include <algorithm>
#include <iostream>

using namespace pcl_mchmm;
using namespace pcl_mchmm::evaluation;
using nlohmann::json;

namespace {

bool
makeDirectory (const std::string& dir)
{
  if (dir.empty())
    return true;
  struct stat st;
  if (stat (dir.c_str(), &st) == 0)
    return S_ISDIR (st.st_mode);
  const auto slash = dir.find_last_of ('/');
  if (slash != std::string::npos && slash > 0 && !makeDirectory (dir.substr (0, slash)))
    return false;
  return mkdir (dir.c_str(), 0755) == 0;
}

apps::Curve
curveOf (const std::string& label, const std::vector<double>& y)
{
  apps::Curve c;
  c.name = label;
  for (std::size_t p = 0; p < y.size(); ++p) {
    c.x.push_back (p + 1);
    c.y.push_back (y[p]);
  }
  return c;
}

} // namespace

int
run (int argc, char** argv)
{
  apps::CommandLine cli (
      "--out RESULT.json [options]\n       mchmm_eval_tosca --descriptor all --out-dir "
      "DIR [options]",
      "TOSCA point-to-point matching (Castellani et al. 2011, \u00a74.1): keypoints "
      "are the "
      "MC-HMM saliency keypoints\nof each class's pose 0; their correspondents on the "
      "other poses are the same vertex indices. Every\ndescriptor describes the same "
      "keypoints with the same support radius d_K (5% of the reference's\nbounding-box "
      "diagonal, or --support-radius); each reference keypoint ranks all test "
      "keypoints "
      "by the\ndescriptor's cost; precision(P) is the fraction whose true "
      "correspondent "
      "ranks within the first P,\naveraged over the test poses.");
  ToscaSettings tosca;
  tosca.data_dir = dataPath ("tosca");
  std::string out_path, out_dir, plot_path, classes_arg = "cat,centaur,david,dog";
  std::string descriptor_arg = "mchmm", noise_arg, radius_scale_arg,
              baseline_smoothing_arg;
  features::MCHMMSettings& settings = tosca.descriptor;
  cli.add() ("data", apps::bound (tosca.data_dir, "DIR"), "TOSCA folder") (
      "descriptor",
      apps::bound (descriptor_arg, "NAME"),
      "mchmm, gsi, emd, shot, fpfh, spin, rops, a comma-separated list, or all") (
      "out,o", apps::optional (out_path, "FILE"), "result JSON (one descriptor)") (
      "out-dir",
      apps::optional (out_dir, "DIR"),
      "several descriptors: DIR/RESULT_<name>.json, DIR/RESULTS.md (table) and one PNG "
      "of all precision curves per class (or per noise level)") (
      "classes", apps::bound (classes_arg, "LIST"), "comma-separated classes") (
      "plot",
      apps::optional (plot_path, "FILE.png"),
      "precision curves, one per class (one descriptor)") (
      "noise",
      apps::optional (noise_arg, "LIST"),
      "noise experiment instead: david0 against seeded noisy copies, sigma in TOSCA "
      "units (e.g. 0.25,0.5,0.75,1.0)") ("noise-class",
                                         apps::bound (tosca.noise_class, "C"),
                                         "class of the noise experiment") (
      "gsi-lambda",
      apps::bound (tosca.gsi_lambda, "L"),
      "GSI: lambda of C = atanh(R)^2 - lambda/(N-3)") (
      "baseline-smoothing",
      apps::optional (baseline_smoothing_arg, "S"),
      "every descriptor but MC-HMM describes a Taubin-smoothed copy of each mesh, "
      "smoothing length S ring spacings (the rule of --smoothing-scale), or 'same' "
      "for MC-HMM's own length in this run (default: none)") (
      "radius-scale",
      apps::optional (radius_scale_arg, "LIST"),
      "support radius per descriptor in units of d_K, \"shot:0.5,emd:0.5\", or one "
      "number for every descriptor but MC-HMM (default: all at d_K; the keypoints "
      "stay)") (
      "csls",
      apps::bound (tosca.csls_k, "K"),
      "rank every descriptor's costs after CSLS hubness reduction, 2 c(i,j) - "
      "mean of row i's K smallest - mean of column j's K smallest (0 = off)");
  // The paper's protocol: the axis-aligned box for d_K and the detector's scale.
  apps::addDescriptorOptions (cli, settings, applyToscaDescriptorDefaults);
  apps::addScoreOptions (cli, tosca.score);
  if (const auto status = cli.parse (argc, argv))
    return *status;
  tosca.score.num_threads = settings.num_threads;
  if (baseline_smoothing_arg == "same")
    tosca.baseline_smoothing = settings.smoothing_scale;
  else if (!baseline_smoothing_arg.empty()) {
    std::size_t used = 0;
    try {
      tosca.baseline_smoothing = std::stod (baseline_smoothing_arg, &used);
    }
    catch (const std::exception&) {
      used = 0;
    }
    if (used != baseline_smoothing_arg.size() || !(tosca.baseline_smoothing >= 0.0) ||
        !std::isfinite (tosca.baseline_smoothing)) {
      pcl::console::print_error (
          "error: --baseline-smoothing must be a number >= 0 or 'same'\n");
      return 2;
    }
  }
  if (tosca.csls_k < 0) {
    pcl::console::print_error ("error: --csls must be >= 0\n");
    return 2;
  }

  const std::vector<std::string>& kAllDescriptors = allDescriptorNames();
  const std::vector<std::string> names =
      descriptor_arg == "all" ? kAllDescriptors : splitList (descriptor_arg);
  if (names.empty()) {
    pcl::console::print_error ("error: --descriptor needs a name (see --help)\n");
    return 2;
  }
  for (const auto& n : names)
    if (std::find (kAllDescriptors.begin(), kAllDescriptors.end(), n) ==
        kAllDescriptors.end()) {
      pcl::console::print_error ("error: unknown --descriptor %s (mchmm, gsi, emd, "
                                 "shot, fpfh, spin, rops, all)\n",
                                 n.c_str());
      return 2;
    }
  {
    std::string error;
    if (!radius_scale_arg.empty() &&
        !parseRadiusScales (
            radius_scale_arg, kAllDescriptors, tosca.radius_scales, error)) {
      pcl::console::print_error ("error: %s\n", error.c_str());
      return 2;
    }
  }
  if (names.size() > 1 && out_dir.empty()) {
    pcl::console::print_error (
        "error: several descriptors need --out-dir DIR (see --help)\n");
    return 2;
  }
  if (names.size() == 1 && out_path.empty() && out_dir.empty()) {
    pcl::console::print_error (
        "error: --out RESULT.json (or --out-dir DIR) is required (see --help)\n");
    return 2;
  }
  if (!out_dir.empty() && !makeDirectory (out_dir)) {
    pcl::console::print_error ("error: cannot create %s\n", out_dir.c_str());
    return 1;
  }
  if (!apps::prepareOutputPath (out_path) || !apps::prepareOutputPath (plot_path))
    return 1;

  tosca.descriptors = names;
  tosca.classes = splitList (classes_arg);
  tosca.noise_levels = splitList (noise_arg);
  const bool noise_mode = tosca.noiseMode();
  const std::string& noise_class = tosca.noise_class;
  apps::Stopwatch total;
  std::vector<DescriptorRun> runs;
  {
    std::string error;
    if (!runToscaProtocol (tosca, runs, &error, &std::cerr)) {
      pcl::console::print_error ("error: %s\n", error.c_str());
      return 1;
    }
  }

  // Report: one JSON per descriptor (the MC-HMM shape), the table, the plots.
  for (const auto& run : runs) {
    const json out = resultJson (run, tosca);
    std::printf ("\n== %s (%s)\n%-14s %5s %7s %7s %7s %9s\n",
                 run.engine->name().c_str(),
                 run.engine->primary().c_str(),
                 "class",
                 "kp",
                 "P@1",
                 "P@5",
                 "P@15",
                 "match s");
    for (const auto& name : run.order) {
      const json& c = out["classes"][name];
      std::printf ("%-14s %5d %7.3f %7.3f %7.3f %9.2f\n",
                   name.c_str(),
                   c["keypoints"].get<int>(),
                   c["p1"].get<double>(),
                   c["p5"].get<double>(),
                   c["p15"].get<double>(),
                   c["match_seconds"].get<double>());
      if (c.contains ("keypoints_with_mirror_twin"))
        std::printf (
            "  mirror twins: %d of %d keypoints; rank-1 misses %d, of which %d "
            "to the twin\n",
            c["keypoints_with_mirror_twin"].get<int>(),
            c["keypoints"].get<int>(),
            c["rank1_misses"].get<int>(),
            c["rank1_misses_to_mirror_twin"].get<int>());
    }
    std::printf ("%-14s %5s %7.3f %7.3f %7.3f\n",
                 "mean",
                 "",
                 out["mean"]["p1"].get<double>(),
                 out["mean"]["p5"].get<double>(),
                 out["mean"]["p15"].get<double>());
    if (run.engine->variants().size() > 1) {
      std::printf ("ablation (mean over %s):\n",
                   noise_mode ? "noise levels" : "classes");
      for (const auto& [v, a] : out["ablation"].items())
        std::printf ("  %-24s %7.3f %7.3f %7.3f\n",
                     v.c_str(),
                     a["p1"].get<double>(),
                     a["p5"].get<double>(),
                     a["p15"].get<double>());
    }
    std::printf (
        "describe %.1f s (%zu keypoint descriptions, %.1f ms each), match %.1f s\n",
        run.describe_seconds,
        run.described,
        1000.0 * run.describe_seconds / std::max<std::size_t> (1, run.described),
        run.match_seconds);
    const std::string path = names.size() == 1 && !out_path.empty()
                                 ? out_path
                                 : out_dir + "/RESULT_" + run.engine->name() + ".json";
    if (!apps::writeJson (path, out))
      return 1;
  }
  std::cerr << "total " << total.seconds() << " s\n";
  if (!out_dir.empty() && runs.size() > 1) {
    const std::string table = markdownTable (runs, noise_mode);
    std::printf ("\n%s", table.c_str());
    if (!apps::writeJson (out_dir + "/RESULTS.json", {{"table_markdown", table}}))
      return 1;
    FILE* f = std::fopen ((out_dir + "/RESULTS.md.tmp").c_str(), "w");
    if (!f || std::fputs (table.c_str(), f) < 0 || std::fclose (f) != 0 ||
        std::rename ((out_dir + "/RESULTS.md.tmp").c_str(),
                     (out_dir + "/RESULTS.md").c_str()) != 0) {
      pcl::console::print_error ("error: cannot write %s/RESULTS.md\n",
                                 out_dir.c_str());
      return 1;
    }
    for (const auto& key : runs.front().order) {
      std::vector<apps::Curve> curves;
      for (const auto& run : runs)
        curves.push_back (
            curveOf (run.engine->name(),
                     run.results.at (key).curves.at (run.engine->primary())));
      const std::string title =
          noise_mode
              ? "TOSCA " + noise_class + "0 + noise " + key.substr (5) + " (units)"
              : "TOSCA " + key + ": precision(P), all descriptors";
      if (!apps::plotCurves (
              out_dir + "/" + (noise_mode ? "noise_" + key : "tosca_" + key) + ".png",
              title,
              "rank P",
              "precision(P)",
              curves,
              "set yrange [0:1.02]\nset xrange [1:30]\nset key right bottom"))
        return 1;
    }
  }
  if (!plot_path.empty()) {
    std::vector<apps::Curve> curves;
    for (const auto& run : runs)
      for (const auto& name : run.order)
        curves.push_back (
            curveOf (runs.size() > 1 ? run.engine->name() + " " + name : name,
                     run.results.at (name).curves.at (run.engine->primary())));
    if (!apps::plotCurves (plot_path,
                           "Precision on TOSCA (" + runs.front().engine->primary() +
                               ")",
                           "rank P",
                           "precision(P)",
                           curves,
                           "set yrange [0:1.02]\nset xrange [1:30]"))
      return 1;
  }
  return 0;
}

int
main (int argc, char** argv)
{
  return apps::guardedMain (argc, argv, run);
}
