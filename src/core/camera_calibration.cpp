#include "stereo_ga_pose/core/camera_calibration.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "matrix_util.h"
#include "stereo_ga_pose/core/distortion.h"
#include "stereo_ga_pose/core/errors.h"
#include "yaml_util.h"

namespace stereo_ga_pose
{
namespace
{
using detail::isRotation;
using detail::rowMajor3;
using yaml_util::as;
using yaml_util::numbers;

template <std::size_t N>
bool readMatrix(const YAML::Node& root, const std::string& key, const std::string& src, int rows, int cols,
                std::array<double, N>* out)
{
  if (!root[key])
  {
    return false;
  }
  const YAML::Node m = root[key];
  if (!m.IsMap() || !m["data"])
  {
    throw ConfigError(src + ": field '" + key + "' must be a map {rows: " + std::to_string(rows) +
                      ", cols: " + std::to_string(cols) + ", data: [...]}");
  }
  const std::vector<double> d = numbers(m["data"], src, key + ".data", N);
  std::copy(d.begin(), d.end(), out->begin());
  return true;
}

void emitMatrix(std::ostringstream& os, const char* key, int rows, int cols, const double* data, int n)
{
  os << key << ":\n  rows: " << rows << "\n  cols: " << cols << "\n  data: [";
  for (int i = 0; i < n; ++i)
  {
    os << (i ? ", " : "") << data[i];
  }
  os << "]\n";
}
}  // namespace

CameraCalibration CameraCalibration::fromYamlString(const std::string& text, const std::string& src)
{
  const YAML::Node root = yaml_util::parse(text, src);
  if (!root.IsMap())
  {
    throw ConfigError(src + ": a camera calibration must be a YAML map (camera_calibration format)");
  }
  CameraCalibration c;
  c.width = as<int>(yaml_util::require(root, "image_width", src, ""), src, "image_width", "an integer");
  c.height = as<int>(yaml_util::require(root, "image_height", src, ""), src, "image_height", "an integer");
  if (root["camera_name"])
  {
    c.camera_name = as<std::string>(root["camera_name"], src, "camera_name", "a string");
  }
  if (!readMatrix(root, "camera_matrix", src, 3, 3, &c.K))
  {
    throw ConfigError(src + ": missing field 'camera_matrix'");
  }
  if (root["distortion_model"])
  {
    c.distortion_model = as<std::string>(root["distortion_model"], src, "distortion_model", "a string");
  }
  if (root["distortion_coefficients"])
  {
    const YAML::Node d = root["distortion_coefficients"];
    if (!d.IsMap() || !d["data"])
    {
      throw ConfigError(src + ": field 'distortion_coefficients' must be a map {rows, cols, data: [...]}");
    }
    c.D = numbers(d["data"], src, "distortion_coefficients.data", 0);
  }
  if (!readMatrix(root, "rectification_matrix", src, 3, 3, &c.R))
  {
    c.R = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  }
  c.has_P = readMatrix(root, "projection_matrix", src, 3, 4, &c.P);
  c.validate(src);
  return c;
}

CameraCalibration CameraCalibration::loadYamlFile(const std::string& path)
{
  return fromYamlString(yaml_util::readFile(path, "calibration file"), path);
}

std::string CameraCalibration::toYamlString() const
{
  std::ostringstream os;
  os.precision(12);
  os << "image_width: " << width << "\nimage_height: " << height << "\ncamera_name: " << camera_name << "\n";
  emitMatrix(os, "camera_matrix", 3, 3, K.data(), 9);
  os << "distortion_model: " << (distortion_model.empty() ? "plumb_bob" : distortion_model) << "\n";
  std::vector<double> d = D;
  if (d.empty())
  {
    d.resize(5, 0.0);
  }
  emitMatrix(os, "distortion_coefficients", 1, static_cast<int>(d.size()), d.data(), static_cast<int>(d.size()));
  emitMatrix(os, "rectification_matrix", 3, 3, R.data(), 9);
  emitMatrix(os, "projection_matrix", 3, 4, P.data(), 12);
  return os.str();
}

void CameraCalibration::validate(const std::string& src) const
{
  if (width <= 0 || height <= 0 || width > kMaxImageSide || height > kMaxImageSide)
  {
    throw ConfigError(src + ": image_width and image_height must be in [1, " + std::to_string(kMaxImageSide) +
                      "], got " + std::to_string(width) + "x" + std::to_string(height));
  }
  if (!has_P)
  {
    throw ConfigError(src + ": missing field 'projection_matrix' (P): rectified stereo needs both P matrices");
  }
  for (std::size_t i = 0; i < P.size(); ++i)
  {
    if (!std::isfinite(P[i]))
    {
      throw ConfigError(src + ": projection_matrix.data[" + std::to_string(i) + "] is not finite");
    }
  }
  if (!(fx() > 0.0) || !(fy() > 0.0))
  {
    std::ostringstream os;
    os << src << ": projection_matrix fx and fy must be positive, got fx=" << fx() << " fy=" << fy();
    throw ConfigError(os.str());
  }
  // Sane magnitudes: a focal length of 1e300 or a principal point at 1e12 px is a typo, and would overflow the
  // pixel arithmetic downstream.
  if (fx() > 1e6 || fy() > 1e6 || std::abs(cx()) > 100.0 * width || std::abs(cy()) > 100.0 * height ||
      std::abs(P[3]) > 1e9 || std::abs(P[7]) > 1e9)
  {
    std::ostringstream os;
    os << src << ": projection_matrix out of range (fx, fy <= 1e6 px, |cx| <= 100 * width, |cy| <= 100 * height, "
       << "|P[0][3]|, |P[1][3]| <= 1e9), got fx=" << fx() << " fy=" << fy() << " cx=" << cx() << " cy=" << cy();
    throw ConfigError(os.str());
  }
  if (P[8] != 0.0 || P[9] != 0.0 || P[10] != 1.0)
  {
    throw ConfigError(src + ": projection_matrix third row must be [0, 0, 1, *] (a rectified camera)");
  }
  Distortion::fromCalibration(*this, src);
  if (!isRotation(rowMajor3(R.data())))
  {
    std::ostringstream os;
    os << src << ": rectification_matrix (R) must be a rotation (R^T R = I within 1e-6, det +1), got [";
    for (int i = 0; i < 9; ++i)
    {
      os << (i ? ", " : "") << R[i];
    }
    os << "]";
    throw ConfigError(os.str());
  }
  // K and P are checked against each other, so K must be there: an all-zero K is an uncalibrated camera_info.
  for (std::size_t i = 0; i < K.size(); ++i)
  {
    if (!std::isfinite(K[i]))
    {
      throw ConfigError(src + ": camera_matrix.data[" + std::to_string(i) + "] is not finite");
    }
  }
  if (!(K[0] > 0.0) || !(K[4] > 0.0))
  {
    std::ostringstream os;
    os << src << ": camera_matrix (K) fx and fy must be positive, got fx=" << K[0] << " fy=" << K[4]
       << (K[0] == 0.0 && K[4] == 0.0 ? " (an all-zero K: is the camera calibrated?)" : "");
    throw ConfigError(os.str());
  }
  // A camera_info whose P comes from another calibration (another resolution, another camera) is the usual
  // way K and P disagree; rectification itself changes the focal length by a few per cent, not by half.
  {
    const double ax = fx() / K[0], ay = fy() / K[4];
    if (!(ax > 1.0 / 1.5 && ax < 1.5) || !(ay > 1.0 / 1.5 && ay < 1.5))
    {
      std::ostringstream os;
      os << src << ": projection_matrix (P) disagrees with camera_matrix (K): P's fx, fy = " << fx() << ", " << fy()
         << " but K's are " << K[0] << ", " << K[4] << " (expected within a factor 1.5: are they from the same "
         << "calibration and resolution?)";
      throw ConfigError(os.str());
    }
  }
}

void CameraCalibration::validateRaw(const std::string& src) const
{
  validate(src);  // K finite, fx and fy positive and agreeing with P
  if (!(K[0] > 0.0) || !(K[4] > 0.0) || K[0] > 1e6 || K[4] > 1e6 || K[3] != 0.0 || K[6] != 0.0 || K[7] != 0.0 ||
      K[8] != 1.0 || std::abs(K[2]) > 100.0 * width || std::abs(K[5]) > 100.0 * height)
  {
    std::ostringstream os;
    os << src << ": camera_matrix (K) must be [fx, s, cx, 0, fy, cy, 0, 0, 1] with 0 < fx, fy <= 1e6 (raw input "
       << "projects through K), got fx=" << K[0] << " fy=" << K[4] << " cx=" << K[2] << " cy=" << K[5];
    throw ConfigError(os.str());
  }
}

RigExtrinsics RigExtrinsics::fromYamlString(const std::string& text, const std::string& src)
{
  const YAML::Node root = yaml_util::parse(text, src);
  if (!root.IsMap())
  {
    throw ConfigError(src +
                      ": extrinsics must be a YAML map {rotation: [9 numbers, row-major] or quaternion: "
                      "[x, y, z, w], translation: [x, y, z]} with p_right = R p_left + t");
  }
  RigExtrinsics e;
  if (root["rotation"] && root["quaternion"])
  {
    throw ConfigError(src + ": give either 'rotation' or 'quaternion', not both");
  }
  if (root["rotation"])
  {
    const std::vector<double> r = numbers(root["rotation"], src, "rotation", 9);
    e.R = rowMajor3(r.data());
  }
  else if (root["quaternion"])
  {
    const std::vector<double> q = numbers(root["quaternion"], src, "quaternion", 4);
    const Eigen::Quaterniond qq(q[3], q[0], q[1], q[2]);
    if (!(std::abs(qq.norm() - 1.0) < 1e-3))
    {
      throw ConfigError(src + ": quaternion must have unit norm, got " + std::to_string(qq.norm()));
    }
    e.R = qq.normalized().toRotationMatrix();
  }
  else
  {
    throw ConfigError(src + ": missing field 'rotation' (or 'quaternion')");
  }
  const std::vector<double> t = numbers(yaml_util::require(root, "translation", src, ""), src, "translation", 3);
  e.t = Eigen::Vector3d(t[0], t[1], t[2]);
  for (const auto& kv : root)
  {
    const std::string key = kv.first.as<std::string>();
    if (key != "rotation" && key != "quaternion" && key != "translation")
    {
      throw ConfigError(src + ": unknown field '" + key + "' (expected rotation or quaternion, and translation)");
    }
  }
  if (!isRotation(e.R))
  {
    throw ConfigError(src + ": rotation must be a rotation matrix (R^T R = I within 1e-6, det +1)");
  }
  if (!e.t.allFinite() || e.t.norm() > 1e3)
  {
    throw ConfigError(src + ": translation must be finite and at most 1000 m");
  }
  return e;
}

RigExtrinsics RigExtrinsics::loadYamlFile(const std::string& path)
{
  return fromYamlString(yaml_util::readFile(path, "extrinsics file"), path);
}

}  // namespace stereo_ga_pose
