#pragma once

#include <functional>
#include <string>
#include <vector>

namespace pcl_mchmm {

/** \brief Writes a file atomically: `writer` fills a temporary file beside `path`,
 * which is then renamed over `path`. A reader never sees a half-written file, and a
 * failed write leaves the old file untouched.
 *
 * The temporary file is created with mkstemps in the target's folder (a unique name,
 * `.<name>.XXXXXX<ext>`, keeping the extension of the file name since PCL's writers
 * look at it), so concurrent runs never share one, and it is removed on every failure,
 * including an exception thrown by `writer` (e.g. pcl::IOException), which becomes a
 * false return. A target that is the same file (device and inode) as one this process
 * read as input (see noteInputFile) is refused. \param writer gets the temporary path;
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

/** \brief Records `path` as an input of this process: from then on writeFileAtomically
 * refuses to replace that file (same device and inode, whatever the spelling of the
 * path). The library's readers (meshes, OFF, PCD, PLY, .conf) call it, so `-o` equal
 * to an input is an error in every app. Missing files are ignored. Thread-safe. */
void
noteInputFile (const std::string& path);

/** \brief Whether `path` is a file noted by noteInputFile. */
bool
isInputFile (const std::string& path);

/** \brief Whether `a` and `b` name the same existing file (device and inode). */
bool
isSameFile (const std::string& a, const std::string& b);

} // namespace pcl_mchmm
