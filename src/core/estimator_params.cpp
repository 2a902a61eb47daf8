#include "stereo_ga_pose/core/estimator_params.h"

#include <algorithm>
#include <set>

#include "stereo_ga_pose/core/errors.h"
#include "stereo_ga_pose/core/param_schema.h"
#include "yaml_util.h"

namespace stereo_ga_pose
{
namespace
{
std::string section(const std::string& path)
{
  const std::size_t dot = path.find('.');
  return dot == std::string::npos ? std::string() : path.substr(0, dot);
}

std::string joined(const std::set<std::string>& names)
{
  std::string list;
  for (const auto& n : names)
  {
    list += (list.empty() ? "" : ", ") + n;
  }
  return list;
}

// Levenshtein distance: how a typo is matched to the key it meant.
std::size_t editDistance(const std::string& a, const std::string& b)
{
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j)
  {
    row[j] = j;
  }
  for (std::size_t i = 1; i <= a.size(); ++i)
  {
    std::size_t diag = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j)
    {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diag = up;
    }
  }
  return row[b.size()];
}

// The other components' namespaces a node's parameters hold: image_transport's publisher plugins under
// ~debug_image, its subscriber settings under the input topics' namespaces.
const std::set<std::string>& pluginNamespaces()
{
  static const std::set<std::string> names{"debug_image", "left", "right"};
  return names;
}

// Rejects what the schema does not know, so a typo never silently keeps a default: an unknown key or map is an
// error naming the closest known one. Only the plugin namespaces above are left alone.
void checkKeys(const YAML::Node& root, const std::string& src)
{
  std::set<std::string> sections, scalars, mirrors;
  for (const auto& s : parameterSchema())
  {
    const std::string sec = section(s.path);
    (sec.empty() ? scalars : sections).insert(sec.empty() ? s.path : sec);
    if (!s.reconfigure.empty() && s.reconfigure != s.path)
    {
      mirrors.insert(s.reconfigure);
    }
  }
  for (const auto& kv : root)
  {
    const std::string key = kv.first.as<std::string>();
    const YAML::Node& value = kv.second;
    for (const auto& r : renamedParameters())
    {
      if (key == r.old_name && !value.IsMap())
      {
        throw ConfigError(src + ": parameter '" + key + "' was renamed: the setting is '" + r.new_path +
                          "' (rosparam ~" + section(r.new_path) + "/" + r.new_path.substr(r.new_path.find('.') + 1) +
                          ", dynamic_reconfigure " + r.new_reconfigure +
                          "); delete the old key (rosparam delete) or reload the YAML (CHANGELOG.rst, 0.2.0)");
      }
    }
    if (sections.count(key))
    {
      if (!value.IsMap())
      {
        throw ConfigError(src + ": field '" + key + "' must be a map");
      }
      std::set<std::string> known;
      for (const auto& s : parameterSchema())
      {
        if (section(s.path) == key)
        {
          known.insert(s.path.substr(key.size() + 1));
        }
      }
      for (const auto& sub : value)
      {
        const std::string name = sub.first.as<std::string>();
        if (!known.count(name))
        {
          throw ConfigError(src + ": unknown field '" + clipped(key + "." + name) + "' (known: " + joined(known) + ")");
        }
      }
    }
    else if (!scalars.count(key) && !mirrors.count(key) && !(value.IsMap() && pluginNamespaces().count(key)))
    {
      std::string closest;
      std::size_t best = std::string::npos;
      for (const std::set<std::string>* names : {&sections, &scalars})
      {
        for (const std::string& n : *names)
        {
          const std::size_t d = editDistance(key, n);
          if (d < best)
          {
            best = d;
            closest = n;
          }
        }
      }
      throw ConfigError(src + ": unknown " + (value.IsMap() ? "section" : "parameter") + " '" + clipped(key) +
                        "' (closest: '" + closest + "'" + (best <= 2 ? ", a typo?" : "") +
                        "; top-level keys: " + joined(scalars) + "; sections: " + joined(sections) +
                        "; other components' namespaces: " + joined(pluginNamespaces()) + ")");
    }
  }
}

// The node at a dotted path; false when it is absent.
bool at(const YAML::Node& root, const std::string& path, YAML::Node* out)
{
  const std::string sec = section(path);
  const YAML::Node first = root[sec.empty() ? path : sec];
  if (!first)
  {
    return false;
  }
  if (sec.empty())
  {
    *out = first;
    return true;
  }
  const YAML::Node leaf = first[path.substr(sec.size() + 1)];
  if (!leaf)
  {
    return false;
  }
  *out = leaf;
  return true;
}
}  // namespace

EstimatorParams EstimatorParams::paperPreset()
{
  EstimatorParams p;
  p.ga = GaParams::paperPreset();
  p.refine.enabled = false;
  p.occlusion.min_spheres = 0;  // the paper's validity: the fitness alone
  p.dilation_px = {0};
  p.blob_seeds = 0;  // the paper's GA starts from random individuals
  p.seed_stop = false;
  return p;
}

EstimatorParams EstimatorParams::fromYamlString(const std::string& text, const std::string& src)
{
  const YAML::Node root = yaml_util::parse(text, src);
  if (root.IsNull())
  {
    EstimatorParams p;
    p.source = src;
    return p;
  }
  if (!root.IsMap())
  {
    throw ConfigError(src + ": the parameter file must be a YAML map");
  }
  checkKeys(root, src);
  EstimatorParams p;
  for (const auto& s : parameterSchema())  // in the schema's order: `preset` first
  {
    YAML::Node n;
    if (at(root, s.path, &n))
    {
      s.read(p, n, src);
    }
  }
  p.source = src;
  p.validate(src);
  return p;
}

EstimatorParams EstimatorParams::loadFile(const std::string& path)
{
  return fromYamlString(yaml_util::readFile(path, "parameter file"), path);
}

void EstimatorParams::validate(const std::string& src) const
{
  const auto fail = [&](const std::string& m) { throw ConfigError(src + ": " + m); };
  checkSchemaBounds(*this, src);
  ga.validate(src);
  if (!(z_min < z_max) || !(x_min < x_max) || !(y_min < y_max))
  {
    fail("search ranges must be [min, max] with min < max");
  }
  if (dilation_px.empty() || dilation_px.back() != 0)
  {
    fail("search.dilation_px must list pixel radii in [0, 100] ending with 0, e.g. [12, 4, 0]");
  }
  if (ga.generations < static_cast<int>(dilation_px.size()) - 1)
  {
    fail("ga.generations must be at least one per coarse level of search.dilation_px");
  }
  if (!node.models.empty() && !node.model.empty())
  {
    fail("set either model (one object) or models (a list), not both");
  }
  if (node.models.size() > 1 && colors.adapt)
  {
    fail(
        "colors.adapt needs a single model: with several models one classification serves them all, so no "
        "model may turn its hue windows");
  }
  if (node.models.size() > 1 && !node.child_frame_id.empty())
  {
    fail(
        "child_frame_id names one tf frame; with several models each model's frame_id is its tf child (leave "
        "child_frame_id empty)");
  }
  if (node.models.size() > 1 && !node.colors_file.empty())
  {
    fail(
        "colors_file holds one model's colours; with several models each model's colour services write "
        "$ROS_HOME/stereo_ga_pose_<frame_id>.yaml, a model file to list in models (leave colors_file empty)");
  }
  if (!(refine.window_scale > 1.0) || !(refine.min_area_ratio < refine.max_area_ratio))
  {
    fail("refine: window_scale > 1 and min_area_ratio < max_area_ratio are required");
  }
}

}  // namespace stereo_ga_pose
