// The settings a shell hands to the backend registry (backends/registry.h): plain data, part of the
// parameter schema. The core never creates a backend; it is given one.
#pragma once

#include <string>

namespace stereo_ga_pose
{
struct OpenClOptions
{
  int platform = -1;                // -1: the first platform with a matching device
  std::string device_type = "any";  // any | gpu | accelerator | cpu
  std::string kernel_dir;           // folder of sgp_fitness.cl and sgp_fitness.h; empty: the package's kernel/
};

struct XrtOptions
{
  int device = 0;
  std::string xclbin;  // path of the xclbin built by kernel/Makefile
  std::string kernel = "sgp_fitness";
  int timeout_ms = 1000;
};

struct BackendOptions
{
  std::string name = "cpu";  // a name the registry knows (backends/registry.h), or "auto"
  int threads = 0;           // CPU threads for the fitness (0 = all cores); results do not depend on it
  OpenClOptions opencl;
  XrtOptions xrt;
};

}  // namespace stereo_ga_pose
