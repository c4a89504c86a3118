#pragma once

#include <functional>
#include <string>

namespace pcl_mchmm {

/** \brief Writes a file atomically: `writer` fills a temporary file beside `path`,
 * which is then renamed over `path`. A reader never sees a half-written file, and a
 * failed write leaves the old file untouched. \param writer gets the temporary path;
 * returns false on failure (its message goes in `error`).
 */
bool
writeFileAtomically (
    const std::string& path,
    const std::function<bool (const std::string& temporary_path)>& writer,
    std::string* error = nullptr);

/** \brief Atomic write of a text/binary blob. */
bool
writeTextAtomically (const std::string& path,
                     const std::string& contents,
                     std::string* error = nullptr);

} // namespace pcl_mchmm
