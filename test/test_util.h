// Shared helpers of the core tests: the package's default model and a renderer-made rig.
#pragma once

#include <gtest/gtest.h>

#include <string>

#include "stereo_ga_pose/core/errors.h"
#include "stereo_ga_pose/core/object_model.h"
#include "stereo_ga_pose/render/stereo_renderer.h"

namespace stereo_ga_pose
{
inline std::string sourcePath(const std::string& rel) { return std::string(SGP_SOURCE_DIR) + "/" + rel; }

inline ObjectModel defaultModel() { return ObjectModel::loadFile(sourcePath("config/model_4ball.yaml")); }

/// Runs `f`, expects a T whose message contains every one of `parts`.
template <typename T, typename F>
void expectError(F f, std::initializer_list<const char*> parts)
{
  try
  {
    f();
    ADD_FAILURE() << "no exception thrown";
  }
  catch (const T& e)
  {
    for (const char* p : parts)
    {
      EXPECT_NE(std::string(e.what()).find(p), std::string::npos) << "message '" << e.what() << "' lacks '" << p << "'";
    }
  }
}

}  // namespace stereo_ga_pose
