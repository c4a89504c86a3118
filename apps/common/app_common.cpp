#include "app_common.h"

#include <pcl_mchmm/common/atomic_write.h>
#include <pcl_mchmm/common/gnuplot.h>
#include <pcl_mchmm/io/mesh_io.h>

#include <pcl/console/parse.h>
#include <pcl/console/print.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>

namespace pcl_mchmm {
namespace apps {

bool
loadMesh (const std::string& path, mesh::TriangleMesh& mesh, bool verbose)
{
  std::string error;
  if (!io::loadTriangleMesh (path, mesh, &error)) {
    pcl::console::print_error ("error: %s\n", error.c_str());
    return false;
  }
  if (verbose)
    pcl::console::print_info (
        "%s: %d vertices, %d faces, diagonal %.4g, mean edge %.4g; %s\n",
        path.c_str(),
        mesh.numVertices(),
        mesh.numFaces(),
        mesh.boundingBoxDiagonal(),
        mesh.meanEdgeLength(),
        mesh.diagnostics().summary().c_str());
  return true;
}

void
parsePresetFlags (int argc, char** argv, features::MCHMMSettings& settings)
{
  std::string preset;
  if (pcl::console::parse_argument (argc, argv, "--preset", preset) >= 0 &&
      !features::MCHMMSettings::fromPreset (preset, settings)) {
    pcl::console::print_error ("error: unknown --preset '%s' (default, paper, v1)\n",
                               preset.c_str());
    std::exit (2);
  }
  std::string rows;
  if (pcl::console::parse_argument (argc, argv, "--observations", rows) >= 0) {
    std::string error;
    if (!geodesic::parseObservationList (rows, settings.observations.rows, &error)) {
      pcl::console::print_error ("error: --observations: %s\n", error.c_str());
      std::exit (2);
    }
  }
}

features::MCHMMSettings
parseDescriptorSettings (int argc, char** argv, const features::MCHMMSettings& defaults)
{
  features::MCHMMSettings settings = defaults;
  parsePresetFlags (argc, argv, settings);
  pcl::console::parse_argument (argc, argv, "--support-ratio", settings.support_ratio);
  pcl::console::parse_argument (
      argc, argv, "--support-radius", settings.support_radius);
  int threads = settings.num_threads;
  pcl::console::parse_argument (argc, argv, "--threads", threads);
  settings.num_threads = std::max (1, threads);
  long seed = static_cast<long> (settings.seed);
  pcl::console::parse_argument (argc, argv, "--seed", seed);
  settings.seed = static_cast<std::uint64_t> (seed);
  pcl::console::parse_argument (
      argc, argv, "--max-keypoints", settings.saliency.max_keypoints);
  pcl::console::parse_argument (
      argc, argv, "--curvature-radius-factor", settings.curvature.radius_factor);
  pcl::console::parse_argument (
      argc, argv, "--curvature-radius-ratio", settings.curvature_radius_ratio);
  pcl::console::parse_argument (
      argc, argv, "--smoothing-scale", settings.smoothing_scale);
  pcl::console::parse_argument (
      argc, argv, "--tangent-span", settings.observations.tangent_span);
  pcl::console::parse_argument (argc, argv, "--hmm-restarts", settings.hmm.restarts);
  pcl::console::parse_argument (argc, argv, "--hmm-states", settings.hmm.num_states);
  pcl::console::parse_argument (
      argc, argv, "--hmm-iterations", settings.hmm.max_iterations);
  pcl::console::parse_argument (
      argc, argv, "--kmeans-restarts", settings.hmm.kmeans_restarts);
  pcl::console::parse_argument (argc, argv, "--hmm-tolerance", settings.hmm.tolerance);
  return settings;
}

std::string
descriptorSettingsHelp (const features::MCHMMSettings& d)
{
  const features::MCHMMSettings p = features::MCHMMSettings::paper();
  std::ostringstream h;
  h << "  --preset NAME        descriptor preset: default (v2), paper (observations "
    << geodesic::toString (p.observations.rows) << ") or v1 (the first wave's)\n"
    << "  --observations LIST  observation rows, comma-separated from si, bv, sv, nd, "
       "slope, rslope, dsi, rho, pdir, 0\n"
    << "                       (default " << geodesic::toString (d.observations.rows)
    << "; signatures need 4 rows)\n"
    << "  --support-ratio F    support radius d_K as a fraction of the bounding-box "
       "diagonal (default "
    << d.support_ratio << ")\n"
    << "  --support-radius R   absolute support radius d_K in mesh units (overrides "
       "--support-ratio)\n"
    << "  --max-keypoints M    cap on detected keypoints (default "
    << d.saliency.max_keypoints << ")\n"
    << "  --curvature-radius-factor C  quadric-fit radius in mean edge lengths "
       "(default "
    << d.curvature.radius_factor << ")\n"
    << "  --curvature-radius-ratio Q   quadric-fit radius as a fraction of d_K; > 0 "
       "overrides the factor (default "
    << d.curvature_radius_ratio << ")\n"
    << "  --smoothing-scale S  describe on a Taubin-smoothed copy, smoothing length S "
       "ring spacings (default "
    << d.smoothing_scale << " = none)\n"
    << "  --tangent-span L     chord of the ring tangent (slope, rslope, dsi) in ring "
       "spacings (default "
    << d.observations.tangent_span << ")\n"
    << "  --hmm-states N       HMM states (default " << d.hmm.num_states
    << "; signatures need 6)\n"
    << "  --hmm-restarts R     EM restarts per keypoint (default " << d.hmm.restarts
    << ")\n"
    << "  --hmm-iterations I   EM iterations cap (default " << d.hmm.max_iterations
    << ")\n"
    << "  --kmeans-restarts K  k-means runs per EM restart for the initialisation "
       "(default "
    << d.hmm.kmeans_restarts << ")\n"
    << "  --hmm-tolerance E    EM stops when the gain per observation is below E nats "
       "(default "
    << d.hmm.tolerance << ")\n"
    << "  --threads N          OpenMP threads (default " << d.num_threads
    << "; results do not depend on it)\n"
    << "  --seed S             seed of the HMM initialisation (default " << d.seed
    << ")\n";
  return h.str();
}

bool
parseScoreSettings (int argc, char** argv, hmm::ScoreMatrixSettings& settings)
{
  std::string name = hmm::toString (settings.type);
  pcl::console::parse_argument (argc, argv, "--score", name);
  if (!hmm::parseScoreType (name, settings.type)) {
    pcl::console::print_error ("error: unknown --score '%s' (one-sided, smyth, jr)\n",
                               name.c_str());
    return false;
  }
  if (pcl::console::find_switch (argc, argv, "--unnormalized"))
    settings.normalized = false;
  pcl::console::parse_argument (argc, argv, "--prefilter", settings.prefilter_top_k);
  int threads = settings.num_threads;
  pcl::console::parse_argument (argc, argv, "--threads", threads);
  settings.num_threads = std::max (1, threads);
  return true;
}

bool
prepareOutputPath (const std::string& path)
{
  if (path.empty())
    return true;
  const std::filesystem::path folder =
      std::filesystem::absolute (std::filesystem::path (path)).parent_path();
  std::error_code ec;
  std::filesystem::create_directories (folder, ec);
  const std::filesystem::path probe = folder / ".pcl_mchmm_write_probe";
  std::FILE* f = std::fopen (probe.c_str(), "wb");
  if (f == nullptr) {
    pcl::console::print_error (
        "error: cannot write into %s (for %s)\n", folder.c_str(), path.c_str());
    return false;
  }
  std::fclose (f);
  std::filesystem::remove (probe, ec);
  return true;
}

bool
writeJson (const std::string& path, const nlohmann::json& json)
{
  std::string error;
  if (!writeTextAtomically (path, json.dump (2) + "\n", &error)) {
    pcl::console::print_error ("error: %s\n", error.c_str());
    return false;
  }
  return true;
}

namespace {

/// Renders through the library (pcl_mchmm/common/gnuplot.h): the PNG path never enters
/// the script, and the PNG appears atomically.
bool
runGnuplot (const std::string& png_path, const std::string& script)
{
  std::string error;
  if (!renderGnuplotPNG (png_path, script, 900, 600, &error)) {
    pcl::console::print_error ("error: %s\n", error.c_str());
    return false;
  }
  return true;
}

/// Titles and labels may come from file names: quoted, never spliced raw.
std::string
plotHeader (const std::string& title,
            const std::string& xlabel,
            const std::string& ylabel)
{
  return "set title " + gnuplotQuote (title) + "\nset xlabel " + gnuplotQuote (xlabel) +
         "\nset ylabel " + gnuplotQuote (ylabel) + "\n";
}

} // namespace

bool
plotMatrix (const std::string& png_path,
            const std::string& title,
            const std::string& xlabel,
            const std::string& ylabel,
            const std::string& matrix_rows,
            const std::string& extra_commands)
{
  return runGnuplot (png_path,
                     plotHeader (title, xlabel, ylabel) + extra_commands +
                         "\nplot '-' matrix with image notitle\n" + matrix_rows +
                         "e\n");
}

bool
plotCurves (const std::string& png_path,
            const std::string& title,
            const std::string& xlabel,
            const std::string& ylabel,
            const std::vector<Curve>& curves,
            const std::string& extra_commands)
{
  std::ostringstream script;
  script << plotHeader (title, xlabel, ylabel) << "set grid\nset key bottom right\n"
         << extra_commands << "\nplot ";
  for (std::size_t c = 0; c < curves.size(); ++c)
    script << (c ? ", " : "") << "'-' with linespoints title "
           << gnuplotQuote (curves[c].name);
  script << "\n";
  for (const auto& curve : curves) {
    for (std::size_t i = 0; i < curve.x.size(); ++i)
      script << std::setprecision (10) << curve.x[i] << ' ' << curve.y[i] << '\n';
    script << "e\n";
  }
  return runGnuplot (png_path, script.str());
}

bool
wantsHelp (int argc, char** argv)
{
  return pcl::console::find_switch (argc, argv, "-h") ||
         pcl::console::find_switch (argc, argv, "--help");
}

} // namespace apps
} // namespace pcl_mchmm
