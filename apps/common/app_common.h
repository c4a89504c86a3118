#pragma once

/** \file app_common.h
 * \brief What every pcl_mchmm app shares: one command-line parser, mesh loading with
 * clear messages, descriptor settings from the command line, atomic JSON output,
 * gnuplot plots, one exception boundary and a stopwatch.
 */

#include <pcl_mchmm/evaluation/stopwatch.h>
#include <pcl_mchmm/features/mchmm_describer.h>
#include <pcl_mchmm/hmm/score_matrix.h>
#include <pcl_mchmm/recognition/scene_generator.h>

#include <boost/program_options.hpp>

#include <nlohmann/json.hpp>

#include <functional>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

namespace pcl_mchmm {
namespace apps {

namespace po = boost::program_options;

/** \brief The command line of every app (Boost.Program_options). Flags and files may
 * come in any order; an unknown flag (the nearest valid one is suggested), a stray
 * positional argument, a missing value or a value that is not a number is an error with
 * exit status 2. Options are bound to the settings they set and show those settings'
 * current values as defaults, so --help prints what the code uses. */
class CommandLine {
public:
  using Check = std::function<std::string (const po::variables_map&)>;

  /** \param[in] usage one line after "Usage: PROGRAM " (e.g. "MESH -o SIG.pcd
   * [options]") \param[in] description what the app does (printed under the usage line)
   */
  CommandLine (std::string usage, std::string description);

  /// Adds options to the main group: cli.add() ("name,n", value, "text").
  po::options_description_easy_init
  add ();

  /// Adds a titled group (printed after the main group).
  void
  addGroup (const po::options_description& group);

  /** \brief Positional arguments (files) collected into `files`: at least `min`, at
   * most `max` (max < 0: any number); `name` is how --help calls them. */
  void
  setPositionals (const std::string& name,
                  std::vector<std::string>& files,
                  int min,
                  int max);

  /** \brief --threads N bound to `threads` (shown default 0 = all cores). After parse()
   * `threads` holds the resolved count (resolveThreads). */
  void
  addThreads (int& threads);

  /** \brief A check or conversion run after parsing; a non-empty return is the error
   * message (exit 2). `before_store` checks run before the parsed values are written to
   * their variables (e.g. a preset that replaces a whole settings struct, which the
   * flags given then modify). */
  void
  addCheck (Check check, bool before_store = false);

  /** \brief Parses the command line.
   * \return std::nullopt to run the app, otherwise its exit status: 0 after --help, 2
   * on a bad command line (the message is printed) */
  std::optional<int>
  parse (int argc, char** argv);

  /// True when the flag `name` (long name, without dashes) was given.
  bool
  given (const std::string& name) const;

  /// The --help text.
  std::string
  help () const;

private:
  std::string program_, usage_, description_, positional_name_;
  po::options_description main_, all_, hidden_;
  std::vector<po::options_description> groups_;
  po::positional_options_description positional_;
  int min_positionals_ = 0;
  std::vector<std::string>* positionals_ = nullptr;
  std::vector<Check> before_store_, after_store_;
  po::variables_map vm_;
};

/// A default as --help prints it (the stream's default precision: 0.05, not
/// 0.050000000000000003).
template <typename T>
std::string
formatDefault (const T& value)
{
  std::ostringstream s;
  s << value;
  return s.str();
}

/** \brief An option value bound to `field`, whose current value is the default shown;
 * `name` is the value's name in --help (e.g. "R"). */
template <typename T>
po::typed_value<T>*
bound (T& field, const char* name)
{
  return po::value<T> (&field)
      ->default_value (field, formatDefault (field))
      ->value_name (name);
}

/** \brief An option value bound to `field` with no default shown (e.g. an optional
 * output path). */
template <typename T>
po::typed_value<T>*
optional (T& field, const char* name)
{
  return po::value<T> (&field)->value_name (name);
}

/** \brief The thread count to use for --threads `requested`: 0 (or less) means all
 * cores, or OMP_NUM_THREADS when it is set; anything is clamped to 1..cores, because
 * oversubscribing a shared machine only slows everyone down. */
int
resolveThreads (int requested);

/** \brief Runs an app's body and turns every exception (std, nlohmann::json, PCL,
 * filesystem) into a message and exit status 1, so no bad input ends in a crash. */
int
guardedMain (int argc, char** argv, int (*body) (int, char**));

/** \brief The folder for cached model descriptors: $XDG_CACHE_HOME/pcl_mchmm/models,
 * else ~/.cache/pcl_mchmm/models (a folder of the user's, not a predictable one in
 * /tmp). */
std::string
defaultCacheDir ();

/** \brief Loads any mesh the library reads (OFF, PLY, OBJ, PCD, organized range scans)
 * into a TriangleMesh; prints the error and returns false on failure. */
bool
loadMesh (const std::string& path, mesh::TriangleMesh& mesh, bool verbose = true);

/** \brief --preset NAME and --observations LIST. A preset is applied, through
 * `apply_preset`, before the other flags are stored (so they modify it); --observations
 * then sets `rows`. */
void
addPresetOptions (CommandLine& cli,
                  std::vector<geodesic::Observation>& rows,
                  std::function<void (const features::MCHMMSettings&)> apply_preset);

/** \brief The ring flags bound to `rings`: --refinement-target and --refinement-grading
 * directly, --ring-refinement, --fmm-update and --ring-contours (parsed from text) only
 * when given. Part of addDescriptorOptions and of the recognition apps' flags. */
void
addRingOptions (CommandLine& cli, geodesic::RingSettings& rings);

/** \brief The descriptor flags (--preset, --observations, --support-ratio, ...,
 * --seed, --threads) bound to `settings`, whose current values are the defaults --help
 * shows.
 * --preset replaces `settings` by the preset followed by `app_defaults` (an app's own
 * adjustments, applied to `settings` here too), then the flags given modify it. */
void
addDescriptorOptions (
    CommandLine& cli,
    features::MCHMMSettings& settings,
    const std::function<void (features::MCHMMSettings&)>& app_defaults = nullptr);

/** \brief mchmm_register's adjustments to any descriptor preset: partial views need
 * more keypoints than the detector's TOSCA calibration gives (saliency threshold 0.02,
 * NMS radius 0.2 d_K, at most 200 keypoints) and train faster (3 k-means runs, 40 EM
 * iterations). */
void
registrationDescriptorDefaults (features::MCHMMSettings& settings);

/** \brief Matching flags bound to `settings`: --score one-sided|smyth|jr,
 * --unnormalized, --prefilter K. */
void
addScoreOptions (CommandLine& cli, hmm::ScoreMatrixSettings& settings);

/** \brief The virtual range scanner's flags bound to `scanner` (its values are the
 * defaults --help shows): --width, --height (2..16384, checked), --focal, --noise,
 * --max-incidence. Shared by mchmm_make_scenes and mchmm_make_multiview. */
void
addScannerOptions (CommandLine& cli, recognition::SceneSettings& scanner);

/** \brief Checks, before a long run, that `path` can be written later: creates its
 * folder and tries a scratch file there. Prints an error and returns false when it
 * cannot (an empty path is fine: nothing will be written). */
bool
prepareOutputPath (const std::string& path);

/** \brief A model file path as given, or a bare name looked up in the data folder
 * (models/NAME.off|.ply|.obj, then uwa/NAME.ply|.off|.pcd). Empty when nothing exists.
 */
std::string
resolveModelPath (const std::string& name);

/** \brief A 4x4 pose as a JSON array of 16 numbers, row by row. */
nlohmann::json
rowMajor (const Eigen::Matrix4d& m);

/** \brief Writes JSON (indented) atomically; prints an error and returns false on
 * failure. */
bool
writeJson (const std::string& path, const nlohmann::json& json);

/** \brief A named curve for plotCurves. */
struct Curve {
  std::string name;
  std::vector<double> x, y;
};

/** \brief Line plot to PNG with gnuplot (gnuplot-nox): one call per figure, written
 * atomically. \return false (message printed) when gnuplot is missing or fails. */
bool
plotCurves (const std::string& png_path,
            const std::string& title,
            const std::string& xlabel,
            const std::string& ylabel,
            const std::vector<Curve>& curves,
            const std::string& extra_commands = "");

/** \brief Heat map of a whitespace-separated matrix (rows = y) to PNG with gnuplot,
 * written atomically. */
bool
plotMatrix (const std::string& png_path,
            const std::string& title,
            const std::string& xlabel,
            const std::string& ylabel,
            const std::string& matrix_rows,
            const std::string& extra_commands = "");

/// Seconds since construction (the evaluation harness's clock, header-only).
using Stopwatch = evaluation::Stopwatch;

} // namespace apps
} // namespace pcl_mchmm
