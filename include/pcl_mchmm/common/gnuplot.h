#pragma once

#include <string>

namespace pcl_mchmm {

/** \brief `text` as a gnuplot single-quoted string literal: quotes doubled (gnuplot's
 * only escape inside '...'), line breaks turned into spaces, so a title or curve name
 * taken from a file name cannot end the string and inject commands. */
std::string
gnuplotQuote (const std::string& text);

/** \brief Renders a PNG with gnuplot (pngcairo, `width` x `height`), atomically.
 *
 * `commands` is the rest of the script (titles, plot commands, inline data). The
 * output path is never spliced into the script: gnuplot writes to a temporary file
 * named from safe characters only (in $TMPDIR when its name is safe, else /tmp), whose
 * bytes then replace `png_path` through writeFileAtomically. Titles and labels inside
 * `commands` go through gnuplotQuote. \return false with a message when gnuplot is
 * missing or fails; `png_path` is then untouched. */
bool
renderGnuplotPNG (const std::string& png_path,
                  const std::string& commands,
                  int width = 900,
                  int height = 600,
                  std::string* error = nullptr);

} // namespace pcl_mchmm
