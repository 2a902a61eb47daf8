#include "stereo_ga_pose/render/stereo_renderer.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "stereo_ga_pose/core/errors.h"

namespace stereo_ga_pose
{
namespace
{
double hash2(int x, int y)
{
  std::uint32_t h = static_cast<std::uint32_t>(x) * 374761393u + static_cast<std::uint32_t>(y) * 668265263u;
  h = (h ^ (h >> 13)) * 1274126177u;
  return static_cast<double>(h ^ (h >> 16)) / 4294967295.0;
}

// Smooth value noise in [0, 1].
double valueNoise(double x, double y)
{
  const int xi = static_cast<int>(std::floor(x)), yi = static_cast<int>(std::floor(y));
  const double fx = x - xi, fy = y - yi;
  const double sx = fx * fx * (3 - 2 * fx), sy = fy * fy * (3 - 2 * fy);
  const double a = hash2(xi, yi), b = hash2(xi + 1, yi), c = hash2(xi, yi + 1), d = hash2(xi + 1, yi + 1);
  return (a * (1 - sx) + b * sx) * (1 - sy) + (c * (1 - sx) + d * sx) * sy;
}
}  // namespace

RenderOptions RenderOptions::verged() { return verged(RenderOptions()); }

RenderOptions RenderOptions::verged(const RenderOptions& scene)
{
  RenderOptions o;
  o.distractors = scene.distractors;
  o.occluders = scene.occluders;
  o.noise_sigma = scene.noise_sigma;
  o.light_level = scene.light_level;
  o.channel_gain = scene.channel_gain;
  o.hidden_balls = scene.hidden_balls;
  o.poles = scene.poles;
  o.motion_blur_px = scene.motion_blur_px;
  o.specular = scene.specular;
  o.jpeg_quality = scene.jpeg_quality;
  o.calibrated_rig = true;
  o.cameras[0] = {612.0, 598.0, 331.5, 232.0, {-0.28, 0.09, 0.0008, -0.0005, -0.012}, 1.2, 0.0, 0.4};
  o.cameras[1] = {604.0, 611.0, 309.0, 247.5, {-0.27, 0.085, -0.0006, 0.0004, -0.011}, -0.8, 0.0, 0.0};
  return o;
}

namespace
{
Eigen::Matrix3d cameraRotation(const RenderCamera& c)
{
  // Rig to camera: the camera turned by yaw (about y), pitch (x) and roll (z), in that order.
  const double d = M_PI / 180.0;
  const Eigen::Matrix3d turn = (Eigen::AngleAxisd(c.yaw_deg * d, Eigen::Vector3d::UnitY()) *
                                Eigen::AngleAxisd(c.pitch_deg * d, Eigen::Vector3d::UnitX()) *
                                Eigen::AngleAxisd(c.roll_deg * d, Eigen::Vector3d::UnitZ()))
                                   .toRotationMatrix();
  return turn.transpose();
}
}  // namespace

ObjectModel sceneModel(const std::vector<ObjectModel>& models, const std::vector<Pose>& poses)
{
  if (models.empty() || models.size() != poses.size())
  {
    throw ConfigError("sceneModel: one pose per model, and at least one model");
  }
  ObjectModel scene = models[0];
  scene.frame_id = "scene";
  scene.spheres.clear();
  scene.colors.clear();
  for (std::size_t m = 0; m < models.size(); ++m)
  {
    for (const Sphere& s : models[m].spheres)
    {
      Sphere placed = s;
      placed.center = poses[m].apply(s.center);
      placed.color = addColorClass(&scene.colors, models[m].colors[s.color]);
      scene.spheres.push_back(placed);
    }
  }
  return scene;
}

void StereoRenderer::setModel(const ObjectModel& model)
{
  model_ = model;
  sphere_hue_.clear();
  for (const auto& s : model_.spheres)
  {
    sphere_hue_.push_back(model_.colors[s.color].hueCentreDeg());
  }
}

StereoRenderer::StereoRenderer(const ObjectModel& model, const RenderOptions& o) : opt_(o)
{
  setModel(model);
  if (o.calibrated_rig)
  {
    // Extrinsics in OpenCV's convention, p_right = R p_left + T, from each camera's turn and place in the rig.
    const Eigen::Matrix3d R0 = cameraRotation(o.cameras[0]), R1 = cameraRotation(o.cameras[1]);
    const Eigen::Vector3d C1(o.baseline_m, 0.0, 0.0);
    RigExtrinsics truth;
    truth.R = R1 * R0.transpose();
    truth.t = -R1 * C1;
    cv::Mat K[2], D[2];
    for (int i = 0; i < 2; ++i)
    {
      const RenderCamera& c = o.cameras[i];
      CameraCalibration& cal = i == 0 ? left_ : right_;
      cal.camera_name = i == 0 ? "left" : "right";
      cal.width = o.width;
      cal.height = o.height;
      cal.K = {c.fx, 0, c.cx, 0, c.fy, c.cy, 0, 0, 1};
      cal.distortion_model = "plumb_bob";
      cal.D.assign(c.D.begin(), c.D.end());
      K[i] = (cv::Mat_<double>(3, 3) << c.fx, 0, c.cx, 0, c.fy, c.cy, 0, 0, 1);
      D[i] = cv::Mat(cal.D, true).reshape(1, 1);
    }
    cv::Mat Rcv, Tcv, R1r, R2r, P1, P2, Q;
    cv::eigen2cv(truth.R, Rcv);
    cv::eigen2cv(truth.t, Tcv);
    const cv::Size size(o.width, o.height);
    cv::stereoRectify(K[0], D[0], K[1], D[1], size, Rcv, Tcv, R1r, R2r, P1, P2, Q, cv::CALIB_ZERO_DISPARITY, 0.0, size);
    const cv::Mat Rr[2] = {R1r, R2r}, Pr[2] = {P1, P2};
    for (int i = 0; i < 2; ++i)
    {
      CameraCalibration& cal = i == 0 ? left_ : right_;
      for (int k = 0; k < 9; ++k)
      {
        cal.R[k] = Rr[i].at<double>(k / 3, k % 3);
      }
      for (int k = 0; k < 12; ++k)
      {
        cal.P[k] = Pr[i].at<double>(k / 4, k % 4);
      }
      cal.has_P = true;
      cv::initUndistortRectifyMap(K[i], D[i], Rr[i], Pr[i], size, CV_32FC1, map_x_[i], map_y_[i]);
    }
    rig_ = StereoRig::raw(left_, right_, &truth);
    // One ray per supersample, through the lens: undistort each sample's pixel, turn it into the left frame.
    const int ss = std::max(1, o.supersample);
    for (int i = 0; i < 2; ++i)
    {
      const Eigen::Matrix3d to_left =
          i == 0 ? Eigen::Matrix3d(Eigen::Matrix3d::Identity()) : Eigen::Matrix3d(truth.R.transpose());
      const auto& Kc = i == 0 ? left_.K : right_.K;
      rays_[i].assign(static_cast<std::size_t>(o.width) * o.height * ss * ss, Eigen::Vector3f::Zero());
      cv::parallel_for_(cv::Range(0, o.height),
                        [&](const cv::Range& rows)
                        {
                          for (int y = rows.start; y < rows.end; ++y)
                          {
                            for (int x = 0; x < o.width; ++x)
                            {
                              for (int k = 0; k < ss * ss; ++k)
                              {
                                const double u = x - 0.5 + (k % ss + 0.5) / ss, v = y - 0.5 + (k / ss + 0.5) / ss;
                                Eigen::Vector2d n;
                                if (!rig_.normalizedFromPixel(i, Eigen::Vector2d(u, v), &n))
                                {
                                  n = Eigen::Vector2d((u - Kc[2]) / Kc[0], (v - Kc[5]) / Kc[4]);
                                }
                                Eigen::Vector3d d = to_left * Eigen::Vector3d(n.x(), n.y(), 1.0);
                                d /= d.z();
                                rays_[i][(static_cast<std::size_t>(y) * o.width + x) * ss * ss + k] = d.cast<float>();
                              }
                            }
                          }
                        });
    }
    return;
  }
  const double cx = (o.width - 1) / 2.0, cy = (o.height - 1) / 2.0;
  for (CameraCalibration* c : {&left_, &right_})
  {
    c->width = o.width;
    c->height = o.height;
    c->K = {o.focal_px, 0, cx, 0, o.focal_px, cy, 0, 0, 1};
    c->D = {0, 0, 0, 0, 0};
    c->R = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    c->P = {o.focal_px, 0, cx, 0, 0, o.focal_px, cy, 0, 0, 0, 1, 0};
    c->has_P = true;
  }
  left_.camera_name = "left";
  right_.camera_name = "right";
  right_.P[3] = -o.focal_px * o.baseline_m;
  rig_ = StereoRig(left_, right_);
}

void StereoRenderer::rectify(const cv::Mat& raw_left, const cv::Mat& raw_right, cv::Mat* left, cv::Mat* right) const
{
  if (!opt_.calibrated_rig)
  {
    *left = raw_left.clone();
    *right = raw_right.clone();
    return;
  }
  cv::remap(raw_left, *left, map_x_[0], map_y_[0], cv::INTER_LINEAR);
  cv::remap(raw_right, *right, map_x_[1], map_y_[1], cv::INTER_LINEAR);
}

Eigen::Vector3d StereoRenderer::ray(int cam, int x, int y, int sx, int sy) const
{
  const int ss = std::max(1, opt_.supersample);
  if (opt_.calibrated_rig)
  {
    return rays_[cam][(static_cast<std::size_t>(y) * opt_.width + x) * ss * ss + sy * ss + sx].cast<double>();
  }
  const double u = x - 0.5 + (sx + 0.5) / ss, v = y - 0.5 + (sy + 0.5) / ss;
  return Eigen::Vector3d((u - left_.cx()) / left_.fx(), (v - left_.cy()) / left_.fy(), 1.0);
}

cv::Vec3b StereoRenderer::shade(int cam, const Eigen::Vector3d& d, const Pose& pose, const Eigen::Matrix3d& R,
                                const SceneExtras& extras) const
{
  // d: the ray in the left frame with d.z == 1, from the camera's optical centre C.
  const Eigen::Vector3d C = rig_.centre(cam);
  double best_t = opt_.background_depth_m;
  int hit_sphere = -1;
  for (std::size_t i = 0; i < model_.spheres.size(); ++i)
  {
    const Eigen::Vector3d S = R * model_.spheres[i].center + pose.t;
    const Eigen::Vector3d oc = C - S;
    const double a = d.squaredNorm(), b = 2 * d.dot(oc), c = oc.squaredNorm() - std::pow(model_.spheres[i].radius, 2);
    const double disc = b * b - 4 * a * c;
    if (disc < 0)
    {
      continue;
    }
    const double t = (-b - std::sqrt(disc)) / (2 * a);
    if (t > 0 && t < best_t)
    {
      best_t = t;
      hit_sphere = static_cast<int>(i);
    }
  }
  for (const auto& bd : extras.occluders)
  {
    const double t = bd.z - C.z();  // d.z == 1
    const double x = C.x() + t * d.x(), y = C.y() + t * d.y();
    if (t < best_t && x >= bd.x0 && x <= bd.x1 && y >= bd.y0 && y <= bd.y1)
    {
      const double g = 0.35 + 0.1 * valueNoise(x * 60, y * 60);
      return bgrFromHsv(30.0, 0.05, g * opt_.light_level);
    }
  }
  const Eigen::Vector3d L = Eigen::Vector3d(-0.4, -0.6, -1.0).normalized();  // towards the light
  if (hit_sphere >= 0)
  {
    const Eigen::Vector3d S = R * model_.spheres[hit_sphere].center + pose.t;
    const Eigen::Vector3d n = (C + best_t * d - S).normalized();
    // opt_.shading < 1 blends the Lambertian term towards a flat 0.5 (0: each ball one colour, no shading).
    const double diffuse = opt_.shading * std::max(0.0, n.dot(L)) + (1.0 - opt_.shading) * 0.5;
    const double value = std::min(1.0, (0.5 + 0.5 * diffuse) * opt_.light_level);
    const cv::Vec3b body = bgrFromHsv(sphere_hue_[hit_sphere], 0.8, value);
    if (opt_.specular <= 0.0)
    {
      return body;
    }
    // A glossy ball: the highlight's share of white, where the normal meets the half-way vector.
    const Eigen::Vector3d h = (L - d.normalized()).normalized();
    const double s = std::min(1.0, opt_.specular * std::pow(std::max(0.0, n.dot(h)), 40.0));
    const double white = 255.0 * std::min(1.0, opt_.light_level);
    return cv::Vec3b(cv::saturate_cast<std::uint8_t>(body[0] * (1 - s) + white * s),
                     cv::saturate_cast<std::uint8_t>(body[1] * (1 - s) + white * s),
                     cv::saturate_cast<std::uint8_t>(body[2] * (1 - s) + white * s));
  }
  const Eigen::Vector3d P = C + (opt_.background_depth_m - C.z()) * d;
  for (const auto& ds : extras.distractors)
  {
    if ((P - ds.center).head<2>().norm() <= ds.radius)
    {
      return bgrFromHsv(ds.hue_deg, 0.8, 0.8 * opt_.light_level);
    }
  }
  const double g = 0.25 + 0.35 * valueNoise(P.x() * 8, P.y() * 8) + 0.2 * valueNoise(P.x() * 40, P.y() * 40);
  const double hue = 360.0 * valueNoise(P.x() * 2 + 17, P.y() * 2 + 5);
  return bgrFromHsv(hue, opt_.background_saturation, std::min(1.0, g * opt_.light_level));
}

void StereoRenderer::render(const Pose& pose, const SceneExtras& extras, std::uint64_t noise_seed, cv::Mat* left,
                            cv::Mat* right) const
{
  const Eigen::Matrix3d R = pose.q.normalized().toRotationMatrix();
  const int ss = std::max(1, opt_.supersample);
  cv::RNG noise(noise_seed);
  for (int cam = 0; cam < 2; ++cam)
  {
    cv::Mat img(opt_.height, opt_.width, CV_8UC3);
    for (int y = 0; y < opt_.height; ++y)
    {
      for (int x = 0; x < opt_.width; ++x)
      {
        cv::Vec3i acc(0, 0, 0);
        for (int sy = 0; sy < ss; ++sy)
        {
          for (int sx = 0; sx < ss; ++sx)
          {
            const cv::Vec3b c = shade(cam, ray(cam, x, y, sx, sy), pose, R, extras);
            acc += cv::Vec3i(c[0], c[1], c[2]);
          }
        }
        const int n = ss * ss;
        img.at<cv::Vec3b>(y, x) =
            cv::Vec3b(static_cast<std::uint8_t>((acc[0] + n / 2) / n), static_cast<std::uint8_t>((acc[1] + n / 2) / n),
                      static_cast<std::uint8_t>((acc[2] + n / 2) / n));
      }
    }
    if (opt_.motion_blur_px >= 2.0)
    {
      cv::blur(img, img, cv::Size(static_cast<int>(std::lround(opt_.motion_blur_px)), 1));
    }
    if (opt_.channel_gain != std::array<double, 3>{1.0, 1.0, 1.0})
    {
      // BGR order: blue, green, red gains.
      img.forEach<cv::Vec3b>(
          [&](cv::Vec3b& px, const int*)
          {
            for (int c = 0; c < 3; ++c)
            {
              px[c] = cv::saturate_cast<std::uint8_t>(std::lround(px[c] * opt_.channel_gain[2 - c]));
            }
          });
    }
    if (opt_.noise_sigma > 0)
    {
      cv::Mat n(img.size(), CV_16SC3);
      noise.fill(n, cv::RNG::NORMAL, 0, opt_.noise_sigma);
      cv::Mat sum;
      img.convertTo(sum, CV_16SC3);
      sum += n;
      sum.convertTo(img, CV_8UC3);
    }
    if (opt_.jpeg_quality > 0)
    {
      std::vector<std::uint8_t> jpeg;
      cv::imencode(".jpg", img, jpeg, {cv::IMWRITE_JPEG_QUALITY, std::min(100, opt_.jpeg_quality)});
      img = cv::imdecode(jpeg, cv::IMREAD_COLOR);
    }
    *(cam == 0 ? left : right) = img;
  }
}

SceneExtras StereoRenderer::randomExtras(const Pose& pose, std::mt19937_64& rng) const
{
  SceneExtras ex;
  std::uniform_real_distribution<double> U(0.0, 1.0);
  const double zb = opt_.background_depth_m;
  const double hx = zb * opt_.width / (2 * opt_.focal_px), hy = zb * opt_.height / (2 * opt_.focal_px);
  for (int i = 0; i < opt_.distractors; ++i)
  {
    const auto& s = model_.spheres[i % model_.spheres.size()];
    ex.distractors.push_back({Eigen::Vector3d((2 * U(rng) - 1) * hx, (2 * U(rng) - 1) * hy, zb), 0.03 + 0.03 * U(rng),
                              sphere_hue_[&s - &model_.spheres[0]]});
  }
  for (int i = 0; i < opt_.occluders; ++i)
  {
    // A board in front of the object that hides part of one sphere.
    const auto& s = model_.spheres[static_cast<std::size_t>(U(rng) * model_.spheres.size()) % model_.spheres.size()];
    const Eigen::Vector3d c = pose.apply(s.center);
    const double z = 0.6 * c.z();
    const double cx = c.x() * z / c.z() + (U(rng) > 0.5 ? 1 : -1) * s.radius * z / c.z() * 1.2;
    const double cy = c.y() * z / c.z();
    const double half = 0.02 * z;
    ex.occluders.push_back({z, cx - half, cx + half, cy - half, cy + half});
  }
  const std::size_t n = model_.spheres.size();
  for (int i = 0; i < opt_.hidden_balls && n > 0; ++i)
  {
    // A box just in front of one ball, wide enough to hide it from both optical centres.
    const auto& s = model_.spheres[static_cast<std::size_t>(U(rng) * n) % n];
    const Eigen::Vector3d c = pose.apply(s.center);
    const double z = c.z() - 2.5 * s.radius, k = z / c.z();
    const double xl = c.x() * k, xr = opt_.baseline_m + (c.x() - opt_.baseline_m) * k;
    ex.occluders.push_back({z, std::min(xl, xr) - 1.4 * s.radius, std::max(xl, xr) + 1.4 * s.radius,
                            c.y() * k - 1.4 * s.radius, c.y() * k + 1.4 * s.radius});
  }
  for (int i = 0; i < opt_.poles && n > 1; ++i)
  {
    // A thin pole (one ball radius wide) across the two balls closest to each other in x (a vertical pole) or in
    // y (a horizontal one), midway between them, just in front of the nearer.
    double best = 1e9;
    std::size_t a = 0, b = 1;
    int axis = 0;
    for (std::size_t p = 0; p < n; ++p)
    {
      for (std::size_t q = p + 1; q < n; ++q)
      {
        const Eigen::Vector3d cp = pose.apply(model_.spheres[p].center), cq = pose.apply(model_.spheres[q].center);
        for (int ax = 0; ax < 2; ++ax)
        {
          const double d = std::abs(cp[ax] / cp.z() - cq[ax] / cq.z());
          if (d < best)
          {
            best = d;
            a = p;
            b = q;
            axis = ax;
          }
        }
      }
    }
    const Eigen::Vector3d ca = pose.apply(model_.spheres[a].center), cb = pose.apply(model_.spheres[b].center);
    const double r = model_.spheres[a].radius;
    const double z = std::min(ca.z(), cb.z()) - 3.0 * r;
    const double mid = 0.5 * (ca[axis] / ca.z() + cb[axis] / cb.z()) * z;
    const double half = 0.5 * r * z / std::min(ca.z(), cb.z());
    if (axis == 0)
    {
      ex.occluders.push_back({z, mid - half, mid + half, -10.0, 10.0});
    }
    else
    {
      ex.occluders.push_back({z, -10.0, 10.0, mid - half, mid + half});
    }
  }
  return ex;
}

bool StereoRenderer::inView(const Pose& pose, double margin) const { return inView(model_, pose, margin); }

bool StereoRenderer::inView(const ObjectModel& model, const Pose& pose, double margin) const
{
  for (const auto& s : model.spheres)
  {
    for (int cam = 0; cam < 2; ++cam)
    {
      Eigen::Vector2d uv;
      double rx, ry;
      if (!rig_.projectSphere(cam, pose.apply(s.center), s.radius, &uv, &rx, &ry))
      {
        return false;
      }
      if (uv.x() - margin * rx < 0 || uv.y() - margin * ry < 0 || uv.x() + margin * rx > opt_.width - 1 ||
          uv.y() + margin * ry > opt_.height - 1)
      {
        return false;
      }
    }
  }
  return true;
}

Pose StereoRenderer::randomPose(std::mt19937_64& rng, double z_min, double z_max, double max_angle_deg,
                                double margin) const
{
  return randomPose(model_, rng, z_min, z_max, max_angle_deg, margin);
}

std::vector<Pose> StereoRenderer::randomApartPoses(const std::vector<ObjectModel>& models, std::mt19937_64& rng,
                                                   double z_min, double z_max, double max_angle_deg,
                                                   double margin) const
{
  // Each marker's box in each image: its balls' discs grown by `margin` radii.
  const auto boxes = [&](const ObjectModel& m, const Pose& p, std::array<cv::Rect2d, 2>* out)
  {
    for (int cam = 0; cam < 2; ++cam)
    {
      double u0 = 1e300, u1 = -1e300, v0 = 1e300, v1 = -1e300;
      for (const Sphere& s : m.spheres)
      {
        Eigen::Vector2d uv;
        double rx = 0.0, ry = 0.0;
        rig_.projectSphere(cam, p.apply(s.center), s.radius, &uv, &rx, &ry);
        u0 = std::min(u0, uv.x() - margin * rx);
        u1 = std::max(u1, uv.x() + margin * rx);
        v0 = std::min(v0, uv.y() - margin * ry);
        v1 = std::max(v1, uv.y() + margin * ry);
      }
      (*out)[cam] = cv::Rect2d(u0, v0, u1 - u0, v1 - v0);
    }
  };
  std::vector<Pose> poses;
  for (int attempt = 0; attempt < 1000; ++attempt)
  {
    poses.clear();
    std::vector<std::array<cv::Rect2d, 2>> placed;
    bool apart = true;
    for (const ObjectModel& m : models)
    {
      poses.push_back(randomPose(m, rng, z_min, z_max, max_angle_deg, margin));
      std::array<cv::Rect2d, 2> b;
      boxes(m, poses.back(), &b);
      for (const auto& other : placed)
      {
        apart = apart && (b[0] & other[0]).area() <= 0.0 && (b[1] & other[1]).area() <= 0.0;
      }
      placed.push_back(b);
    }
    if (apart)
    {
      return poses;
    }
  }
  throw ConfigError("randomApartPoses: no " + std::to_string(models.size()) +
                    " poses apart in both images in 1000 draws (a smaller depth range or fewer markers)");
}

Pose StereoRenderer::randomPose(const ObjectModel& model, std::mt19937_64& rng, double z_min, double z_max,
                                double max_angle_deg, double margin) const
{
  std::uniform_real_distribution<double> U(0.0, 1.0);
  std::normal_distribution<double> N(0.0, 1.0);
  for (int attempt = 0; attempt < 10000; ++attempt)
  {
    Pose p;
    const double z = z_min + (z_max - z_min) * U(rng);
    const double ax = (2 * U(rng) - 1) * left_.cx() / left_.fx(), ay = (2 * U(rng) - 1) * left_.cy() / left_.fy();
    p.t = Eigen::Vector3d(ax * z, ay * z, z);
    const Eigen::Vector3d axis = Eigen::Vector3d(N(rng), N(rng), N(rng)).normalized();
    const double angle = max_angle_deg * M_PI / 180.0 * U(rng);
    p.q = Eigen::Quaterniond(Eigen::AngleAxisd(angle, axis));
    if (inView(model, p, margin))
    {
      return p;
    }
  }
  Pose p;
  p.t = Eigen::Vector3d(0, 0, 0.5 * (z_min + z_max));
  return p;
}

std::vector<Pose> StereoRenderer::movingSequence(int count, double fps, std::uint64_t seed) const
{
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  const double ph[6] = {U(rng) * 6.28, U(rng) * 6.28, U(rng) * 6.28, U(rng) * 6.28, U(rng) * 6.28, U(rng) * 6.28};
  std::vector<Pose> out;
  for (int k = 0; k < count; ++k)
  {
    const double t = k / fps;
    Pose p;
    // About 0.15 m/s and 40 deg/s peak: a hand-held marker moving briskly.
    p.t = Eigen::Vector3d(0.06 * std::sin(1.1 * t + ph[0]), 0.04 * std::sin(1.3 * t + ph[1]),
                          0.75 + 0.12 * std::sin(0.9 * t + ph[2]));
    const Eigen::Vector3d rv(0.35 * std::sin(0.8 * t + ph[3]), 0.35 * std::sin(1.0 * t + ph[4]),
                             0.5 * std::sin(0.7 * t + ph[5]));
    p.q = Eigen::Quaterniond(Eigen::AngleAxisd(rv.norm(), rv.normalized()));
    out.push_back(p);
  }
  return out;
}

}  // namespace stereo_ga_pose
