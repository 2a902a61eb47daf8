#include "live_parameters.h"

#include <algorithm>

#include "stereo_ga_pose/core/param_schema.h"

namespace stereo_ga_pose
{
Config toConfig(const EstimatorParams& p)
{
  Config c = Config::__getDefault__();  // every field set, the groups' too
  c.min_fitness = p.min_fitness;
  c.ga_population = p.ga.population;
  c.ga_generations = p.ga.generations;
  c.ga_mutation_rate = p.ga.mutation_rate;
  c.ga_crossover_rate = p.ga.crossover_rate;
  c.ga_max_restarts = p.ga.max_restarts;
  c.ga_max_frame_ms = p.ga.max_frame_ms;
  c.tracking_enabled = p.tracking.enabled;
  c.tracking_generations = p.tracking.generations;
  c.refine_enabled = p.refine.enabled;
  c.publish_tf = p.node.publish_tf;
  return c;
}

EstimatorParams fromConfig(const Config& c, EstimatorParams p)
{
  p.min_fitness = c.min_fitness;
  p.ga.population = c.ga_population;
  p.ga.generations = c.ga_generations;
  p.ga.elite = std::min(p.ga.elite, p.ga.population - 1);
  p.ga.mutation_rate = c.ga_mutation_rate;
  p.ga.crossover_rate = c.ga_crossover_rate;
  p.ga.max_restarts = c.ga_max_restarts;
  p.ga.max_frame_ms = c.ga_max_frame_ms;
  p.tracking.enabled = c.tracking_enabled;
  p.tracking.generations = c.tracking_generations;
  p.refine.enabled = c.refine_enabled;
  p.node.publish_tf = c.publish_tf;
  return p;
}

bool writeLiveChanges(ros::NodeHandle& pnh, const EstimatorParams& before, const EstimatorParams& after)
{
  bool rebuild = false;
  for (const ParamSpec& s : parameterSchema())
  {
    if (s.reconfigure.empty() || s.show(after) == s.show(before))
    {
      continue;
    }
    rebuild = rebuild || s.rebuilds;
    std::string key = s.path;
    std::replace(key.begin(), key.end(), '.', '/');
    if (s.type == "bool")
    {
      pnh.setParam(key, s.show(after) == "true");
    }
    else if (s.type == "int")
    {
      pnh.setParam(key, static_cast<int>(s.numbers(after)[0]));
    }
    else
    {
      pnh.setParam(key, s.numbers(after)[0]);
    }
  }
  return rebuild;
}

}  // namespace stereo_ga_pose
