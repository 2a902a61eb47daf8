#include "yaml_util.h"

#include <fstream>
#include <sstream>

namespace stereo_ga_pose
{
namespace yaml_util
{
std::string readFile(const std::string& path, const std::string& what)
{
  std::ifstream in(path);
  if (!in)
  {
    throw ConfigError(what + " '" + path + "' cannot be opened (does it exist?)");
  }
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace yaml_util
}  // namespace stereo_ga_pose
