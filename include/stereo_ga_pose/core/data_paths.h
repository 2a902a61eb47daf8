// Where the package's data files (model, kernels, sample bag) live at run time: the share directory of
// the install or devel space the core library was loaded from, never a source path compiled in.
#pragma once

#include <string>

namespace stereo_ga_pose
{
/// The package's share directory: $SGP_SHARE_DIR when set, else <folder of this library>/../share/stereo_ga_pose
/// (install and devel spaces), else an entry of $ROS_PACKAGE_PATH holding the package. Throws ConfigError,
/// listing what was tried, when none holds `config/model_4ball.yaml`.
std::string packageShareDir();

/// `relative` (e.g. "config/model_4ball.yaml") inside packageShareDir().
std::string packageDataFile(const std::string& relative);

}  // namespace stereo_ga_pose
