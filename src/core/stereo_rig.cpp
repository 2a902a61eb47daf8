#include "stereo_ga_pose/core/stereo_rig.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "stereo_ga_pose/core/errors.h"
#include "yaml_util.h"

namespace stereo_ga_pose
{
namespace
{
using yaml_util::as;
using yaml_util::numbers;

Eigen::Matrix3d rowMajor3(const double* d) { return Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(d); }

// R^T R = I within 1e-6 and det +1: what a camera_info R and an extrinsics rotation must be.
bool isRotation(const Eigen::Matrix3d& R)
{
  return R.allFinite() && (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() < 1e-6 &&
         R.determinant() > 0.0;
}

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
  // A camera_info whose P comes from another calibration (another resolution, another camera) is the usual
  // way K and P disagree; rectification itself changes the focal length by a few per cent, not by half.
  if (K[0] != 0.0 || K[4] != 0.0)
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
  validate(src);
  for (std::size_t i = 0; i < K.size(); ++i)
  {
    if (!std::isfinite(K[i]))
    {
      throw ConfigError(src + ": camera_matrix.data[" + std::to_string(i) + "] is not finite");
    }
  }
  if (!(K[0] > 0.0) || !(K[4] > 0.0) || K[0] > 1e6 || K[4] > 1e6 || K[3] != 0.0 || K[6] != 0.0 || K[7] != 0.0 ||
      K[8] != 1.0 || std::abs(K[2]) > 100.0 * width || std::abs(K[5]) > 100.0 * height)
  {
    std::ostringstream os;
    os << src << ": camera_matrix (K) must be [fx, s, cx, 0, fy, cy, 0, 0, 1] with 0 < fx, fy <= 1e6 (raw input "
       << "projects through K), got fx=" << K[0] << " fy=" << K[4] << " cx=" << K[2] << " cy=" << K[5];
    throw ConfigError(os.str());
  }
}

Distortion Distortion::fromCalibration(const CameraCalibration& c, const std::string& src)
{
  Distortion d;
  for (std::size_t i = 0; i < c.D.size(); ++i)
  {
    if (!std::isfinite(c.D[i]) || std::abs(c.D[i]) > 1e6)
    {
      throw ConfigError(src + ": distortion_coefficients.data[" + std::to_string(i) + "] is not a finite number " +
                        "of sane size");
    }
  }
  const auto length = [&](std::initializer_list<std::size_t> ok, const char* which)
  {
    for (std::size_t n : ok)
    {
      if (c.D.size() == n)
      {
        return;
      }
    }
    throw ConfigError(src + ": distortion_coefficients (D) for distortion_model '" + c.distortion_model + "' must " +
                      "have " + which + " coefficients, got " + std::to_string(c.D.size()));
  };
  if (c.distortion_model == "plumb_bob")
  {
    if (!c.D.empty())
    {
      length({4, 5}, "4 or 5 (k1 k2 p1 p2 [k3])");
    }
    d.model = Model::kPlumbBob;
  }
  else if (c.distortion_model == "rational_polynomial")
  {
    if (!c.D.empty())
    {
      length({5, 8}, "5 or 8 (k1 k2 p1 p2 k3 [k4 k5 k6])");
    }
    d.model = Model::kRationalPolynomial;
  }
  else if (c.distortion_model == "equidistant")
  {
    if (!c.D.empty())
    {
      length({4}, "4 (k1 k2 k3 k4)");
    }
    d.model = Model::kEquidistant;
  }
  else if (!c.D.empty() || !c.distortion_model.empty())
  {
    throw ConfigError(src + ": unknown distortion_model '" + c.distortion_model +
                      "' (expected plumb_bob, rational_polynomial or equidistant)");
  }
  std::copy(c.D.begin(), c.D.end(), d.k.begin());
  if (d.none())
  {
    d.model = Model::kNone;
  }
  return d;
}

bool Distortion::none() const
{
  return model == Model::kNone || std::all_of(k.begin(), k.end(), [](double v) { return v == 0.0; });
}

Eigen::Vector2d Distortion::apply(const Eigen::Vector2d& xy) const
{
  const double x = xy.x(), y = xy.y(), r2 = x * x + y * y;
  switch (model)
  {
    case Model::kNone:
      return xy;
    case Model::kEquidistant:
    {
      const double r = std::sqrt(r2), th = std::atan(r), t2 = th * th;
      const double thd = th * (1.0 + t2 * (k[0] + t2 * (k[1] + t2 * (k[2] + t2 * k[3]))));
      const double s = r > 1e-12 ? thd / r : 1.0;
      return Eigen::Vector2d(x * s, y * s);
    }
    default:
    {
      double radial = 1.0 + r2 * (k[0] + r2 * (k[1] + r2 * k[4]));
      radial /= 1.0 + r2 * (k[5] + r2 * (k[6] + r2 * k[7]));
      return Eigen::Vector2d(x * radial + 2.0 * k[2] * x * y + k[3] * (r2 + 2.0 * x * x),
                             y * radial + k[2] * (r2 + 2.0 * y * y) + 2.0 * k[3] * x * y);
    }
  }
}

bool Distortion::undistort(const Eigen::Vector2d& target, Eigen::Vector2d* xy) const
{
  Eigen::Vector2d p = target;
  if (model == Model::kNone)
  {
    *xy = p;
    return true;
  }
  for (int it = 0; it < 50; ++it)
  {
    const Eigen::Vector2d f = apply(p) - target;
    if (f.norm() < 1e-13)
    {
      *xy = p;
      return true;
    }
    const double h = 1e-7;
    Eigen::Matrix2d J;
    J.col(0) = (apply(p + Eigen::Vector2d(h, 0)) - apply(p - Eigen::Vector2d(h, 0))) / (2 * h);
    J.col(1) = (apply(p + Eigen::Vector2d(0, h)) - apply(p - Eigen::Vector2d(0, h))) / (2 * h);
    const Eigen::Vector2d step = J.partialPivLu().solve(f);
    if (!step.allFinite())
    {
      return false;
    }
    p -= step;
  }
  *xy = p;
  return (apply(p) - target).norm() < 1e-9;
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
  rect_ = rowMajor3(left.R.data());
  for (int i = 0; i < 2; ++i)
  {
    const auto& P = cams_[i].P;
    intrinsics_[i] = {P[0], P[5], P[2], P[6]};
    term_[i] = P;
    term_scale_[i] = {P[0], P[5]};
  }
  // The right camera in the left camera's optical frame: p_rect_right = p_rect_left + t_rect, with
  // p_rect = R p_camera in each camera.
  const Eigen::Vector3d t_rect = -centres_[1];
  extrinsics_.R = rowMajor3(right.R.data()).transpose() * rect_;
  extrinsics_.t = rowMajor3(right.R.data()).transpose() * t_rect;
}

StereoRig StereoRig::raw(const CameraCalibration& left, const CameraCalibration& right, const RigExtrinsics* given)
{
  left.validateRaw("left camera");
  right.validateRaw("right camera");
  StereoRig rig;
  rig.raw_ = true;
  rig.cams_ = {left, right};
  RigExtrinsics e;
  if (given)
  {
    e = *given;
  }
  else
  {
    // The stereo calibration: rectified frames differ by the baseline, p_rr = p_rl + t_rect, with
    // p_rl = R_left p_left and p_rr = R_right p_right, t_rect = P_right's K'^-1 (P[0][3], P[1][3], P[2][3]).
    const auto& P = right.P;
    const Eigen::Vector3d t_rect((P[3] - P[2] * P[11]) / P[0], (P[7] - P[6] * P[11]) / P[5], P[11]);
    e.R = rowMajor3(right.R.data()).transpose() * rowMajor3(left.R.data());
    e.t = rowMajor3(right.R.data()).transpose() * t_rect;
  }
  rig.finishRaw(e);
  return rig;
}

void StereoRig::finishRaw(const RigExtrinsics& e)
{
  extrinsics_ = e;
  const Eigen::Matrix3d Rs[2] = {Eigen::Matrix3d::Identity(), e.R};
  const Eigen::Vector3d ts[2] = {Eigen::Vector3d::Zero(), e.t};
  for (int i = 0; i < 2; ++i)
  {
    const CameraCalibration& c = cams_[i];
    intrinsics_[i] = {c.K[0], c.K[4], c.K[2], c.K[5]};
    for (int r = 0; r < 3; ++r)
    {
      for (int k = 0; k < 3; ++k)
      {
        term_[i][4 * r + k] = Rs[i](r, k);
      }
      term_[i][4 * r + 3] = ts[i](r);
    }
    term_scale_[i] = {1.0, 1.0};
    centres_[i] = -Rs[i].transpose() * ts[i];
    distortion_[i] = Distortion::fromCalibration(c, i == 0 ? "left camera" : "right camera");
    const Distortion& d = distortion_[i];
    PointDistortion& pd = point_distortion_[i];
    pd.model = d.model == Distortion::Model::kEquidistant ? 1 : 0;
    const auto f = [](double v) { return static_cast<float>(v); };
    if (pd.model == 1)
    {
      pd.k1 = f(d.k[0]);
      pd.k2 = f(d.k[1]);
      pd.k3 = f(d.k[2]);
      pd.k4 = f(d.k[3]);
    }
    else
    {
      pd.k1 = f(d.k[0]);
      pd.k2 = f(d.k[1]);
      pd.p1 = f(d.k[2]);
      pd.p2 = f(d.k[3]);
      pd.k3 = f(d.k[4]);
      pd.k4 = f(d.k[5]);
      pd.k5 = f(d.k[6]);
      pd.k6 = f(d.k[7]);
      pd.rational = d.k[5] != 0.0 || d.k[6] != 0.0 || d.k[7] != 0.0;
    }
    pd.fx = f(c.K[0]);
    pd.skew = f(c.K[1]);
    pd.fy = f(c.K[4]);
    pd.cu = f(c.K[2] + 0.5);
    pd.cv = f(c.K[5] + 0.5);
  }
  baseline_ = centres_[1].norm();
  if (!(baseline_ > 1e-6) || !std::isfinite(baseline_))
  {
    throw ConfigError(
        "right camera: the baseline (distance between the optical centres) is zero: the extrinsics "
        "give no stereo pair");
  }
  if (!(centres_[1].x() > 0.0))
  {
    std::ostringstream os;
    os << "right camera: the extrinsics put the right camera's optical centre at x = " << centres_[1].x()
       << " m in the left camera's frame; it must be to the right (x > 0): are the cameras swapped, or is the "
       << "transform inverted (p_right = R p_left + t)?";
    throw ConfigError(os.str());
  }
}

namespace
{
Pose turned(const Eigen::Matrix3d& R, const Pose& p)
{
  Pose out;
  out.t = R * p.t;
  out.q = Eigen::Quaterniond(R * p.q.normalized().toRotationMatrix()).normalized();
  return out;
}
}  // namespace

Pose StereoRig::toCameraFrame(const Pose& p) const { return raw_ ? p : turned(rect_.transpose(), p); }

Pose StereoRig::fromCameraFrame(const Pose& p) const { return raw_ ? p : turned(rect_, p); }

Eigen::Vector2d StereoRig::project(int i, const Eigen::Vector3d& p, double* depth) const
{
  const auto& M = term_[i];  // P for rectified input, [R_i | t_i] for raw
  const double x = M[0] * p.x() + M[1] * p.y() + M[2] * p.z() + M[3];
  const double y = M[4] * p.x() + M[5] * p.y() + M[6] * p.z() + M[7];
  const double w = M[8] * p.x() + M[9] * p.y() + M[10] * p.z() + M[11];
  if (depth)
  {
    *depth = w;
  }
  const Eigen::Vector2d uv(x / w, y / w);
  return raw_ ? pixelFromNormalized(i, uv) : uv;
}

Eigen::Vector2d StereoRig::pixelFromNormalized(int i, const Eigen::Vector2d& ideal) const
{
  const Eigen::Vector2d d = distortion_[i].apply(ideal);
  const auto& K = cams_[i].K;
  return Eigen::Vector2d(K[0] * d.x() + K[1] * d.y() + K[2], K[4] * d.y() + K[5]);
}

bool StereoRig::normalizedFromPixel(int i, const Eigen::Vector2d& uv, Eigen::Vector2d* ideal) const
{
  const auto& K = cams_[i].K;
  const double yd = (uv.y() - K[5]) / K[4];
  return distortion_[i].undistort(Eigen::Vector2d((uv.x() - K[2] - K[1] * yd) / K[0], yd), ideal);
}

bool StereoRig::sphereTerm(int i, const Eigen::Vector3d& p, double radius, Eigen::Vector2d* uv, double* rx,
                           double* ry) const
{
  // The term matrix is P for rectified input: this is exactly the projection of project(), kept in this
  // scalar order because the device kernels repeat it operation by operation.
  const auto& M = term_[i];
  const double x = M[0] * p.x() + M[1] * p.y() + M[2] * p.z() + M[3];
  const double y = M[4] * p.x() + M[5] * p.y() + M[6] * p.z() + M[7];
  const double depth = M[8] * p.x() + M[9] * p.y() + M[10] * p.z() + M[11];
  const Eigen::Vector2d c(x / depth, y / depth);
  const double dx = p.x() - centres_[i].x(), dy = p.y() - centres_[i].y(), dz = p.z() - centres_[i].z();
  const double d2 = dx * dx + dy * dy + dz * dz;  // scalar order, mirrored by the device kernels
  const double r2 = radius * radius;
  if (!(depth > radius) || !(d2 > r2))
  {
    return false;
  }
  const double k = radius / std::sqrt(d2 - r2);
  *uv = c;
  *rx = term_scale_[i][0] * k;
  *ry = term_scale_[i][1] * k;
  return true;
}

bool StereoRig::silhouetteCentre(int i, const Eigen::Vector3d& p, double radius, Eigen::Vector2d* uv) const
{
  // The camera frame: raw input's term matrix is [R_i | t_i]; rectified cameras share the search frame's axes.
  Eigen::Vector3d c = p - centres_[i];
  if (raw_)
  {
    const auto& M = term_[i];
    c = Eigen::Vector3d(M[0] * p.x() + M[1] * p.y() + M[2] * p.z() + M[3],
                        M[4] * p.x() + M[5] * p.y() + M[6] * p.z() + M[7],
                        M[8] * p.x() + M[9] * p.y() + M[10] * p.z() + M[11]);
  }
  const double den = c.z() * c.z() - radius * radius;
  if (!(c.z() > radius) || !(den > 0.0) || !c.allFinite())
  {
    return false;
  }
  if (!raw_)
  {
    const Eigen::Vector2d m = c.head<2>() * (c.z() / den);
    *uv = Eigen::Vector2d(fx(i) * m.x() + cx(i), fy(i) * m.y() + cy(i));
    return uv->allFinite();
  }
  // Through a lens the image is no longer an ellipse and its pixel centroid is not the lens image of the
  // conic's centre (the lens curves it and stretches one side more than the other): the centroid of the
  // polygon that the silhouette's tangent rays make in pixels.
  constexpr int kSides = 16;
  const double d = c.norm(), sin_a = radius / d, cos_a = std::sqrt(1.0 - sin_a * sin_a);
  const Eigen::Vector3d axis = c / d;
  const Eigen::Vector3d e1 = axis.cross(std::abs(axis.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY())
                                 .normalized(),
                        e2 = axis.cross(e1);
  Eigen::Vector2d poly[kSides];
  for (int k = 0; k < kSides; ++k)
  {
    const double phi = 2.0 * M_PI * k / kSides;
    const Eigen::Vector3d ray = cos_a * axis + sin_a * (std::cos(phi) * e1 + std::sin(phi) * e2);
    if (!(ray.z() > 1e-6))
    {
      return false;
    }
    poly[k] = pixelFromNormalized(i, ray.head<2>() / ray.z());
  }
  double area = 0.0;
  Eigen::Vector2d moment = Eigen::Vector2d::Zero();
  for (int k = 0; k < kSides; ++k)
  {
    const Eigen::Vector2d& a = poly[k];
    const Eigen::Vector2d& b = poly[(k + 1) % kSides];
    const double cross = a.x() * b.y() - b.x() * a.y();
    area += cross;
    moment += cross * (a + b);
  }
  if (!(std::abs(area) > 1e-12))
  {
    return false;
  }
  *uv = moment / (3.0 * area);
  return uv->allFinite();
}

bool StereoRig::projectSphere(int i, const Eigen::Vector3d& p, double radius, Eigen::Vector2d* uv, double* rx,
                              double* ry) const
{
  Eigen::Vector2d c;
  double kx = 0.0, ky = 0.0;
  if (!sphereTerm(i, p, radius, &c, &kx, &ky))
  {
    return false;
  }
  if (!raw_)
  {
    *uv = c;
    *rx = kx;
    *ry = ky;
    return true;
  }
  const auto pixel = [&](const Eigen::Vector2d& n) { return pixelFromNormalized(i, n); };
  *uv = pixel(c);
  *rx = (pixel(c + Eigen::Vector2d(kx, 0.0)) - pixel(c - Eigen::Vector2d(kx, 0.0))).norm() / 2.0;
  *ry = (pixel(c + Eigen::Vector2d(0.0, ky)) - pixel(c - Eigen::Vector2d(0.0, ky))).norm() / 2.0;
  return std::isfinite(*rx) && std::isfinite(*ry);
}

Eigen::Vector3d StereoRig::triangulate(const Eigen::Vector2d& uvl, const Eigen::Vector2d& uvr) const
{
  Eigen::Matrix4d A;
  Eigen::Vector2d uv[2] = {uvl, uvr};
  for (int i = 0; i < 2 && raw_; ++i)
  {
    // Raw pixels to ideal normalized coordinates, then the DLT with [R_i | t_i].
    if (!normalizedFromPixel(i, uv[i], &uv[i]))
    {
      return Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
    }
  }
  for (int i = 0; i < 2; ++i)
  {
    const auto& P = term_[i];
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
