// The ROS 1 shell around the core's PoseEstimator: synchronizes the four stereo topics, converts messages,
// forwards them to the estimator and publishes pose, covariance, tf, estimate, markers, debug image and
// diagnostics. No method lives here.
#include <cv_bridge/cv_bridge.h>
#include <diagnostic_updater/diagnostic_updater.h>
#include <dynamic_reconfigure/server.h>
#include <geometry_msgs/PoseStamped.h>
#include <geometry_msgs/PoseWithCovarianceStamped.h>
#include <geometry_msgs/TransformStamped.h>
#include <image_transport/image_transport.h>
#include <image_transport/subscriber_filter.h>
#include <message_filters/subscriber.h>
#include <message_filters/sync_policies/approximate_time.h>
#include <message_filters/sync_policies/exact_time.h>
#include <message_filters/synchronizer.h>
#include <nodelet/nodelet.h>
#include <ros/package.h>
#include <ros/ros.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/image_encodings.h>
#include <tf2_ros/transform_broadcaster.h>
#include <visualization_msgs/MarkerArray.h>

#include <algorithm>
#include <deque>
#include <mutex>
#include <opencv2/imgproc.hpp>
#include <pluginlib/class_list_macros.hpp>

#include "stereo_ga_pose/Estimate.h"
#include "stereo_ga_pose/StereoGaPoseConfig.h"
#include "stereo_ga_pose/core/errors.h"
#include "stereo_ga_pose/core/pose_estimator.h"
#include "stereo_ga_pose/render/stereo_renderer.h"
#include "stereo_ga_pose/ros/conversions.h"

namespace stereo_ga_pose
{
using sensor_msgs::CameraInfo;
using sensor_msgs::CameraInfoConstPtr;
using sensor_msgs::Image;
using sensor_msgs::ImageConstPtr;
using Config = stereo_ga_pose::StereoGaPoseConfig;

class StereoGaPoseNodelet : public nodelet::Nodelet
{
 public:
  ~StereoGaPoseNodelet() override
  {
    // Subscriptions first: no callback may run while the rest is torn down.
    exact_sync_.reset();
    approx_sync_.reset();
  }

 private:
  using ExactPolicy = message_filters::sync_policies::ExactTime<Image, CameraInfo, Image, CameraInfo>;
  using ApproxPolicy = message_filters::sync_policies::ApproximateTime<Image, CameraInfo, Image, CameraInfo>;

  void onInit() override;
  void configure(Config& config, uint32_t level);
  void frameCallback(const ImageConstPtr& l, const CameraInfoConstPtr& li, const ImageConstPtr& r,
                     const CameraInfoConstPtr& ri);
  void updateRig(const CameraInfo& li, const CameraInfo& ri);
  void publish(const PoseEstimate& e, const std_msgs::Header& header, const cv::Mat& left, PixelOrder order);
  void publishDebug(const PoseEstimate* e, const std_msgs::Header& header, const cv::Mat& left, PixelOrder order);
  void reportError(const std::string& what, const std_msgs::Header& header);
  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& stat);

  std::mutex mutex_;  // frame callback, reconfigure and diagnostics
  ros::NodeHandle nh_, pnh_;
  std::unique_ptr<image_transport::ImageTransport> it_;
  image_transport::SubscriberFilter left_image_, right_image_;
  message_filters::Subscriber<CameraInfo> left_info_, right_info_;
  std::shared_ptr<message_filters::Synchronizer<ExactPolicy>> exact_sync_;
  std::shared_ptr<message_filters::Synchronizer<ApproxPolicy>> approx_sync_;
  ros::Publisher pose_pub_, pose_cov_pub_, estimate_pub_, markers_pub_;
  image_transport::Publisher debug_pub_;
  tf2_ros::TransformBroadcaster tf_;
  std::unique_ptr<diagnostic_updater::Updater> updater_;
  ros::WallTimer diag_timer_;
  std::unique_ptr<dynamic_reconfigure::Server<Config>> reconfigure_;
  boost::recursive_mutex reconfigure_mutex_;

  ObjectModel model_;
  EstimatorParams params_;
  std::unique_ptr<PoseEstimator> estimator_;
  CameraInfo last_left_info_, last_right_info_;
  bool have_rig_ = false;
  bool publish_tf_ = true;
  std::string frame_override_, child_frame_;
  std::string init_error_;
  std::string backend_reason_;
  std::vector<double> sphere_hue_;
  std::unique_ptr<LabelClassifier> debug_classifier_;

  // Diagnostics state.
  std::string last_error_;
  ros::WallTime last_error_time_;
  std::uint64_t left_in_ = 0, right_in_ = 0, frames_ = 0, valid_ = 0, frames_at_last_diag_ = 0;
  std::uint64_t inputs_at_last_diag_ = 0;
  ros::WallTime last_diag_ = ros::WallTime::now();
  std::deque<double> compute_ms_, latency_ms_;
  PoseEstimate last_estimate_;
  bool debug_active_ = false;
};

void StereoGaPoseNodelet::onInit()
{
  nh_ = getNodeHandle();
  pnh_ = getPrivateNodeHandle();
  updater_ = std::make_unique<diagnostic_updater::Updater>(nh_, pnh_, getName());
  updater_->setHardwareID("stereo_ga_pose");
  updater_->add("pose estimation", this, &StereoGaPoseNodelet::diagnose);
  diag_timer_ = nh_.createWallTimer(ros::WallDuration(0.5), [this](const ros::WallTimerEvent&) { updater_->update(); });

  const std::string model_path =
      pnh_.param<std::string>("model", ros::package::getPath("stereo_ga_pose") + "/config/model_4ball.yaml");
  publish_tf_ = pnh_.param("publish_tf", true);
  frame_override_ = pnh_.param<std::string>("frame_id", "");
  const int queue_size = std::max(1, pnh_.param("queue_size", 2));
  const bool approximate = pnh_.param("approximate_sync", false);
  try
  {
    model_ = ObjectModel::loadFile(model_path);
    XmlRpc::XmlRpcValue tree;
    std::string yaml = "{}";
    if (pnh_.getParam(pnh_.getNamespace(), tree) && tree.getType() == XmlRpc::XmlRpcValue::TypeStruct)
    {
      yaml = ros_conversions::toYaml(tree);
    }
    params_ = EstimatorParams::fromYamlString(yaml, "parameters of " + getName());
  }
  catch (const std::exception& e)
  {
    init_error_ = e.what();
    NODELET_ERROR("%s: cannot start estimating: %s", getName().c_str(), e.what());
  }
  child_frame_ = pnh_.param<std::string>("child_frame_id", model_.frame_id);
  for (const auto& s : model_.spheres)
  {
    sphere_hue_.push_back(model_.colors[s.color].hueCentreDeg());
  }

  pose_pub_ = pnh_.advertise<geometry_msgs::PoseStamped>("pose", 5);
  pose_cov_pub_ = pnh_.advertise<geometry_msgs::PoseWithCovarianceStamped>("pose_with_covariance", 5);
  estimate_pub_ = pnh_.advertise<stereo_ga_pose::Estimate>("estimate", 5);
  markers_pub_ = pnh_.advertise<visualization_msgs::MarkerArray>("markers", 5);
  it_ = std::make_unique<image_transport::ImageTransport>(nh_);
  image_transport::ImageTransport private_it(pnh_);
  debug_pub_ = private_it.advertise("debug_image", 1);

  if (init_error_.empty())
  {
    reconfigure_ = std::make_unique<dynamic_reconfigure::Server<Config>>(reconfigure_mutex_, pnh_);
    Config c;
    c.min_fitness = params_.min_fitness;
    c.population = params_.ga.population;
    c.generations = params_.ga.generations;
    c.mutation_rate = params_.ga.mutation_rate;
    c.crossover_rate = params_.ga.crossover_rate;
    c.max_restarts = params_.ga.max_restarts;
    c.tracking = params_.tracking.enabled;
    c.tracking_generations = params_.tracking.generations;
    c.refine = params_.refine.enabled;
    c.publish_tf = publish_tf_;
    reconfigure_->updateConfig(c);  // start from the YAML parameters, not the .cfg defaults
    reconfigure_->setCallback([this](Config& cfg, uint32_t level) { configure(cfg, level); });
  }

  // TCP_NODELAY: without it the small camera_info messages wait for Nagle's timer, a frame of latency.
  const ros::TransportHints ros_hints =
      pnh_.param("tcp_nodelay", true) ? ros::TransportHints().tcpNoDelay() : ros::TransportHints();
  const image_transport::TransportHints hints(pnh_.param<std::string>("image_transport", "raw"), ros_hints, pnh_,
                                              "image_transport");
  // Resolved here: this image_transport does not apply remappings to the transport's sub-topic.
  left_image_.subscribe(*it_, nh_.resolveName("left/image_rect_color"), queue_size, hints);
  right_image_.subscribe(*it_, nh_.resolveName("right/image_rect_color"), queue_size, hints);
  left_info_.subscribe(nh_, "left/camera_info", queue_size, ros_hints);
  right_info_.subscribe(nh_, "right/camera_info", queue_size, ros_hints);
  left_image_.registerCallback(boost::function<void(const ImageConstPtr&)>(
      [this](const ImageConstPtr&)
      {
        std::lock_guard<std::mutex> lock(mutex_);
        ++left_in_;
      }));
  right_image_.registerCallback(boost::function<void(const ImageConstPtr&)>(
      [this](const ImageConstPtr&)
      {
        std::lock_guard<std::mutex> lock(mutex_);
        ++right_in_;
      }));
  using boost::placeholders::_1;
  using boost::placeholders::_2;
  using boost::placeholders::_3;
  using boost::placeholders::_4;
  if (approximate)
  {
    approx_sync_ = std::make_shared<message_filters::Synchronizer<ApproxPolicy>>(ApproxPolicy(queue_size), left_image_,
                                                                                 left_info_, right_image_, right_info_);
    approx_sync_->registerCallback(boost::bind(&StereoGaPoseNodelet::frameCallback, this, _1, _2, _3, _4));
  }
  else
  {
    exact_sync_ = std::make_shared<message_filters::Synchronizer<ExactPolicy>>(ExactPolicy(queue_size), left_image_,
                                                                               left_info_, right_image_, right_info_);
    exact_sync_->registerCallback(boost::bind(&StereoGaPoseNodelet::frameCallback, this, _1, _2, _3, _4));
  }
  NODELET_INFO("%s: model '%s' (%zu spheres), backend %s, %s sync, queue %d, listening on %s and %s", getName().c_str(),
               model_path.c_str(), model_.spheres.size(), params_.backend.c_str(),
               approximate ? "approximate" : "exact", queue_size, left_image_.getTopic().c_str(),
               right_image_.getTopic().c_str());
}

void StereoGaPoseNodelet::configure(Config& c, uint32_t)
{
  std::lock_guard<std::mutex> lock(mutex_);
  params_.min_fitness = c.min_fitness;
  params_.ga.population = c.population;
  params_.ga.generations = std::max<int>(c.generations, static_cast<int>(params_.dilation_px.size()));
  params_.ga.elite = std::min(params_.ga.elite, params_.ga.population - 1);
  params_.ga.mutation_rate = c.mutation_rate;
  params_.ga.crossover_rate = c.crossover_rate;
  params_.ga.max_restarts = c.max_restarts;
  params_.tracking.enabled = c.tracking;
  params_.tracking.generations = c.tracking_generations;
  params_.refine.enabled = c.refine;
  publish_tf_ = c.publish_tf;
  estimator_.reset();  // rebuilt with the new settings on the next frame
}

void StereoGaPoseNodelet::updateRig(const CameraInfo& li, const CameraInfo& ri)
{
  const bool same = have_rig_ && li.P == last_left_info_.P && ri.P == last_right_info_.P &&
                    li.width == last_left_info_.width && li.height == last_left_info_.height &&
                    ri.width == last_right_info_.width && ri.height == last_right_info_.height;
  if (same && estimator_)
  {
    return;
  }
  CameraCalibration cl = ros_conversions::fromCameraInfo(li), cr = ros_conversions::fromCameraInfo(ri);
  try
  {
    cl.validate(left_info_.getTopic());
    cr.validate(right_info_.getTopic());
    // Only P is used, which is right for rectified images whatever D says; raw images with distortion would
    // give wrong poses, so a raw topic with non-zero D is refused rather than silently mis-measured.
    for (const auto* side : {&left_image_, &right_image_})
    {
      const CameraInfo& info = side == &left_image_ ? li : ri;
      const bool distorted = std::any_of(info.D.begin(), info.D.end(), [](double d) { return d != 0.0; });
      if (distorted && side->getTopic().find("image_raw") != std::string::npos)
      {
        throw ConfigError(side->getTopic() +
                          " is a raw image with non-zero distortion: stereo_ga_pose needs "
                          "rectified images (remap to image_rect_color from stereo_image_proc)");
      }
    }
    const StereoRig rig(cl, cr);
    if (estimator_ && have_rig_)
    {
      estimator_->setRig(rig);
    }
    else
    {
      estimator_ = std::make_unique<PoseEstimator>(model_, rig, params_);
      if (estimator_->backendReason() != backend_reason_)
      {
        backend_reason_ = estimator_->backendReason();
        NODELET_INFO("%s: %s", getName().c_str(), backend_reason_.c_str());
      }
    }
  }
  catch (const ConfigError&)
  {
    have_rig_ = false;
    estimator_.reset();
    throw;
  }
  last_left_info_ = li;
  last_right_info_ = ri;
  have_rig_ = true;
}

void StereoGaPoseNodelet::frameCallback(const ImageConstPtr& l, const CameraInfoConstPtr& li, const ImageConstPtr& r,
                                        const CameraInfoConstPtr& ri)
{
  std::lock_guard<std::mutex> lock(mutex_);
  const ros::WallTime t0 = ros::WallTime::now();
  ++frames_;
  if (!init_error_.empty())
  {
    return;
  }
  PoseEstimate e;
  cv::Mat left;
  PixelOrder order = PixelOrder::BGR;
  try
  {
    order = pixelOrderFromEncoding(l->encoding);
    if (r->encoding != l->encoding)
    {
      throw InputError("right image encoding '" + r->encoding + "' differs from the left's '" + l->encoding + "'");
    }
    updateRig(*li, *ri);
    left = cv_bridge::toCvShare(l)->image;
    const cv::Mat right = cv_bridge::toCvShare(r)->image;
    e = estimator_->estimate(left, right, order);
  }
  catch (const std::exception& ex)
  {
    const std::string topic =
        std::string(ex.what()).find("right") != std::string::npos ? right_image_.getTopic() : left_image_.getTopic();
    reportError(std::string(ex.what()) + " (input " + topic + ")", l->header);
    return;
  }
  publish(e, l->header, left, order);
  last_estimate_ = e;
  valid_ += e.valid;
  compute_ms_.push_back((ros::WallTime::now() - t0).toSec() * 1000.0);
  latency_ms_.push_back((ros::Time::now() - l->header.stamp).toSec() * 1000.0);
  while (compute_ms_.size() > 300)
  {
    compute_ms_.pop_front();
    latency_ms_.pop_front();
  }
}

void StereoGaPoseNodelet::reportError(const std::string& what, const std_msgs::Header& header)
{
  NODELET_ERROR_THROTTLE(1.0, "%s: no estimate: %s", getName().c_str(), what.c_str());
  last_error_ = what;
  last_error_time_ = ros::WallTime::now();
  stereo_ga_pose::Estimate msg;
  msg.header = header;
  msg.valid = false;
  msg.error = what;
  msg.backend = params_.backend;
  estimate_pub_.publish(msg);
}

void StereoGaPoseNodelet::publish(const PoseEstimate& e, const std_msgs::Header& image_header, const cv::Mat& left,
                                  PixelOrder order)
{
  std_msgs::Header header = image_header;
  if (!frame_override_.empty())
  {
    header.frame_id = frame_override_;
  }
  stereo_ga_pose::Estimate msg;
  msg.header = header;
  msg.valid = e.valid;
  msg.tracking = e.tracked;
  msg.fitness = e.fitness;
  msg.generations = e.generations;
  msg.compute_ms = e.timing.total_ms;
  msg.classify_ms = e.timing.classify_ms;
  msg.search_ms = e.timing.search_ms;
  msg.refine_ms = e.timing.refine_ms;
  msg.backend = e.backend;
  msg.pose = ros_conversions::toPoseMsg(e.pose);
  estimate_pub_.publish(msg);

  debug_active_ = debug_pub_.getNumSubscribers() > 0;
  if (debug_active_)
  {
    publishDebug(&e, header, left, order);
  }
  if (!e.valid)
  {
    return;  // no pose, no tf: a wrong pose is worse than none
  }
  geometry_msgs::PoseStamped ps;
  ps.header = header;
  ps.pose = msg.pose;
  pose_pub_.publish(ps);
  geometry_msgs::PoseWithCovarianceStamped pc;
  pc.header = header;
  pc.pose.pose = msg.pose;
  for (int i = 0; i < 6; ++i)
  {
    for (int j = 0; j < 6; ++j)
    {
      pc.pose.covariance[i * 6 + j] = e.covariance(i, j);
    }
  }
  pose_cov_pub_.publish(pc);
  if (publish_tf_)
  {
    geometry_msgs::TransformStamped tf;
    tf.header = header;
    tf.child_frame_id = child_frame_;
    tf.transform.translation.x = e.pose.t.x();
    tf.transform.translation.y = e.pose.t.y();
    tf.transform.translation.z = e.pose.t.z();
    tf.transform.rotation = msg.pose.orientation;
    tf_.sendTransform(tf);
  }
  if (markers_pub_.getNumSubscribers() > 0)
  {
    visualization_msgs::MarkerArray arr;
    for (std::size_t i = 0; i < model_.spheres.size(); ++i)
    {
      visualization_msgs::Marker m;
      m.header = header;
      m.ns = "stereo_ga_pose";
      m.id = static_cast<int>(i);
      m.type = visualization_msgs::Marker::SPHERE;
      m.action = visualization_msgs::Marker::ADD;
      const Eigen::Vector3d c = e.pose.apply(model_.spheres[i].center);
      m.pose.position.x = c.x();
      m.pose.position.y = c.y();
      m.pose.position.z = c.z();
      m.pose.orientation.w = 1.0;
      m.scale.x = m.scale.y = m.scale.z = 2.0 * model_.spheres[i].radius;
      const cv::Vec3b bgr = bgrFromHsv(sphere_hue_[i], 0.8, 0.9);
      m.color.r = bgr[2] / 255.0f;
      m.color.g = bgr[1] / 255.0f;
      m.color.b = bgr[0] / 255.0f;
      m.color.a = 0.9f;
      m.lifetime = ros::Duration(0.5);
      arr.markers.push_back(m);
    }
    markers_pub_.publish(arr);
  }
}

void StereoGaPoseNodelet::publishDebug(const PoseEstimate* e, const std_msgs::Header& header, const cv::Mat& left,
                                       PixelOrder order)
{
  cv::Mat img;
  switch (order)
  {
    case PixelOrder::BGR:
      img = left.clone();
      break;
    case PixelOrder::RGB:
      cv::cvtColor(left, img, cv::COLOR_RGB2BGR);
      break;
    case PixelOrder::BGRA:
      cv::cvtColor(left, img, cv::COLOR_BGRA2BGR);
      break;
    case PixelOrder::RGBA:
      cv::cvtColor(left, img, cv::COLOR_RGBA2BGR);
      break;
  }
  if (e && estimator_)
  {
    LabelImage labels[2];
    if (!debug_classifier_)
    {
      debug_classifier_ = std::make_unique<LabelClassifier>(model_.colors);  // tables built once, on first use
    }
    labels[0] = debug_classifier_->classify(left, order);
    labels[1] = labels[0];
    std::vector<EvaluationPoint> points;
    countPose(estimator_->setup(), labels, e->pose, &points);
    for (const auto& p : points)
    {
      if (p.camera != 0 || !p.in_image)
      {
        continue;
      }
      const cv::Scalar colour = p.hit == p.inner ? cv::Scalar(0, 255, 0) : cv::Scalar(0, 0, 255);
      cv::circle(img, cv::Point(p.u, p.v), p.inner ? 1 : 2, colour, p.inner ? cv::FILLED : 1);
    }
    char text[128];
    std::snprintf(text, sizeof text, "fitness %.3f %s%s", e->fitness, e->valid ? "valid" : "NOT VALID",
                  e->tracked ? " (tracking)" : "");
    cv::putText(img, text, cv::Point(8, 20), cv::FONT_HERSHEY_SIMPLEX, 0.6, cv::Scalar(255, 255, 255), 2);
  }
  debug_pub_.publish(cv_bridge::CvImage(header, sensor_msgs::image_encodings::BGR8, img).toImageMsg());
}

void StereoGaPoseNodelet::diagnose(diagnostic_updater::DiagnosticStatusWrapper& stat)
{
  std::lock_guard<std::mutex> lock(mutex_);
  const ros::WallTime now = ros::WallTime::now();
  const double dt = std::max(1e-3, (now - last_diag_).toSec());
  const double rate = (frames_ - frames_at_last_diag_) / dt;
  const std::uint64_t inputs = left_in_ + right_in_;
  const bool inputs_flowing = inputs > inputs_at_last_diag_;
  const bool frames_flowing = frames_ > frames_at_last_diag_;
  frames_at_last_diag_ = frames_;
  inputs_at_last_diag_ = inputs;
  last_diag_ = now;
  const bool recent_error = !last_error_.empty() && (now - last_error_time_).toSec() < 2.0;

  auto percentile = [](std::deque<double> v, double q)
  {
    if (v.empty())
    {
      return 0.0;
    }
    std::sort(v.begin(), v.end());
    return v[static_cast<std::size_t>(q * (v.size() - 1))];
  };
  if (!init_error_.empty())
  {
    stat.summary(diagnostic_msgs::DiagnosticStatus::ERROR, "not estimating: " + init_error_);
  }
  else if (recent_error)
  {
    stat.summary(diagnostic_msgs::DiagnosticStatus::ERROR, "bad input: " + last_error_);
  }
  else if (inputs_flowing && !frames_flowing)
  {
    stat.summary(diagnostic_msgs::DiagnosticStatus::WARN,
                 "images arrive but never synchronize: left, right and camera_info stamps must match exactly "
                 "(or set approximate_sync: true)");
    NODELET_WARN_THROTTLE(2.0, "%s: images arrive on %s and %s but the four stereo topics never synchronize",
                          getName().c_str(), left_image_.getTopic().c_str(), right_image_.getTopic().c_str());
  }
  else if (frames_ == 0)
  {
    stat.summary(diagnostic_msgs::DiagnosticStatus::WARN, "no input yet on " + left_image_.getTopic());
  }
  else if (!last_estimate_.valid)
  {
    stat.summary(diagnostic_msgs::DiagnosticStatus::WARN, "target not found (fitness below min_fitness)");
  }
  else
  {
    stat.summary(diagnostic_msgs::DiagnosticStatus::OK, last_estimate_.tracked ? "tracking" : "found");
  }
  stat.add("input rate (Hz)", rate);
  stat.add("left images received", left_in_);
  stat.add("right images received", right_in_);
  stat.add("frames processed", frames_);
  stat.add("valid estimates", valid_);
  stat.add("processing time median (ms)", percentile(compute_ms_, 0.5));
  stat.add("processing time p99 (ms)", percentile(compute_ms_, 0.99));
  stat.add("latency median (ms)", percentile(latency_ms_, 0.5));
  stat.add("fitness", last_estimate_.fitness);
  stat.add("tracking", params_.tracking.enabled ? (last_estimate_.tracked ? "locked" : "searching") : "off");
  stat.add("backend", estimator_ ? estimator_->backend().name() : params_.backend);
  stat.add("backend reason", estimator_ ? estimator_->backendReason() : backend_reason_);
  stat.add("debug image", debug_active_ ? "on" : "off");
  stat.add("last error", last_error_);
}

}  // namespace stereo_ga_pose

PLUGINLIB_EXPORT_CLASS(stereo_ga_pose::StereoGaPoseNodelet, nodelet::Nodelet)
