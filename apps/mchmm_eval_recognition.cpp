// mchmm_eval_recognition: recognition rate vs occlusion on generated scenes (GitHub
// issues #7, #17), MC-HMM recognition by fitting against PCL's SHOT + GC, RoPS + GC and
// FPFH + SampleConsensusPrerejective pipelines (same ICP and verification) in the same
// run. The scoring lives in the evaluation harness
// (evaluation/recognition_benchmark.h); this file reads the scenes and their truth,
// loads the model library, interleaves the methods scene by scene, and writes the
// result.
#include <pcl_mchmm/evaluation/recognition_benchmark.h>
#include <pcl_mchmm/recognition/scene_truth.h>

#include "app_common.h"
#include "recognition_app_common.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <memory>
#include <sstream>

using namespace pcl_mchmm;
namespace po = boost::program_options;
using recognition::DescriptorType;
using recognition::GroupingType;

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
  std::vector<std::unique_ptr<evaluation::RecognitionMethodRun>> runs;
  runs.push_back (std::make_unique<evaluation::RecognitionMethodRun> (
      descriptor, grouping, settings, diagnose));
  for (DescriptorType b : baselines)
    runs.push_back (std::make_unique<evaluation::RecognitionMethodRun> (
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
    if (!apps::loadLibrary (r->recognizer(), models, model_size, cache))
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
      if (!r->runScene (
              scenes[i], truths[i], scene, load_seconds, &error, &std::cerr)) {
        std::cerr << "error: " << error << "\n";
        return 1;
      }
  }
  std::vector<apps::Curve> curves (runs.size());
  auto finish = [&] (std::size_t k) {
    curves[k].name = runs[k]->label();
    return runs[k]->finish (model_size, curves[k].x, curves[k].y, &std::cerr);
  };
  nlohmann::json result = finish (0);
  result["baselines"] = nlohmann::json::array();
  for (std::size_t k = 1; k < runs.size(); ++k) {
    nlohmann::json b = finish (k);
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
