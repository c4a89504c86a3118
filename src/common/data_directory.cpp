#include <pcl_mchmm/common/data_directory.h>

#include <sys/stat.h>

#include <cstdlib>

#ifndef PCL_MCHMM_DEFAULT_DATA_DIR
#define PCL_MCHMM_DEFAULT_DATA_DIR "../shared/data"
#endif

namespace pcl_mchmm {

std::string
dataDirectory ()
{
  const char* env = std::getenv ("PCL_MCHMM_DATA_DIR");
  if (env != nullptr && env[0] != '\0')
    return env;
  return PCL_MCHMM_DEFAULT_DATA_DIR;
}

std::string
dataPath (const std::string& relative)
{
  return dataDirectory() + "/" + relative;
}

bool
fileExists (const std::string& path)
{
  struct stat info;
  return ::stat (path.c_str(), &info) == 0 && S_ISREG (info.st_mode);
}

} // namespace pcl_mchmm
