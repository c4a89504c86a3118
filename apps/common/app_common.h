#pragma once

/** \file app_common.h
 * \brief What every pcl_mchmm app shares: mesh loading with clear messages, descriptor
 * settings from the command line, atomic JSON output, gnuplot plots and a stopwatch.
 */

#include <pcl_mchmm/features/mchmm_describer.h>
#include <pcl_mchmm/hmm/score_matrix.h>

#include <nlohmann/json.hpp>

#include <chrono>
#include <string>
#include <vector>

namespace pcl_mchmm {
namespace apps {

/** \brief Loads any mesh the library reads (OFF, PLY, OBJ, PCD, organized range scans)
 * into a TriangleMesh; prints the error and returns false on failure. */
bool
loadMesh (const std::string& path, mesh::TriangleMesh& mesh, bool verbose = true);

/** \brief --preset NAME (default or paper): `settings` becomes that preset; then
 * --observations LIST sets its observation rows. Prints an error and exits with status
 * 2 on an unknown preset or row name. */
void
parsePresetFlags (int argc, char** argv, features::MCHMMSettings& settings);

/** \brief Descriptor settings from the command line (the flags descriptorSettingsHelp
 * lists), on top of `defaults` (an app's own default descriptor; --preset replaces it).
 * Flags not given keep the defaults' values. */
features::MCHMMSettings
parseDescriptorSettings (
    int argc,
    char** argv,
    const features::MCHMMSettings& defaults = features::MCHMMSettings());

/** \brief Help text for the flags parseDescriptorSettings reads, with the defaults of
 * `defaults`. */
std::string
descriptorSettingsHelp (
    const features::MCHMMSettings& defaults = features::MCHMMSettings());

/** \brief Matching settings: --score one-sided|smyth|jr, --unnormalized, --prefilter K,
 * --threads. \return false (message printed) on an unknown score name. */
bool
parseScoreSettings (int argc, char** argv, hmm::ScoreMatrixSettings& settings);

/** \brief Checks, before a long run, that `path` can be written later: creates its
 * folder and tries a scratch file there. Prints an error and returns false when it
 * cannot (an empty path is fine: nothing will be written). */
bool
prepareOutputPath (const std::string& path);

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

/** \brief True when argv holds -h or --help. */
bool
wantsHelp (int argc, char** argv);

/** \brief Seconds since construction. */
class Stopwatch {
public:
  Stopwatch() : start_ (std::chrono::steady_clock::now()) {}
  double
  seconds () const
  {
    return std::chrono::duration<double> (std::chrono::steady_clock::now() - start_)
        .count();
  }

private:
  std::chrono::steady_clock::time_point start_;
};

} // namespace apps
} // namespace pcl_mchmm
