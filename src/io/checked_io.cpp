#include <pcl_mchmm/common/file_checks.h>
#include <pcl_mchmm/io/checked_io.h>

#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>
#include <pcl/exceptions.h>

#include <exception>

namespace pcl_mchmm {
namespace io {

namespace {

/// Runs one PCL read; its exceptions (pcl::PCLException, std::bad_alloc, ...) become a
/// false return, as the library's convention wants.
template <typename Read>
bool
guarded (const std::string& path, std::string* error, Read read)
{
  std::string what = "the file could not be read (missing, truncated or malformed)";
  try {
    if (read())
      return true;
  }
  catch (const pcl::PCLException& e) {
    what = e.detailedMessage();
  }
  catch (const std::exception& e) {
    what = e.what();
  }
  if (error != nullptr)
    *error = path + ": " + what;
  return false;
}

/// Our check of the whole file first, then PCL's reader, guarded; `out` stays empty on
/// any failure.
template <typename Reader, typename Output>
bool
checkedRead (const std::string& path,
             Output& out,
             bool (*check) (const std::string&, std::string*),
             std::string* error)
{
  out = Output();
  const bool ok = check (path, error) && guarded (path, error, [&] {
                    Reader reader;
                    return reader.read (path, out) >= 0;
                  });
  if (!ok)
    out = Output();
  return ok;
}

} // namespace

bool
loadPCDFileChecked (const std::string& path,
                    pcl::PCLPointCloud2& cloud,
                    std::string* error)
{
  return checkedRead<pcl::PCDReader> (path, cloud, checkPCDFile, error);
}

bool
loadPLYFileChecked (const std::string& path,
                    pcl::PCLPointCloud2& cloud,
                    std::string* error)
{
  return checkedRead<pcl::PLYReader> (path, cloud, checkPLYFile, error);
}

bool
loadPLYFileChecked (const std::string& path, pcl::PolygonMesh& mesh, std::string* error)
{
  return checkedRead<pcl::PLYReader> (path, mesh, checkPLYFile, error);
}

bool
fromBlobChecked (const pcl::PCLPointCloud2& blob,
                 const std::string& path,
                 const std::function<void (const pcl::PCLPointCloud2&)>& convert,
                 std::string* error)
{
  return guarded (path, error, [&] {
    convert (blob);
    return true;
  });
}

} // namespace io
} // namespace pcl_mchmm
