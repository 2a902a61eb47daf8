#include "stereo_ga_pose/core/data_paths.h"

#include <dlfcn.h>

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <vector>

#include "stereo_ga_pose/core/errors.h"

namespace stereo_ga_pose
{
namespace
{
constexpr const char* kMarker = "config/model_4ball.yaml";

bool holdsPackage(const std::string& dir) { return !dir.empty() && std::ifstream(dir + "/" + kMarker).good(); }

std::string parent(const std::string& path)
{
  const std::size_t slash = path.find_last_of('/');
  return slash == std::string::npos ? std::string(".") : path.substr(0, slash);
}

// The folder of the shared object (or executable) this function was linked into.
std::string libraryDir()
{
  Dl_info info;
  if (dladdr(reinterpret_cast<void*>(&libraryDir), &info) == 0 || !info.dli_fname)
  {
    return std::string();
  }
  char resolved[4096];
  if (!realpath(info.dli_fname, resolved))
  {
    return parent(info.dli_fname);
  }
  return parent(resolved);
}
}  // namespace

std::string packageShareDir()
{
  std::vector<std::string> tried;
  if (const char* env = std::getenv("SGP_SHARE_DIR"))
  {
    if (holdsPackage(env))
    {
      return env;
    }
    throw ConfigError(std::string("SGP_SHARE_DIR='") + env + "' does not hold " + kMarker);
  }
  const std::string lib = libraryDir();
  if (!lib.empty())
  {
    // lib/ or lib/stereo_ga_pose/ (executables) beside share/stereo_ga_pose, in install and devel spaces.
    for (const std::string& up : {lib + "/..", lib + "/../.."})
    {
      const std::string dir = up + "/share/stereo_ga_pose";
      if (holdsPackage(dir))
      {
        return dir;
      }
      tried.push_back(dir);
    }
  }
  if (const char* rpp = std::getenv("ROS_PACKAGE_PATH"))
  {
    std::stringstream ss(rpp);
    std::string entry;
    while (std::getline(ss, entry, ':'))
    {
      for (const std::string& dir : {entry, entry + "/stereo_ga_pose"})
      {
        if (holdsPackage(dir))
        {
          return dir;
        }
      }
      tried.push_back(entry);
    }
  }
  std::string list;
  for (const auto& t : tried)
  {
    list += (list.empty() ? "" : ", ") + t;
  }
  throw ConfigError(std::string("cannot find the stereo_ga_pose share directory (with ") + kMarker +
                    "); tried: " + (list.empty() ? "nothing" : list) + "; set SGP_SHARE_DIR");
}

std::string packageDataFile(const std::string& relative) { return packageShareDir() + "/" + relative; }

}  // namespace stereo_ga_pose
