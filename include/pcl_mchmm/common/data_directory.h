#pragma once

#include <string>

namespace pcl_mchmm {

/** \brief The directory holding the benchmark data (TOSCA, Stanford bunny, UWA
 * fragments, models).
 *
 * The single setting through which tests, benchmarks and apps find data: the
 * environment variable `PCL_MCHMM_DATA_DIR` when set and non-empty, else the CMake
 * cache variable of the same name baked in at build time (default
 * `<source>/../shared/data`).
 */
std::string
dataDirectory ();

/** \brief `dataDirectory() + "/" + relative`. */
std::string
dataPath (const std::string& relative);

/** \brief True when `path` names an existing regular file. */
bool
fileExists (const std::string& path);

} // namespace pcl_mchmm
