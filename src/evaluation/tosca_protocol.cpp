#include <pcl_mchmm/evaluation/ranking.h>
#include <pcl_mchmm/evaluation/stopwatch.h>
#include <pcl_mchmm/evaluation/tosca_protocol.h>
#include <pcl_mchmm/io/mesh_io.h>
#include <pcl_mchmm/mesh/bounding_box.h>
#include <pcl_mchmm/mesh/primitives.h>

#include <dirent.h>

#include <algorithm>
#include <cstdio>
#include <ostream>
#include <regex>
#include <sstream>

namespace pcl_mchmm {
namespace evaluation {

using nlohmann::json;

namespace {

std::string
fmt (double x, int digits = 2)
{
  char buf[32];
  std::snprintf (buf, sizeof (buf), "%.*f", digits, x);
  return buf;
}

bool
fail (std::string* error, const std::string& message)
{
  if (error)
    *error = message;
  return false;
}

/// Adds one test pose (or noise level) of `key` to `r`: the precision curve of every
/// ranking variant, weighted 1 / tests_in_key, and (twins given) the rank-1 misses.
void
accumulate (DescriptorRun& run,
            ClassResult& r,
            const Described& ref,
            const Described& test,
            int tests_in_key,
            int csls_k,
            const std::vector<int>* twins)
{
  Stopwatch watch;
  auto costs = run.engine->costs (ref, test);
  if (csls_k > 0)
    for (auto& entry : costs)
      entry.second = cslsCost (entry.second, csls_k);
  const double seconds = watch.seconds();
  run.match_seconds += seconds;
  r.match_seconds += seconds;
  const int length = std::max (1, r.keypoints);
  for (const auto& [variant, cost] : costs) {
    auto& acc = r.curves[variant];
    acc.resize (length, 0.0);
    const auto curve = precisionCurve (trueRanks (cost, ref.valid), length);
    for (int p = 0; p < length; ++p)
      acc[p] += curve[p] / tests_in_key;
  }
  if (twins) {
    const Rank1Misses misses =
        countRank1Misses (costs.at (run.engine->primary()), ref.valid, *twins);
    r.rank1_misses += misses.misses;
    r.rank1_misses_to_mirror_twin += misses.to_mirror_twin;
  }
  ++r.tests;
}

/// One noise level's entry of DescriptorRun::noise_levels.
nlohmann::json
noiseLevelJson (const DescriptorRun& run,
                const ClassResult& r,
                const std::string& cls,
                double sigma)
{
  const std::string primary = run.engine->primary();
  nlohmann::json level = {{"sigma", sigma},
                          {"descriptor", run.engine->name()},
                          {"score", primary},
                          {"classes", {{cls, classJson (r, primary)}}}};
  level["mean"] = {{"p1", level["classes"][cls]["p1"]},
                   {"p5", level["classes"][cls]["p5"]},
                   {"p15", level["classes"][cls]["p15"]}};
  nlohmann::json ablation = nlohmann::json::object();
  for (const auto& v : run.engine->variants())
    ablation[v] = {
        {"p1", r.curves.at (v)[0]},
        {"p15", r.curves.at (v)[std::min<int> (14, r.curves.at (v).size() - 1)]}};
  level["ablation"] = ablation;
  return level;
}

} // namespace

void
applyToscaDescriptorDefaults (features::MCHMMSettings& settings)
{
  settings.support_box = mesh::BoundingBoxType::AxisAligned;
  settings.saliency.diagonal_box = mesh::BoundingBoxType::AxisAligned;
  settings.saliency.break_rounding_ties = false;
}

std::vector<std::pair<int, std::string>>
poseFiles (const std::string& dir, const std::string& cls)
{
  std::vector<std::pair<int, std::string>> poses;
  const std::regex pattern (cls + "([0-9]+)\\.off");
  if (DIR* d = opendir (dir.c_str())) {
    while (dirent* e = readdir (d)) {
      std::smatch m;
      const std::string name = e->d_name;
      if (std::regex_match (name, m, pattern))
        poses.emplace_back (std::stoi (m[1]), dir + "/" + name);
    }
    closedir (d);
  }
  std::sort (poses.begin(), poses.end());
  return poses;
}

bool
runToscaProtocol (const ToscaSettings& tosca,
                  std::vector<DescriptorRun>& runs,
                  std::string* error,
                  std::ostream* log)
{
  const features::MCHMMSettings& settings = tosca.descriptor;
  std::ostringstream discard;
  std::ostream& out = log ? *log : discard;
  runs.clear();
  for (const auto& n : tosca.descriptors) {
    runs.emplace_back();
    runs.back().engine = makeEngine (n, settings, tosca.score, tosca.gsi_lambda);
    if (!runs.back().engine)
      return fail (error, "unknown descriptor " + n);
    runs.back().engine->setLog (log);
  }
  std::vector<std::unique_ptr<Described>> refs (runs.size());

  const bool noise_mode = tosca.noiseMode();
  const std::vector<std::string> classes =
      noise_mode ? std::vector<std::string>{tosca.noise_class} : tosca.classes;
  for (const auto& cls : classes) {
    const auto poses = poseFiles (tosca.data_dir, cls);
    if (poses.empty() || (!noise_mode && poses.size() < 2))
      return fail (error,
                   "no " + cls + " poses (" + cls + "0.off, ...) in " + tosca.data_dir);
    auto ref_mesh = std::make_shared<mesh::TriangleMesh>();
    std::string why;
    if (!io::loadTriangleMesh (poses[0].second, *ref_mesh, &why))
      return fail (error, why);
    // One d_K per class, the reference's (method.md §0), for every pose and every
    // descriptor.
    const double d_k =
        settings.support_radius > 0.0
            ? settings.support_radius
            : settings.support_ratio *
                  mesh::boundingBoxDiagonal (*ref_mesh, settings.support_box);
    out << "[" << cls << "] reference " << poses[0].second << ": "
        << ref_mesh->numVertices() << " vertices, d_K = " << d_k << "\n";

    // Keypoints: the MC-HMM saliency keypoints of the reference (the same for every
    // descriptor). The describer that found them is reused by MC-HMM, so its
    // curvature/saliency time counts as MC-HMM's.
    Stopwatch detect_watch;
    features::MCHMMSettings ref_settings = settings;
    ref_settings.support_radius = d_k;
    auto detector = std::make_shared<features::MCHMMDescriber> (ref_settings);
    if (!detector->setMesh (ref_mesh, &why))
      return fail (error, why);
    const double detect_seconds = detect_watch.seconds();
    const std::vector<int> keypoints = detector->saliency().keypoints;
    out << "  " << keypoints.size() << " keypoints (" << detect_seconds << " s)\n";

    const std::vector<int> twins =
        noise_mode ? std::vector<int>{} : mirrorTwins (*ref_mesh, keypoints, d_k);

    const MeshContext ref_ctx{poses[0].second, ref_mesh, d_k, detector};
    const MeshContext ref_baseline = baselineSurface (
        ref_ctx, tosca.baseline_smoothing, settings.rings.num_rings, log);
    for (std::size_t e = 0; e < runs.size(); ++e) {
      DescriptorRun& run = runs[e];
      Stopwatch w;
      refs[e] = run.engine->describe (
          viewFor (run.engine->name(), ref_ctx, ref_baseline, tosca.radius_scales),
          keypoints,
          &why);
      if (!refs[e])
        return fail (error, why);
      const double s =
          w.seconds() + (run.engine->name() == "mchmm" ? detect_seconds : 0.0);
      run.describe_seconds += s;
      run.described += keypoints.size();
      out << "  " << run.engine->name() << ": "
          << std::count (refs[e]->valid.begin(), refs[e]->valid.end(), 1) << " valid ("
          << s << " s)\n";
    }

    std::vector<std::pair<std::string, std::string>> tests; // (key, file or sigma)
    if (noise_mode)
      for (const auto& s : tosca.noise_levels)
        tests.emplace_back ("sigma" + s, s);
    else
      for (std::size_t p = 1; p < poses.size(); ++p)
        tests.emplace_back (cls, poses[p].second);
    for (std::size_t e = 0; e < runs.size(); ++e) {
      DescriptorRun& run = runs[e];
      for (const auto& [key, what] : tests) {
        if (run.results.count (key))
          continue;
        ClassResult& r = run.results[key];
        r.keypoints = static_cast<int> (keypoints.size());
        r.valid_reference = static_cast<int> (
            std::count (refs[e]->valid.begin(), refs[e]->valid.end(), 1));
        r.support_radius = d_k;
        if (!noise_mode)
          r.keypoints_with_mirror_twin = static_cast<int> (std::count_if (
              twins.begin(), twins.end(), [] (int j) { return j >= 0; }));
        run.order.push_back (key);
      }
    }
    for (std::size_t t = 0; t < tests.size(); ++t) {
      const auto& [key, what] = tests[t];
      std::shared_ptr<mesh::TriangleMesh> m;
      if (noise_mode)
        m = std::make_shared<mesh::TriangleMesh> (
            mesh::addVertexNoise (*ref_mesh, std::stod (what), 1000 + t));
      else {
        m = std::make_shared<mesh::TriangleMesh>();
        if (!io::loadTriangleMesh (what, *m, &why))
          return fail (error, why);
        if (m->numVertices() != ref_mesh->numVertices())
          return fail (error,
                       what + " has " + std::to_string (m->numVertices()) +
                           " vertices, the reference " +
                           std::to_string (ref_mesh->numVertices()) +
                           ": TOSCA poses must share vertex indexing");
      }
      const MeshContext ctx{noise_mode ? key : what, m, d_k, nullptr};
      const MeshContext baseline = baselineSurface (
          ctx, tosca.baseline_smoothing, settings.rings.num_rings, log);
      for (std::size_t e = 0; e < runs.size(); ++e) {
        DescriptorRun& run = runs[e];
        Stopwatch w;
        const auto test = run.engine->describe (
            viewFor (run.engine->name(), ctx, baseline, tosca.radius_scales),
            keypoints,
            &why);
        if (!test)
          return fail (error, why);
        const double s = w.seconds();
        run.describe_seconds += s;
        run.described += keypoints.size();
        accumulate (run,
                    run.results[key],
                    *refs[e],
                    *test,
                    noise_mode ? 1 : static_cast<int> (tests.size()),
                    tosca.csls_k,
                    noise_mode ? nullptr : &twins);
        const auto& c = run.results[key].curves.at (run.engine->primary());
        out << "  test " << ctx.name << " " << run.engine->name() << ": "
            << std::count (test->valid.begin(), test->valid.end(), 1) << " valid (" << s
            << " s), P@1 so far "
            << c[0] * (noise_mode ? 1 : double (tests.size()) / (t + 1)) << "\n";
      }
    }
    if (noise_mode)
      for (auto& run : runs)
        for (const auto& [key, what] : tests)
          run.noise_levels.push_back (
              noiseLevelJson (run, run.results.at (key), cls, std::stod (what)));
    for (auto& ref : refs)
      ref.reset();
  }
  return true;
}

nlohmann::json
classJson (const ClassResult& r, const std::string& variant)
{
  const auto& c = r.curves.at (variant);
  auto at = [&] (int p) { return c[std::min<int> (p, c.size()) - 1]; };
  return {{"keypoints", r.keypoints},
          {"valid_reference_keypoints", r.valid_reference},
          {"support_radius", r.support_radius},
          {"p1", at (1)},
          {"p5", at (5)},
          {"p15", at (15)},
          {"match_seconds", r.match_seconds},
          {"curve", c}};
}

/// classJson plus the mirror-twin diagnostic when it was computed.
nlohmann::json
classJsonWithTwins (const ClassResult& r, const std::string& variant)
{
  nlohmann::json c = classJson (r, variant);
  if (r.keypoints_with_mirror_twin >= 0) {
    c["keypoints_with_mirror_twin"] = r.keypoints_with_mirror_twin;
    c["rank1_misses"] = r.rank1_misses;
    c["rank1_misses_to_mirror_twin"] = r.rank1_misses_to_mirror_twin;
  }
  return c;
}

nlohmann::json
resultJson (const DescriptorRun& run, const ToscaSettings& tosca)
{
  const features::MCHMMSettings& settings = tosca.descriptor;
  const bool noise_mode = tosca.noiseMode();
  const std::string primary = run.engine->primary();
  nlohmann::json out = {{"descriptor", run.engine->name()},
                        {"score", primary},
                        {"normalized", run.engine->normalized()}};
  out["settings"] = {
      {"support_ratio", settings.support_ratio},
      {"support_box", mesh::toString (settings.support_box)},
      {"support_radius", settings.support_radius},
      {"observations", geodesic::toString (settings.observations.rows)},
      {"tangent_span", settings.observations.tangent_span},
      {"curvature_radius_factor", settings.curvature.radius_factor},
      {"curvature_radius_ratio", settings.curvature_radius_ratio},
      {"second_curvature_radius_ratio", settings.second_curvature_radius_ratio},
      {"smoothing_scale", settings.smoothing_scale},
      {"max_keypoints", settings.saliency.max_keypoints},
      {"threads", settings.num_threads},
      {"seed", settings.seed},
      {"descriptor", run.engine->settingsJson()}};
  out["classes"] = json::object();
  std::map<std::string, double> mean_sum;
  for (const auto& name : run.order) {
    const nlohmann::json c = classJsonWithTwins (run.results.at (name), primary);
    out["classes"][name] = c;
    for (const char* k : {"p1", "p5", "p15"})
      mean_sum[k] += c[k].get<double>() / run.order.size();
  }
  out["mean"] = {
      {"p1", mean_sum["p1"]}, {"p5", mean_sum["p5"]}, {"p15", mean_sum["p15"]}};
  nlohmann::json ablation = nlohmann::json::object();
  for (const auto& v : run.engine->variants()) {
    double p1 = 0, p5 = 0, p15 = 0;
    for (const auto& name : run.order) {
      const nlohmann::json c = classJson (run.results.at (name), v);
      p1 += c["p1"].get<double>() / run.order.size();
      p5 += c["p5"].get<double>() / run.order.size();
      p15 += c["p15"].get<double>() / run.order.size();
    }
    ablation[v] = {{"p1", p1}, {"p5", p5}, {"p15", p15}};
  }
  out["ablation"] = ablation;
  if (noise_mode)
    out["noise_levels"] = run.noise_levels;
  out["seconds"] = {
      {"describe", run.describe_seconds},
      {"match", run.match_seconds},
      {"total", run.describe_seconds + run.match_seconds},
      {"describe_ms_per_keypoint",
       1000.0 * run.describe_seconds / std::max<std::size_t> (1, run.described)},
      {"described_keypoints", run.described},
      {"stages_cpu", run.engine->stagesJson()}};
  out["settings"]["radius_scale"] = tosca.radius_scales.of (run.engine->name());
  out["settings"]["csls_k"] = tosca.csls_k;
  if (run.engine->name() != "mchmm")
    out["settings"]["baseline_smoothing"] = tosca.baseline_smoothing;
  return out;
}

std::string
markdownTable (const std::vector<DescriptorRun>& runs, bool noise_mode)
{
  std::ostringstream md;
  const auto& order = runs.front().order;
  if (noise_mode)
    md << "| descriptor | score |";
  else
    md << "| descriptor | score |";
  for (const auto& name : order)
    md << " " << name << (noise_mode ? " P@1 / P@15 |" : " P@1 / P@5 / P@15 |");
  md << (noise_mode ? " mean P@1 / P@15 |" : " mean P@1 / P@5 / P@15 |")
     << " describe ms/keypoint |\n|---|---|";
  for (std::size_t k = 0; k <= order.size(); ++k)
    md << "---|";
  md << "---|\n";
  for (const auto& run : runs) {
    const std::string primary = run.engine->primary();
    md << "| " << run.engine->name() << " | " << primary << " |";
    double m1 = 0, m5 = 0, m15 = 0;
    for (const auto& name : order) {
      const nlohmann::json c = classJson (run.results.at (name), primary);
      const double p1 = c["p1"], p5 = c["p5"], p15 = c["p15"];
      m1 += p1 / order.size();
      m5 += p5 / order.size();
      m15 += p15 / order.size();
      md << " " << fmt (p1) << " / " << (noise_mode ? "" : fmt (p5) + " / ")
         << fmt (p15) << " |";
    }
    md << " **" << fmt (m1) << "** / " << (noise_mode ? "" : fmt (m5) + " / ")
       << fmt (m15) << " | "
       << fmt (1000.0 * run.describe_seconds / std::max<std::size_t> (1, run.described),
               1)
       << " |\n";
  }
  return md.str();
}

} // namespace evaluation
} // namespace pcl_mchmm
