#include <pcl_mchmm/common/atomic_write.h>

#include <unistd.h>

#include <cstdio>
#include <fstream>

namespace pcl_mchmm {

bool
writeFileAtomically (const std::string& path,
                     const std::function<bool (const std::string&)>& writer,
                     std::string* error)
{
  // The pid keeps two processes writing the same target from sharing a temporary file.
  const std::string tmp = path + ".tmp." + std::to_string (::getpid());
  if (!writer (tmp)) {
    std::remove (tmp.c_str());
    if (error != nullptr && error->empty())
      *error = path + ": write failed";
    return false;
  }
  if (std::rename (tmp.c_str(), path.c_str()) != 0) {
    std::remove (tmp.c_str());
    if (error != nullptr)
      *error = path + ": cannot move the temporary file into place";
    return false;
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
