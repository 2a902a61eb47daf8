#include "stereo_ga_pose/core/object_model.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>

#include "stereo_ga_pose/core/errors.h"
#include "yaml_util.h"

namespace stereo_ga_pose
{
namespace
{
using yaml_util::as;
using yaml_util::asFinite;
using yaml_util::numbers;
using yaml_util::require;

float hueField(const YAML::Node& n, const std::string& src, const std::string& field)
{
  const double h = asFinite(n, src, field);
  if (h < 0.0 || h > 360.0)
  {
    throw ConfigError(src + ": field '" + field + "' must be a hue in [0, 360] degrees, got " + n.Scalar());
  }
  return static_cast<float>(h);
}

float unitField(const YAML::Node& parent, const std::string& key, const std::string& src, const std::string& field,
                float fallback)
{
  if (!parent[key])
  {
    return fallback;
  }
  const double v = asFinite(parent[key], src, field);
  if (v < 0.0 || v > 1.0)
  {
    throw ConfigError(src + ": field '" + field + "' must be in [0, 1], got " + parent[key].Scalar());
  }
  return static_cast<float>(v);
}

std::vector<double> radii(const YAML::Node& n, const std::string& src, const std::string& field, double lo, double hi)
{
  std::vector<double> r = numbers(n, src, field, 0);
  if (r.empty())
  {
    throw ConfigError(src + ": field '" + field + "' must list at least one radius");
  }
  for (double v : r)
  {
    if (!(v > lo && v < hi))
    {
      throw ConfigError(src + ": field '" + field + "' radii must lie in (" + std::to_string(lo) + ", " +
                        std::to_string(hi) + ") projected radii");
    }
  }
  return r;
}
}  // namespace

ObjectModel ObjectModel::fromYamlString(const std::string& yaml_text, const std::string& src)
{
  const YAML::Node root = yaml_util::parse(yaml_text, src);
  if (!root.IsMap())
  {
    throw ConfigError(src + ": the model must be a YAML map with 'colors' and 'spheres'");
  }
  ObjectModel m;
  if (root["frame_id"])
  {
    m.frame_id = as<std::string>(root["frame_id"], src, "frame_id", "a string");
    if (m.frame_id.empty())
    {
      throw ConfigError(src + ": field 'frame_id' must not be empty");
    }
  }

  const YAML::Node colors = require(root, "colors", src, "");
  if (!colors.IsMap() || colors.size() == 0)
  {
    throw ConfigError(src + ": field 'colors' must be a non-empty map of colour name -> {hue_deg, ...}");
  }
  if (colors.size() > static_cast<std::size_t>(kMaxColors))
  {
    throw ConfigError(src + ": field 'colors' has " + std::to_string(colors.size()) + " colours; at most " +
                      std::to_string(kMaxColors) + " are supported");
  }
  std::map<std::string, int> color_index;
  for (const auto& kv : colors)
  {
    ColorClass c;
    c.name = kv.first.as<std::string>();
    const std::string f = "colors." + c.name + ".";
    const YAML::Node body = kv.second;
    if (!body.IsMap())
    {
      throw ConfigError(src + ": field 'colors." + c.name + "' must be a map {hue_deg: [lo, hi], ...}");
    }
    const YAML::Node hue = require(body, "hue_deg", src, f);
    if (!hue.IsSequence() || hue.size() != 2)
    {
      throw ConfigError(src + ": field '" + f + "hue_deg' must be [lo, hi] in degrees");
    }
    c.hue_lo_deg = hueField(hue[0], src, f + "hue_deg[0]");
    c.hue_hi_deg = hueField(hue[1], src, f + "hue_deg[1]");
    c.min_saturation = unitField(body, "min_saturation", src, f + "min_saturation", 0.0f);
    c.min_value = unitField(body, "min_value", src, f + "min_value", 0.0f);
    color_index[c.name] = static_cast<int>(m.colors.size());
    m.colors.push_back(c);
  }

  const YAML::Node spheres = require(root, "spheres", src, "");
  if (!spheres.IsSequence() || spheres.size() == 0)
  {
    throw ConfigError(src + ": field 'spheres' must be a non-empty list (the model is empty)");
  }
  if (spheres.size() > 64)
  {
    throw ConfigError(src + ": field 'spheres' has " + std::to_string(spheres.size()) + " spheres; at most 64");
  }
  for (std::size_t i = 0; i < spheres.size(); ++i)
  {
    const std::string f = "spheres[" + std::to_string(i) + "].";
    const YAML::Node s = spheres[i];
    if (!s.IsMap())
    {
      throw ConfigError(src + ": field 'spheres[" + std::to_string(i) + "]' must be a map");
    }
    Sphere sp;
    sp.name = s["name"] ? as<std::string>(s["name"], src, f + "name", "a string") : "sphere" + std::to_string(i);
    const std::string color = as<std::string>(require(s, "color", src, f), src, f + "color", "a colour name");
    const auto it = color_index.find(color);
    if (it == color_index.end())
    {
      std::string known;
      for (const auto& c : m.colors)
      {
        known += (known.empty() ? "" : ", ") + c.name;
      }
      throw ConfigError(src + ": field '" + f + "color' names unknown colour '" + color + "' (known: " + known + ")");
    }
    sp.color = it->second;
    const std::vector<double> c = numbers(require(s, "center", src, f), src, f + "center", 3);
    sp.center = Eigen::Vector3d(c[0], c[1], c[2]);
    if (!(sp.center.norm() <= 10.0))
    {
      throw ConfigError(src + ": field '" + f + "center' must lie within 10 m of the object origin (metres)");
    }
    sp.radius = asFinite(require(s, "radius", src, f), src, f + "radius");
    if (!(sp.radius > 0.0) || sp.radius > 5.0)
    {
      throw ConfigError(src + ": field '" + f + "radius' must be positive and at most 5 (metres), got " +
                        s["radius"].Scalar());
    }
    m.spheres.push_back(sp);
  }

  if (root["sampling"])
  {
    const YAML::Node s = root["sampling"];
    if (!s.IsMap())
    {
      throw ConfigError(src + ": field 'sampling' must be a map {inner_points, outer_points}");
    }
    auto count = [&](const char* key, int fallback)
    {
      if (!s[key])
      {
        return fallback;
      }
      const int n = as<int>(s[key], src, std::string("sampling.") + key, "an integer");
      if (n < 1 || n > 256)
      {
        throw ConfigError(src + ": field 'sampling." + key + "' must be in [1, 256], got " + s[key].Scalar());
      }
      return n;
    };
    m.sampling.inner_points = count("inner_points", m.sampling.inner_points);
    m.sampling.outer_points = count("outer_points", m.sampling.outer_points);
    // The paper's pattern: as many outer as inner points, which keeps each camera's fitness in [-0.5, 0.5]
    // (min_fitness and stop_fitness are on that scale).
    if (m.sampling.inner_points != m.sampling.outer_points)
    {
      throw ConfigError(src + ": fields 'sampling.inner_points' and 'sampling.outer_points' must be equal (got " +
                        std::to_string(m.sampling.inner_points) + " and " + std::to_string(m.sampling.outer_points) +
                        "): the fitness is only in [-0.5, 0.5] with as many outer as inner points");
    }
    if (s["inner_radii"])
    {
      m.sampling.inner_radii = radii(s["inner_radii"], src, "sampling.inner_radii", 0.0, 1.0);
    }
    if (s["outer_radii"])
    {
      m.sampling.outer_radii = radii(s["outer_radii"], src, "sampling.outer_radii", 1.0, 10.0);
    }
  }
  return m;
}

std::string ObjectModel::toYaml() const
{
  YAML::Emitter e;
  e.SetFloatPrecision(6);
  e.SetDoublePrecision(9);
  e << YAML::BeginMap << YAML::Key << "frame_id" << YAML::Value << frame_id;
  e << YAML::Key << "colors" << YAML::Value << YAML::BeginMap;
  for (const ColorClass& c : colors)
  {
    e << YAML::Key << c.name << YAML::Value << YAML::Flow << YAML::BeginMap;
    e << YAML::Key << "hue_deg" << YAML::Value << YAML::Flow << YAML::BeginSeq << c.hue_lo_deg << c.hue_hi_deg
      << YAML::EndSeq;
    e << YAML::Key << "min_saturation" << YAML::Value << c.min_saturation;
    e << YAML::Key << "min_value" << YAML::Value << c.min_value << YAML::EndMap;
  }
  e << YAML::EndMap << YAML::Key << "spheres" << YAML::Value << YAML::BeginSeq;
  for (const Sphere& sp : spheres)
  {
    e << YAML::Flow << YAML::BeginMap << YAML::Key << "name" << YAML::Value << sp.name;
    e << YAML::Key << "color" << YAML::Value << colors[static_cast<std::size_t>(sp.color)].name;
    e << YAML::Key << "center" << YAML::Value << YAML::Flow << YAML::BeginSeq << sp.center.x() << sp.center.y()
      << sp.center.z() << YAML::EndSeq;
    e << YAML::Key << "radius" << YAML::Value << sp.radius << YAML::EndMap;
  }
  e << YAML::EndSeq << YAML::Key << "sampling" << YAML::Value << YAML::Flow << YAML::BeginMap;
  e << YAML::Key << "inner_points" << YAML::Value << sampling.inner_points;
  e << YAML::Key << "outer_points" << YAML::Value << sampling.outer_points;
  e << YAML::Key << "inner_radii" << YAML::Value << YAML::Flow << sampling.inner_radii;
  e << YAML::Key << "outer_radii" << YAML::Value << YAML::Flow << sampling.outer_radii << YAML::EndMap;
  e << YAML::EndMap;
  return std::string(e.c_str()) + "\n";
}

void ObjectModel::saveFile(const std::string& path, const std::string& comment) const
{
  // The node often runs as root: never write through a symlink, never replace a file this package did not write,
  // and never leave a half-written model behind (a temporary file beside it, then rename).
  struct stat st;
  if (::lstat(path.c_str(), &st) == 0)
  {
    if (S_ISLNK(st.st_mode))
    {
      throw ConfigError("the model file '" + path + "' is a symlink: refusing to write through it");
    }
    if (!S_ISREG(st.st_mode))
    {
      throw ConfigError("the model file '" + path + "' exists and is not a regular file: refusing to replace it");
    }
    std::string text;
    try
    {
      text = yaml_util::readFile(path, "model file");
      fromYamlString(text, path);
    }
    catch (const ConfigError& e)
    {
      throw ConfigError("'" + path + "' exists and is not a model YAML: refusing to replace it (" + e.what() + ")");
    }
    if (text.compare(0, std::strlen(kSavedModelHeader), kSavedModelHeader) != 0)
    {
      throw ConfigError("'" + path + "' exists and was not written by stereo_ga_pose (its first line is not '" +
                        kSavedModelHeader + "...'): refusing to replace it; remove it or choose another file");
    }
  }
  const std::string tmp_template = path + ".XXXXXX";
  std::vector<char> tmp(tmp_template.begin(), tmp_template.end());
  tmp.push_back('\0');
  const int fd = ::mkstemp(tmp.data());
  if (fd < 0)
  {
    throw ConfigError("cannot write the model file '" + path + "': cannot create a temporary file beside it (" +
                      std::strerror(errno) + ")");
  }
  ::fchmod(fd, 0644);
  const std::string text = std::string(kSavedModelHeader) + comment + "\n" + toYaml() + "\n";
  bool ok = ::write(fd, text.data(), text.size()) == static_cast<ssize_t>(text.size()) && ::fsync(fd) == 0;
  ok = ::close(fd) == 0 && ok;
  if (!ok || ::rename(tmp.data(), path.c_str()) != 0)
  {
    const std::string why = std::strerror(errno);
    ::unlink(tmp.data());
    throw ConfigError("cannot write the model file '" + path + "' (" + why + ")");
  }
}

ObjectModel ObjectModel::loadFile(const std::string& path)
{
  return fromYamlString(yaml_util::readFile(path, "model file"), path);
}

}  // namespace stereo_ga_pose
