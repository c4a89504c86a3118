#include "app_common.h"

#include <pcl_mchmm/common/atomic_write.h>
#include <pcl_mchmm/common/data_directory.h>
#include <pcl_mchmm/common/gnuplot.h>
#include <pcl_mchmm/io/mesh_io.h>

#include <pcl/console/print.h>
#include <pcl/exceptions.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <memory>
#include <sstream>
#include <thread>

namespace pcl_mchmm {
namespace apps {

bool
loadMesh (const std::string& path, mesh::TriangleMesh& mesh, bool verbose)
{
  std::string error, note;
  if (!io::loadTriangleMesh (path, mesh, &error, {}, {}, &note)) {
    pcl::console::print_error ("error: %s\n", error.c_str());
    return false;
  }
  if (verbose && !note.empty())
    pcl::console::print_info ("%s: %s\n", path.c_str(), note.c_str());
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

namespace {

/// Edit distance, to suggest the nearest valid flag for a mistyped one.
std::size_t
editDistance (const std::string& a, const std::string& b)
{
  std::vector<std::size_t> row (b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j)
    row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min (
          {row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = up;
    }
  }
  return row[b.size()];
}

} // namespace

CommandLine::CommandLine (std::string usage, std::string description)
: usage_ (std::move (usage))
, description_ (std::move (description))
, main_ ("Options", 100, 50)
, all_ ("", 100, 50)
{
  main_.add_options() ("help,h", "print this help (with every default) and exit");
}

po::options_description_easy_init
CommandLine::add()
{
  return main_.add_options();
}

void
CommandLine::addGroup (const po::options_description& group)
{
  groups_.push_back (group);
}

void
CommandLine::setPositionals (const std::string& name,
                             std::vector<std::string>& files,
                             int min,
                             int max)
{
  positional_name_ = name;
  positionals_ = &files;
  min_positionals_ = min;
  hidden_.add_options() (name.c_str(), po::value<std::vector<std::string>> (&files));
  positional_.add (name.c_str(), max);
}

void
CommandLine::addThreads (int& threads)
{
  threads = 0;
  main_.add_options() ("threads",
                       bound (threads, "N"),
                       "OpenMP threads: 0 = all cores (OMP_NUM_THREADS when set); "
                       "clamped to the cores; results do not depend on it");
  addCheck ([&threads] (const po::variables_map&) {
    if (threads < 0)
      return std::string ("--threads must be >= 0");
    threads = resolveThreads (threads);
    return std::string();
  });
}

void
CommandLine::addCheck (Check check, bool before_store)
{
  (before_store ? before_store_ : after_store_).push_back (std::move (check));
}

std::string
CommandLine::help() const
{
  std::ostringstream h;
  h << "Usage: " << program_ << " " << usage_ << "\n\n"
    << description_ << "\n\n"
    << main_;
  for (const auto& g : groups_)
    h << "\n" << g;
  return h.str();
}

bool
CommandLine::given (const std::string& name) const
{
  return vm_.count (name) > 0;
}

std::optional<int>
CommandLine::parse (int argc, char** argv)
{
  program_ = std::filesystem::path (argc > 0 ? argv[0] : "app").filename().string();
  all_.add (main_);
  for (const auto& g : groups_)
    all_.add (g);
  po::options_description parsed;
  parsed.add (all_).add (hidden_);
  const auto fail = [this] (const std::string& message) {
    std::cerr << program_ << ": error: " << message << " (see " << program_
              << " --help)\n";
    return std::optional<int> (2);
  };
  try {
    // No guessing: "--thread" must not silently mean "--threads".
    const int style =
        po::command_line_style::default_style & ~po::command_line_style::allow_guessing;
    po::store (po::command_line_parser (argc, argv)
                   .options (parsed)
                   .positional (positional_)
                   .style (style)
                   .run(),
               vm_);
    if (vm_.count ("help")) {
      std::cout << help();
      return 0;
    }
    // Only what was given is written to the bound variables, so that a preset applied
    // by a before-store check keeps its values where no flag overrides them.
    for (auto it = vm_.begin(); it != vm_.end();)
      it = it->second.defaulted() ? vm_.erase (it) : std::next (it);
    for (const auto& check : before_store_)
      if (const std::string e = check (vm_); !e.empty())
        return fail (e);
    po::notify (vm_);
    for (const auto& check : after_store_)
      if (const std::string e = check (vm_); !e.empty())
        return fail (e);
  }
  catch (const po::unknown_option& e) {
    std::string nearest;
    std::size_t best = std::string::npos;
    for (const auto& option : all_.options()) {
      const std::string name = "--" + option->long_name();
      const std::size_t d = editDistance (e.get_option_name(), name);
      if (d < best) {
        best = d;
        nearest = name;
      }
    }
    // Only a near miss is worth naming ("--thread", "--nosie"), not any flag at all.
    const bool near = best <= std::max<std::size_t> (2, e.get_option_name().size() / 3);
    return fail ("unknown option '" + e.get_option_name() + "'" +
                 (near ? "; did you mean '" + nearest + "'?" : ""));
  }
  catch (const po::too_many_positional_options_error&) {
    return fail (positionals_ ? "too many " + positional_name_ + " arguments"
                              : "unexpected argument (this app takes no files)");
  }
  catch (const po::error& e) {
    return fail (e.what());
  }
  if (positionals_ && static_cast<int> (positionals_->size()) < min_positionals_)
    return fail ("needs at least " + std::to_string (min_positionals_) + " " +
                 positional_name_ + " argument(s)");
  return std::nullopt;
}

int
resolveThreads (int requested)
{
  const int cores =
      std::max (1, static_cast<int> (std::thread::hardware_concurrency()));
  int threads = requested;
  if (threads <= 0) {
    threads = cores;
    if (const char* env = std::getenv ("OMP_NUM_THREADS"))
      if (std::atoi (env) > 0)
        threads = std::atoi (env);
  }
  return std::clamp (threads, 1, cores);
}

int
guardedMain (int argc, char** argv, int (*body) (int, char**))
{
  const char* program = argc > 0 ? argv[0] : "app";
  try {
    return body (argc, argv);
  }
  catch (const pcl::PCLException& e) {
    std::cerr << program << ": error (PCL): " << e.detailedMessage() << "\n";
  }
  catch (const std::filesystem::filesystem_error& e) {
    std::cerr << program << ": error (file system): " << e.what() << "\n";
  }
  catch (const nlohmann::json::exception& e) {
    std::cerr << program << ": error (JSON): " << e.what() << "\n";
  }
  catch (const std::bad_alloc&) {
    std::cerr << program << ": error: out of memory\n";
  }
  catch (const std::exception& e) {
    std::cerr << program << ": error: " << e.what() << "\n";
  }
  catch (...) {
    std::cerr << program << ": error: unknown exception\n";
  }
  return 1;
}

std::string
defaultCacheDir ()
{
  const char* xdg = std::getenv ("XDG_CACHE_HOME");
  const char* home = std::getenv ("HOME");
  std::filesystem::path base;
  if (xdg != nullptr && *xdg != '\0' && std::filesystem::path (xdg).is_absolute())
    base = xdg;
  else if (home != nullptr && *home != '\0')
    base = std::filesystem::path (home) / ".cache";
  else // no home: the working directory is still the user's own
    base = std::filesystem::current_path() / ".cache";
  return (base / "pcl_mchmm" / "models").string();
}

void
addPresetOptions (CommandLine& cli,
                  std::vector<geodesic::Observation>& rows,
                  std::function<void (const features::MCHMMSettings&)> apply_preset)
{
  const features::MCHMMSettings p = features::MCHMMSettings::paper();
  cli.add() ("preset",
             po::value<std::string>()->value_name ("NAME"),
             ("descriptor preset: default (v2), paper (observations " +
              geodesic::toString (p.observations.rows) +
              ") or v1 (the first wave's); the other flags modify it")
                 .c_str()) (
      "observations",
      po::value<std::string>()->value_name ("LIST")->default_value (
          geodesic::toString (rows)),
      ("observation rows, comma-separated from " + geodesic::observationNames() +
       " (signatures hold 1 to 5)")
          .c_str());
  cli.addCheck (
      [apply_preset] (const po::variables_map& vm) {
        if (!vm.count ("preset"))
          return std::string();
        const std::string name = vm["preset"].as<std::string>();
        features::MCHMMSettings preset;
        if (!features::MCHMMSettings::fromPreset (name, preset))
          return "unknown --preset '" + name + "' (default, paper, v1)";
        apply_preset (preset);
        return std::string();
      },
      true);
  cli.addCheck ([&rows] (const po::variables_map& vm) {
    std::string error;
    if (vm.count ("observations") &&
        !geodesic::parseObservationList (
            vm["observations"].as<std::string>(), rows, &error))
      return "--observations: " + error;
    return std::string();
  });
}

namespace {

/// A --FLAG YES|NO option bound to a bool. The text is stored by the parser and applied
/// after it, only when the flag was given (a preset sets the bool too).
struct TwoWayFlag {
  const char* flag;
  const char* yes;
  const char* no;
  bool* target;
  std::string text;

  /// The error message when the flag was given with neither word, else empty.
  std::string
  apply (const po::variables_map& vm) const
  {
    if (!vm.count (flag))
      return std::string();
    if (text != yes && text != no)
      return std::string ("--") + flag + ": '" + text + "' is neither " + yes +
             " nor " + no;
    *target = text == yes;
    return std::string();
  }
};

} // namespace

void
addRingOptions (CommandLine& cli, geodesic::RingSettings& rings)
{
  // The refinement rule and the two-way choices are parsed from text after the flags
  // are stored, and only when given (a preset sets them too).
  auto refinement =
      std::make_shared<std::string> (geodesic::toString (rings.refinement));
  auto two_way = std::make_shared<std::array<TwoWayFlag, 3>> (std::array<TwoWayFlag, 3>{
      {{"fmm-update", "point-source", "plane-wave", &rings.point_source_update, {}},
       {"ring-contours", "circular", "linear", &rings.circular_contours, {}},
       {"ring-patch", "euclidean", "geodesic", &rings.euclidean_patch, {}}}});
  for (TwoWayFlag& f : *two_way)
    f.text = *f.target ? f.yes : f.no;
  TwoWayFlag &update = (*two_way)[0], &contours = (*two_way)[1], &patch = (*two_way)[2];
  cli.addCheck ([&rings, refinement, two_way] (const po::variables_map& vm) {
    if (vm.count ("ring-refinement") &&
        !geodesic::parsePatchRefinement (*refinement, rings.refinement))
      return "--ring-refinement: '" + *refinement + "' is neither graded nor uniform";
    for (const TwoWayFlag& f : *two_way) {
      std::string error = f.apply (vm);
      if (!error.empty())
        return error;
    }
    return std::string();
  });
  po::options_description g ("Geodesic rings", 100, 50);
  g.add_options() (
      "ring-patch",
      bound (patch.text, "euclidean|geodesic"),
      "ring patch: euclidean = the connected Euclidean ball of d_K + 2 l_max; geodesic "
      "= the geodesic ball of a first fast march on the mesh (paper, v1, "
      "registration)") (
      "ring-refinement",
      bound (*refinement, "graded|uniform"),
      "ring patch refinement: graded = split the edges longer than the bound "
      "(--refinement-target, --refinement-grading); uniform = the whole patch "
      "1->4 while its 0.9-quantile edge exceeds the target (paper, v1)") (
      "refinement-target",
      bound (rings.refinement_target, "H"),
      "refine each ring patch until its edges are <= H ring spacings") (
      "refinement-grading",
      bound (rings.refinement_grading, "G"),
      "graded refinement: edges also <= G x their distance from the keypoint (not "
      "below G ring spacings; 0 = off)") (
      "fmm-update",
      bound (update.text, "point-source|plane-wave"),
      "fast marching face update: point-source (exact on a plane for one source) or "
      "plane-wave (Kimmel-Sethian's, first order for a point source)") (
      "ring-contours",
      bound (contours.text, "circular|linear"),
      "level sets: circular = the point-source model of the distance per face (arcs), "
      "linear = linear interpolation along edges (chords; paper, v1)");
  cli.addGroup (g);
}

void
addDescriptorOptions (
    CommandLine& cli,
    features::MCHMMSettings& s,
    const std::function<void (features::MCHMMSettings&)>& app_defaults)
{
  if (app_defaults)
    app_defaults (s);
  // --threads is kept apart from `s`, which a preset replaces, and copied in at the
  // end.
  auto threads = std::make_shared<int> (0);
  cli.addThreads (*threads);
  cli.addCheck ([&s, threads] (const po::variables_map&) {
    s.num_threads = *threads;
    return std::string();
  });
  addPresetOptions (cli, s.observations.rows, [&s, app_defaults] (const auto& preset) {
    s = preset;
    if (app_defaults)
      app_defaults (s);
  });
  // The box is parsed from text after the flags are stored; the detector's size D
  // follows it, so that d_K and the keypoint scale refer to one box.
  auto box = std::make_shared<std::string> (mesh::toString (s.support_box));
  cli.addCheck ([&s, box] (const po::variables_map&) {
    mesh::BoundingBoxType type;
    if (!mesh::parseBoundingBoxType (*box, type))
      return "--support-box: '" + *box + "' is neither aabb nor pca";
    s.support_box = type;
    s.saliency.diagonal_box = type;
    return std::string();
  });
  po::options_description g ("Descriptor (MC-HMM)", 100, 50);
  g.add_options() ("support-ratio",
                   bound (s.support_ratio, "F"),
                   "support radius d_K as a fraction of the bounding-box diagonal") (
      "support-box",
      bound (*box, "aabb|pca"),
      "the box of that diagonal (and of the keypoint scale): pca = principal axes, the "
      "same for a rotated mesh; aabb = axis-aligned, the paper's") (
      "support-radius",
      bound (s.support_radius, "R"),
      "absolute support radius d_K in mesh units; > 0 overrides --support-ratio") (
      "max-keypoints",
      bound (s.saliency.max_keypoints, "M"),
      "cap on detected keypoints") ("saliency-threshold",
                                    bound (s.saliency.threshold, "T"),
                                    "keypoint saliency threshold tau") (
      "nms-ratio",
      bound (s.saliency.nms_radius_ratio, "R"),
      "keypoint non-maximum suppression radius as a fraction of d_K") (
      "keypoint-density",
      bound (s.saliency.coverage_density, "K"),
      "fill views whose saliency maxima are sparse up to K keypoints per d_K^2 of "
      "surface (0 = maxima only)") ("curvature-radius-factor",
                                    bound (s.curvature.radius_factor, "C"),
                                    "quadric-fit radius in mean edge lengths") (
      "curvature-radius-ratio",
      bound (s.curvature_radius_ratio, "Q"),
      "quadric-fit radius as a fraction of d_K; > 0 overrides the factor") (
      "si2-radius-ratio",
      bound (s.second_curvature_radius_ratio, "Q"),
      "quadric-fit radius of the si2 row (a second shape index) as a fraction of d_K") (
      "smoothing-scale",
      bound (s.smoothing_scale, "S"),
      "describe on a Taubin-smoothed copy, smoothing length S ring spacings (0 = "
      "none)") ("tangent-span",
                bound (s.observations.tangent_span, "L"),
                "chord of the ring tangent (slope, rslope, dsi) in ring spacings") (
      "hmm-states", bound (s.hmm.num_states, "N"), "HMM states (signatures need 6)") (
      "hmm-restarts", bound (s.hmm.restarts, "R"), "EM restarts per keypoint") (
      "hmm-iterations", bound (s.hmm.max_iterations, "I"), "EM iterations cap") (
      "kmeans-restarts",
      bound (s.hmm.kmeans_restarts, "K"),
      "k-means runs per EM restart for the initialisation") (
      "hmm-tolerance",
      bound (s.hmm.tolerance, "E"),
      "EM stops when the gain per observation is below E nats") (
      "variance-floor",
      bound (s.hmm.variance_floor_ratio, "F"),
      "HMM state variances are floored at F x the keypoint's own variance of each "
      "row") ("variance-floor-absolute",
              bound (s.hmm.variance_floor_absolute, "V"),
              "HMM state variances are also floored at V (squared row units)") (
      "seed", bound (s.seed, "S"), "seed of the HMM initialisation");
  cli.addGroup (g);
  addRingOptions (cli, s.rings);
}

void
registrationDescriptorDefaults (features::MCHMMSettings& s)
{
  // Partial views need more keypoints than the detector's TOSCA calibration gives (a
  // pair shares only the keypoints of its overlap): a lower saliency threshold, a
  // smaller NMS radius and a higher cap. Measured on the 10 bunny scans (grid stride 2,
  // --icp): tau 0.15 / r_nms 0.5 d_K gives 24-56 keypoints and 12 of the 20 pairs
  // overlapping >= 30% register; tau 0.02 / 0.35 d_K / cap 75 gives 35-75 and 18 of
  // 20; tau 0.02 / 0.2 d_K / cap 200 gives 19 of 20 at 1.6x the time (29 s). Three
  // k-means runs and 40 EM iterations per keypoint cost less and changed no pair's
  // outcome.
  s.saliency.threshold = 0.02;
  s.saliency.nms_radius_ratio = 0.2;
  s.saliency.max_keypoints = 200;
  // d_K is 5% of the first view's axis-aligned box and rounding ties in the detector
  // are resolved as when docs/registration.md's figures were measured (every view
  // shares d_K, so it is rigid-invariant within a run; --support-box pca measures it on
  // the view's principal axes instead).
  s.support_box = mesh::BoundingBoxType::AxisAligned;
  s.saliency.diagonal_box = mesh::BoundingBoxType::AxisAligned;
  s.saliency.break_rounding_ties = false;
  // Issue #18: smooth views (synthetic turntable sets, a held-out Stanford object) had
  // too few local maxima (7-77 keypoints); coverage fills each view up to 3
  // keypoints per d_K^2 of surface away from borders (the bunny's views get 1.2-2.1
  // from the maxima alone). On 7 synthetic turntable sets (scripts/run_multiview.sh,
  // no ICP) 3 instead of 0 raised the overlapping pairs registered within 5 degrees
  // from 152 to 174 of 267, at ~1.4x the description time.
  s.saliency.coverage_density = 3.0;
  s.hmm.kmeans_restarts = 3;
  s.hmm.max_iterations = 40;
  // The point-source march with graded refinement (H = 1 spacing, grading 0.25) and
  // linear contours in place of v1's rings: on 7 synthetic turntable sets and the bunny
  // (scripts/run_multiview.sh, --icp) 198 instead of 193 of 287 overlapping pairs
  // within 5 degrees before ICP, the same views reached, no wrong edge kept; on 4
  // held-out sets 100 instead of 103 of 174 pairs but 47 instead of 44 of 48 views;
  // the bunny's description 13.0 instead of 16.5 s and 284 instead of 414 MB peak.
  // The default descriptor's newer rings (circular contours, H = 1.5, grading 0.5)
  // gave 198 / 287 too, but 43 of 48 held-out views (man 7 / 12), so registration
  // keeps these.
  s.rings.refinement = geodesic::PatchRefinement::Graded;
  s.rings.refinement_target = 1.0;
  s.rings.refinement_grading = 0.25;
  s.rings.point_source_update = true;
  s.rings.circular_contours = false;
  // The geodesic-ball patch, as when the figures above were measured (the Euclidean
  // ball: the same views and pairs on 12 sets but one held-out lion pair fewer).
  s.rings.euclidean_patch = false;
}

void
addScoreOptions (CommandLine& cli, hmm::ScoreMatrixSettings& settings)
{
  po::options_description g ("Matching", 100, 50);
  g.add_options() ("score",
                   po::value<std::string>()->value_name ("NAME")->default_value (
                       hmm::toString (settings.type)),
                   "MC-HMM score: one-sided, smyth or jr") (
      "unnormalized",
      po::bool_switch(),
      "rank by Eq. 3 as printed (no tr(A^T) normalisation)") (
      "prefilter",
      bound (settings.prefilter_top_k, "K"),
      "exact MC-HMM scores only for each keypoint's K model-closest targets (0 = all)");
  cli.addGroup (g);
  cli.addCheck ([&settings] (const po::variables_map& vm) {
    if (vm.count ("unnormalized") && vm["unnormalized"].as<bool>())
      settings.normalized = false;
    if (vm.count ("score") &&
        !hmm::parseScoreType (vm["score"].as<std::string>(), settings.type))
      return "unknown --score '" + vm["score"].as<std::string>() +
             "' (one-sided, smyth, jr)";
    return std::string();
  });
}

void
addScannerOptions (CommandLine& cli, recognition::SceneSettings& scanner)
{
  po::options_description g ("Virtual range scanner", 100, 50);
  g.add_options() (
      "width", bound (scanner.width, "W"), "image width, pixels (2..16384)") (
      "height", bound (scanner.height, "H"), "image height, pixels (2..16384)") (
      "focal", bound (scanner.focal_length_px, "F"), "focal length, pixels") (
      "noise",
      bound (scanner.noise_sigma, "S"),
      "Gaussian depth noise along each ray, mm") (
      "max-incidence",
      bound (scanner.max_incidence_deg, "A"),
      "no return beyond this incidence angle, degrees");
  cli.addGroup (g);
  cli.addCheck ([&scanner] (const po::variables_map&) -> std::string {
    for (const int side : {scanner.width, scanner.height})
      if (side < 2 || side > 16384)
        return "--width and --height need an integer in 2..16384";
    return "";
  });
}

std::string
resolveModelPath (const std::string& name)
{
  if (fileExists (name))
    return name;
  for (const std::string& candidate : {"models/" + name + ".off",
                                       "models/" + name + ".ply",
                                       "models/" + name + ".obj",
                                       "uwa/" + name + ".ply",
                                       "uwa/" + name + ".off",
                                       "uwa/" + name + ".pcd"}) {
    const std::string path = dataPath (candidate);
    if (fileExists (path))
      return path;
  }
  return "";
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

nlohmann::json
rowMajor (const Eigen::Matrix4d& m)
{
  nlohmann::json a = nlohmann::json::array();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c)
      a.push_back (m (r, c));
  return a;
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

} // namespace apps
} // namespace pcl_mchmm
