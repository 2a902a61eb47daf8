#include "stereo_ga_pose/core/stereo_rig.h"

#include <Eigen/Dense>
#include <cmath>
#include <sstream>

#include "stereo_ga_pose/core/errors.h"
#include "yaml_util.h"

namespace stereo_ga_pose
{
namespace
{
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
  os << "distortion_model: plumb_bob\n";
  std::vector<double> d = D;
  d.resize(5, 0.0);
  emitMatrix(os, "distortion_coefficients", 1, 5, d.data(), 5);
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
}

StereoRig::StereoRig(const CameraCalibration& left, const CameraCalibration& right)
{
  left.validate("left camera");
  right.validate("right camera");
  cams_ = {left, right};
  for (int i = 0; i < 2; ++i)
  {
    const auto& P = cams_[i].P;
    Eigen::Matrix3d M;
    M << P[0], P[1], P[2], P[4], P[5], P[6], P[8], P[9], P[10];
    const Eigen::Vector3d p4(P[3], P[7], P[11]);
    centres_[i] = -M.inverse() * p4;
  }
  baseline_ = -right.P[3] / right.P[0];
  if (!(std::abs(baseline_) > 1e-6) || !std::isfinite(baseline_))
  {
    throw ConfigError("right camera: projection_matrix P[0][3] must be -fx * baseline (non-zero) for a stereo pair");
  }
  if (baseline_ < 0.0)
  {
    std::ostringstream os;
    os << "right camera: projection_matrix P[0][3] = " << right.P[3] << " puts the right camera " << -baseline_
       << " m to the LEFT of the left one; P[0][3] must be -fx * baseline < 0 (are the cameras swapped?)";
    throw ConfigError(os.str());
  }
  if (left.P[3] != 0.0 || left.P[7] != 0.0)
  {
    throw ConfigError("left camera: projection_matrix translation column must be zero (left is the reference)");
  }
}

Eigen::Vector2d StereoRig::project(int i, const Eigen::Vector3d& p, double* depth) const
{
  const auto& P = cams_[i].P;
  const double x = P[0] * p.x() + P[1] * p.y() + P[2] * p.z() + P[3];
  const double y = P[4] * p.x() + P[5] * p.y() + P[6] * p.z() + P[7];
  const double w = P[8] * p.x() + P[9] * p.y() + P[10] * p.z() + P[11];
  if (depth)
  {
    *depth = w;
  }
  return Eigen::Vector2d(x / w, y / w);
}

bool StereoRig::projectSphere(int i, const Eigen::Vector3d& p, double radius, Eigen::Vector2d* uv, double* rx,
                              double* ry) const
{
  double depth = 0.0;
  const Eigen::Vector2d c = project(i, p, &depth);
  const double dx = p.x() - centres_[i].x(), dy = p.y() - centres_[i].y(), dz = p.z() - centres_[i].z();
  const double d2 = dx * dx + dy * dy + dz * dz;  // scalar order, mirrored by the device kernels
  const double r2 = radius * radius;
  if (!(depth > radius) || !(d2 > r2))
  {
    return false;
  }
  const double k = radius / std::sqrt(d2 - r2);
  *uv = c;
  *rx = cams_[i].fx() * k;
  *ry = cams_[i].fy() * k;
  return true;
}

Eigen::Vector3d StereoRig::triangulate(const Eigen::Vector2d& uvl, const Eigen::Vector2d& uvr) const
{
  Eigen::Matrix4d A;
  const Eigen::Vector2d uv[2] = {uvl, uvr};
  for (int i = 0; i < 2; ++i)
  {
    const auto& P = cams_[i].P;
    for (int c = 0; c < 4; ++c)
    {
      A(2 * i, c) = uv[i].x() * P[8 + c] - P[c];
      A(2 * i + 1, c) = uv[i].y() * P[8 + c] - P[4 + c];
    }
  }
  Eigen::JacobiSVD<Eigen::Matrix4d> svd(A, Eigen::ComputeFullV);
  const Eigen::Vector4d X = svd.matrixV().col(3);
  return X.head<3>() / X(3);
}

}  // namespace stereo_ga_pose
