// Fuzz target: a whole estimate() on small images made of the input's bytes (64x48 per camera, BGR or BGRA),
// with a small search on the reference backend. Only an InputError may come out, and the result is finite
// when valid.
#include <cmath>
#include <cstdint>
#include <cstring>
#include <memory>

#include "stereo_ga_pose/core/cpu_reference.h"
#include "stereo_ga_pose/core/errors.h"
#include "stereo_ga_pose/core/pose_estimator.h"

using namespace stereo_ga_pose;

namespace
{
CameraCalibration camera(double tx)
{
  CameraCalibration c;
  c.width = 64;
  c.height = 48;
  c.K = {60, 0, 32, 0, 60, 24, 0, 0, 1};
  c.R = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  c.P = {60, 0, 32, -60 * tx, 0, 60, 24, 0, 0, 0, 1, 0};
  c.has_P = true;
  return c;
}

PoseEstimator& estimator()
{
  static std::unique_ptr<PoseEstimator> e = []
  {
    const ObjectModel model = ObjectModel::fromYamlString(
        "colors: {red: {hue_deg: [340, 20]}, green: {hue_deg: [90, 150]}}\n"
        "spheres:\n  - {color: red, center: [0.05, 0, 0], radius: 0.02}\n"
        "  - {color: green, center: [-0.05, 0, 0], radius: 0.02}\n  - {color: red, center: [0, 0.05, 0], radius: "
        "0.02}\n"
        "sampling: {inner_points: 8, outer_points: 8}\n",
        "fuzz model");
    EstimatorParams p = EstimatorParams::fromYamlString(
        "ga: {population: 8, generations: 4, max_restarts: 1}\nsearch: {dilation_px: [2, 0]}\n"
        "tracking: {enabled: true, generations: 2}\n",
        "fuzz params");
    return std::make_unique<PoseEstimator>(model, StereoRig(camera(0.0), camera(0.1)), p,
                                           std::make_unique<CpuReferenceBackend>());
  }();
  return *e;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
  if (size < 2)
  {
    return 0;
  }
  const bool alpha = data[0] & 1;
  const int channels = alpha ? 4 : 3;
  const std::size_t bytes = 64u * 48u * channels;
  cv::Mat img[2];
  for (int k = 0; k < 2; ++k)
  {
    img[k] = cv::Mat(48, 64, alpha ? CV_8UC4 : CV_8UC3, cv::Scalar::all(0));
    const std::size_t off = 1 + k * bytes;
    if (off < size)
    {
      std::memcpy(img[k].data, data + off, std::min(bytes, size - off));
    }
  }
  // Now and then a wrong size, to exercise the input checks.
  if (data[0] & 2)
  {
    img[1] = img[1](cv::Rect(0, 0, 32, 48)).clone();
  }
  try
  {
    const PoseEstimate e = estimator().estimate(img[0], img[1], alpha ? PixelOrder::BGRA : PixelOrder::BGR);
    if (e.valid && !(e.pose.t.allFinite() && e.covariance.allFinite() && std::isfinite(e.fitness)))
    {
      __builtin_trap();  // a valid estimate must be finite
    }
  }
  catch (const InputError&)
  {
  }
  return 0;
}
