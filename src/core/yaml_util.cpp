#include "yaml_util.h"

#include <sys/stat.h>

#include <fstream>
#include <set>
#include <sstream>

#include "stereo_ga_pose/core/errors.h"

namespace stereo_ga_pose
{
namespace yaml_util
{
namespace
{
std::string where(const YAML::Node& n)
{
  const YAML::Mark m = n.Mark();
  return m.is_null() ? std::string()
                     : " (line " + std::to_string(m.line + 1) + ", column " + std::to_string(m.column + 1) + ")";
}

// Map keys must be plain scalars, each once: yaml-cpp keeps the first of two equal keys without a word, and a
// sequence used as a key fails later with an error that names nothing.
// Every node is visited once per path that reaches it, so an alias counts each time it is used: a "billion laughs"
// file (nine levels of ten aliases) stops here at kMaxNodes instead of expanding for minutes.
constexpr std::size_t kMaxNodes = 200000;

void checkKeys(const YAML::Node& n, const std::string& source, const std::string& path, int depth, std::size_t* nodes)
{
  if (++*nodes > kMaxNodes)
  {
    throw ConfigError(source + ": more than " + std::to_string(kMaxNodes) +
                      " YAML nodes once its aliases are expanded (at '" + clipped(path) +
                      "'); a configuration file is far smaller: refused");
  }
  if (depth > 64)
  {
    throw ConfigError(source + ": nested deeper than 64 levels at '" + clipped(path) + "'");
  }
  if (n.IsSequence())
  {
    for (std::size_t i = 0; i < n.size(); ++i)
    {
      checkKeys(n[i], source, path + "[" + std::to_string(i) + "]", depth + 1, nodes);
    }
    return;
  }
  if (!n.IsMap())
  {
    return;
  }
  std::set<std::string> seen;
  for (const auto& kv : n)
  {
    if (!kv.first.IsScalar())
    {
      throw ConfigError(source + ": a key" + where(kv.first) + (path.empty() ? "" : " in '" + clipped(path) + "'") +
                        " is a list or a map; keys must be plain names");
    }
    const std::string key = kv.first.Scalar();
    const std::string full = path.empty() ? key : path + "." + key;
    if (!seen.insert(key).second)
    {
      throw ConfigError(source + ": duplicate key '" + clipped(full) + "'" + where(kv.first) +
                        " (the first would win silently)");
    }
    checkKeys(kv.second, source, full, depth + 1, nodes);
  }
}
}  // namespace

YAML::Node parse(const std::string& text, const std::string& source)
{
  YAML::Node root;
  try
  {
    root = YAML::Load(text);
  }
  catch (const YAML::Exception& e)
  {
    throw ConfigError(source + ": not valid YAML: " + e.what());
  }
  std::size_t nodes = 0;
  checkKeys(root, source, "", 0, &nodes);
  return root;
}

std::string readFile(const std::string& path, const std::string& what)
{
  struct stat st;
  if (::stat(path.c_str(), &st) != 0)
  {
    throw ConfigError(what + " '" + path + "' cannot be opened (does it exist?)");
  }
  if (!S_ISREG(st.st_mode))
  {
    throw ConfigError(what + " '" + path + "' is not a regular file");
  }
  if (st.st_size > kMaxFileBytes)
  {
    throw ConfigError(what + " '" + path + "' is " + std::to_string(st.st_size) + " bytes; at most " +
                      std::to_string(kMaxFileBytes) + " are accepted");
  }
  std::ifstream in(path);
  if (!in)
  {
    throw ConfigError(what + " '" + path + "' cannot be opened (permissions?)");
  }
  std::string text(static_cast<std::size_t>(st.st_size), '\0');
  in.read(&text[0], static_cast<std::streamsize>(text.size()));
  text.resize(static_cast<std::size_t>(in.gcount()));
  return text;
}

}  // namespace yaml_util
}  // namespace stereo_ga_pose
