#include <pcl_mchmm/common/atomic_write.h>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <set>
#include <utility>

namespace pcl_mchmm {

namespace {

using FileId = std::pair<dev_t, ino_t>;

std::mutex&
inputMutex ()
{
  static std::mutex m;
  return m;
}

std::set<FileId>&
inputFiles ()
{
  static std::set<FileId> files;
  return files;
}

bool
fileId (const std::string& path, FileId& id)
{
  struct stat st;
  if (::stat (path.c_str(), &st) != 0)
    return false;
  id = {st.st_dev, st.st_ino};
  return true;
}

/// The mode a plain fopen would give (0666 minus the umask): mkstemps creates 0600.
/// The umask is read from /proc (umask() can only be read by setting it, a race with
/// other threads creating files); 022 when /proc is not there.
mode_t
defaultFileMode ()
{
  static const mode_t mode = [] {
    mode_t mask = 022;
    std::ifstream status ("/proc/self/status");
    std::string key;
    while (status >> key)
      if (key == "Umask:") {
        std::string octal;
        status >> octal;
        mask = static_cast<mode_t> (std::strtoul (octal.c_str(), nullptr, 8));
        break;
      }
    return static_cast<mode_t> (0666 & ~mask);
  }();
  return mode;
}

bool
fail (std::string* error, const std::string& message)
{
  if (error != nullptr && error->empty())
    *error = message;
  return false;
}

} // namespace

void
noteInputFile (const std::string& path)
{
  FileId id;
  if (!fileId (path, id))
    return;
  std::lock_guard<std::mutex> lock (inputMutex());
  inputFiles().insert (id);
}

bool
isInputFile (const std::string& path)
{
  FileId id;
  if (!fileId (path, id))
    return false;
  std::lock_guard<std::mutex> lock (inputMutex());
  return inputFiles().count (id) > 0;
}

bool
isSameFile (const std::string& a, const std::string& b)
{
  FileId ia, ib;
  return fileId (a, ia) && fileId (b, ib) && ia == ib;
}

bool
writeFileAtomically (const std::string& path,
                     const std::function<bool (const std::string&)>& writer,
                     std::string* error)
{
  if (error != nullptr)
    error->clear();
  if (isInputFile (path))
    return fail (error,
                 path + ": refusing to overwrite a file this run reads as input");
  const std::filesystem::path target (path);
  const std::string name = target.filename().string();
  if (name.empty())
    return fail (error, path + ": not a file name");
  // The extension comes from the file name alone (never from a dotted folder).
  std::string ext = target.extension().string();
  if (ext.size() > 16)
    ext.clear();
  // A short fixed stem keeps the temporary name valid when `name` is near NAME_MAX.
  const std::string folder =
      target.has_parent_path() ? target.parent_path().string() + "/" : "";
  std::string tmp = folder + ".pcl_mchmm_tmp.XXXXXX" + ext;
  const int fd = ::mkstemps (tmp.data(), static_cast<int> (ext.size()));
  if (fd < 0)
    return fail (error,
                 path + ": cannot create a temporary file beside it (" +
                     std::strerror (errno) + ")");
  ::fchmod (fd, defaultFileMode());
  ::close (fd);
  bool written = false;
  try {
    written = writer (tmp);
  }
  catch (const std::exception& e) {
    fail (error, path + ": write failed: " + e.what());
  }
  if (!written) {
    std::remove (tmp.c_str());
    return fail (error, path + ": write failed");
  }
  if (std::rename (tmp.c_str(), path.c_str()) != 0) {
    std::remove (tmp.c_str());
    return fail (error, path + ": cannot move the temporary file into place");
  }
  return true;
}

bool
writeTextAtomically (const std::string& path,
                     const std::string& contents,
                     std::string* error)
{
  return writeFileAtomically (
      path,
      [&] (const std::string& tmp) {
        std::ofstream out (tmp, std::ios::binary | std::ios::trunc);
        out << contents;
        out.flush();
        return static_cast<bool> (out);
      },
      error);
}

} // namespace pcl_mchmm
