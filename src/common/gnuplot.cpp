#include <pcl_mchmm/common/atomic_write.h>
#include <pcl_mchmm/common/file_checks.h>
#include <pcl_mchmm/common/gnuplot.h>

#include <unistd.h>

#include <cstdio>
#include <cstdlib>

namespace pcl_mchmm {

std::string
gnuplotQuote (const std::string& text)
{
  std::string out = "'";
  for (const char c : text) {
    if (c == '\'')
      out += "''";
    else if (c == '\n' || c == '\r')
      out += ' ';
    else
      out += c;
  }
  return out + "'";
}

bool
renderGnuplotPNG (const std::string& png_path,
                  const std::string& commands,
                  int width,
                  int height,
                  std::string* error)
{
  const auto fail = [&] (const std::string& why) {
    if (error != nullptr)
      *error = why;
    return false;
  };
  // gnuplot writes to a temporary file whose name we build from safe characters only
  // (letters, digits, '_', '.', '/'), so no user path is ever spliced into the script;
  // the bytes then go to png_path through writeFileAtomically.
  const char* env = std::getenv ("TMPDIR");
  std::string folder = env != nullptr ? env : "";
  const bool safe =
      !folder.empty() &&
      folder.find_first_not_of ("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ"
                                "0123456789_./") == std::string::npos;
  if (!safe)
    folder = "/tmp";
  std::string tmp = folder + "/pcl_mchmm_plot_XXXXXX.png";
  const int fd = ::mkstemps (tmp.data(), 4);
  if (fd < 0)
    return fail ("cannot create a temporary file in " + folder);
  ::close (fd);
  const std::string script = "set terminal pngcairo size " + std::to_string (width) +
                             "," + std::to_string (height) +
                             " noenhanced\nset output '" + tmp + "'\n" + commands +
                             "\nset output\n";
  FILE* pipe = popen ("gnuplot 2>&1", "w");
  if (pipe == nullptr) {
    std::remove (tmp.c_str());
    return fail ("cannot start gnuplot (install gnuplot-nox)");
  }
  std::fwrite (script.data(), 1, script.size(), pipe);
  const bool plotted = pclose (pipe) == 0;
  std::string png;
  const bool read = plotted && readWholeFile (tmp, png) && !png.empty();
  std::remove (tmp.c_str());
  if (!read)
    return fail ("gnuplot failed to write " + png_path);
  return writeTextAtomically (png_path, png, error);
}

} // namespace pcl_mchmm
