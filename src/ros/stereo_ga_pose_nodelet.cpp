// The ROS 1 shell around the core's PoseEstimator: synchronizes the four stereo topics, checks and converts
// the messages, forwards them to the estimator and hands the estimate to the publisher. Parameters come from
// the core's schema; live changes (dynamic_reconfigure) are written back where a restart reads them.
#include <cv_bridge/cv_bridge.h>
#include <dynamic_reconfigure/server.h>
#include <image_transport/image_transport.h>
#include <image_transport/subscriber_filter.h>
#include <image_transport/subscriber_plugin.h>
#include <message_filters/subscriber.h>
#include <message_filters/sync_policies/approximate_time.h>
#include <message_filters/sync_policies/exact_time.h>
#include <message_filters/synchronizer.h>
#include <nodelet/nodelet.h>
#include <ros/ros.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <std_srvs/Trigger.h>
#include <stereo_ga_pose/SetColor.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <mutex>
#include <pluginlib/class_list_macros.hpp>
#include <pluginlib/class_loader.hpp>

#include "estimate_publisher.h"
#include "live_parameters.h"
#include "node_diagnostics.h"
#include "stereo_ga_pose/backends/registry.h"
#include "stereo_ga_pose/core/color_calibration.h"
#include "stereo_ga_pose/core/data_paths.h"
#include "stereo_ga_pose/core/errors.h"
#include "stereo_ga_pose/ros/conversions.h"

namespace stereo_ga_pose
{
namespace
{
// image_transport keeps one plugin loader per ImageTransport. Two nodelets of one manager that open the same
// transport at the same moment (image_proc's two debayer nodelets, once this nodelet subscribes to both
// cameras behind them) race in class_loader: the second can find the library loaded but none of its
// factories, throws "no factory exists", and takes the manager down (seen once in the pipeline rostest).
// Loading this package's transport once here, while the manager still loads nodelets one at a time and
// before anything subscribes, leaves its factories registered for every later loader. Never unloaded.
void preloadCompressedTransport()
{
  static std::once_flag once;
  std::call_once(once,
                 []
                 {
                   try
                   {
                     auto* loader = new pluginlib::ClassLoader<image_transport::SubscriberPlugin>(
                         "image_transport", "image_transport::SubscriberPlugin");
                     loader->loadLibraryForClass("image_transport/sgp_compressed_sub");
                   }
                   catch (const std::exception& e)
                   {
                     ROS_WARN("stereo_ga_pose: could not preload the sgp_compressed transport: %s", e.what());
                   }
                 });
}
}  // namespace

using sensor_msgs::CameraInfo;
using sensor_msgs::CameraInfoConstPtr;
using sensor_msgs::Image;
using sensor_msgs::ImageConstPtr;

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
  void loadParameters();
  void subscribe();
  void reconfigure(const Config& config);
  void frameCallback(const ImageConstPtr& l, const CameraInfoConstPtr& li, const ImageConstPtr& r,
                     const CameraInfoConstPtr& ri);
  void updateRig(const Image& l, const CameraInfo& li, const Image& r, const CameraInfo& ri);
  StereoRig buildRig(const CameraCalibration cal[2], const Image& l, const Image& r);
  std::string topicOf(Input culprit) const;
  NodeState snapshot();
  bool calibrateColors(std_srvs::Trigger::Request& req, std_srvs::Trigger::Response& res);
  bool setColor(SetColor::Request& req, SetColor::Response& res);
  /// The model's colours changed: the estimator is rebuilt with them on the next frame.
  void useColors(const std::vector<ColorClass>& colors);
  std::string colorsText() const;

  std::mutex mutex_;  // frame callback, reconfigure and diagnostics
  ros::NodeHandle nh_, pnh_;
  std::unique_ptr<image_transport::ImageTransport> it_;
  image_transport::SubscriberFilter left_image_, right_image_;
  message_filters::Subscriber<CameraInfo> left_info_, right_info_;
  std::shared_ptr<message_filters::Synchronizer<ExactPolicy>> exact_sync_;
  std::shared_ptr<message_filters::Synchronizer<ApproxPolicy>> approx_sync_;
  std::unique_ptr<EstimatePublisher> publisher_;
  std::unique_ptr<NodeDiagnostics> diagnostics_;
  std::unique_ptr<dynamic_reconfigure::Server<Config>> reconfigure_;
  boost::recursive_mutex reconfigure_mutex_;

  ObjectModel model_;
  EstimatorParams params_;
  std::unique_ptr<PoseEstimator> estimator_;
  CameraInfo last_left_info_, last_right_info_;
  RigExtrinsics last_tf_extrinsics_;
  std::unique_ptr<tf2_ros::Buffer> tf_buffer_;  // extrinsics: tf only
  std::unique_ptr<tf2_ros::TransformListener> tf_listener_;
  std::string model_path_;
  NodeState state_;
  ros::ServiceServer calibrate_service_, set_color_service_;
  // The latest frame with a valid pose, for ~calibrate_colors: the messages themselves (no copy) and the pose in
  // the search frame.
  ImageConstPtr valid_left_, valid_right_;
  PixelOrder valid_order_ = PixelOrder::BGR;
  Pose valid_search_pose_;
  ros::WallTime valid_time_;
};

void StereoGaPoseNodelet::onInit()
{
  nh_ = getNodeHandle();
  pnh_ = getPrivateNodeHandle();
  preloadCompressedTransport();
  loadParameters();
  if (params_.node.extrinsics == "tf")
  {
    tf_buffer_ = std::make_unique<tf2_ros::Buffer>();
    tf_listener_ = std::make_unique<tf2_ros::TransformListener>(*tf_buffer_, nh_);
  }
  diagnostics_ = std::make_unique<NodeDiagnostics>(nh_, pnh_, getName(), [this] { return snapshot(); });
  publisher_ = std::make_unique<EstimatePublisher>(pnh_, model_);
  if (state_.init_error.empty())
  {
    reconfigure_ = std::make_unique<dynamic_reconfigure::Server<Config>>(reconfigure_mutex_, pnh_);
    reconfigure_->updateConfig(toConfig(params_));  // start from the parameters, not the .cfg defaults
    reconfigure_->setCallback([this](Config& cfg, uint32_t) { reconfigure(cfg); });
  }
  subscribe();
  calibrate_service_ = pnh_.advertiseService("calibrate_colors", &StereoGaPoseNodelet::calibrateColors, this);
  set_color_service_ = pnh_.advertiseService("set_color", &StereoGaPoseNodelet::setColor, this);
  NODELET_INFO("%s: model '%s' (%zu spheres), backend %s, input %s%s, %s sync, queue %d, listening on %s and %s",
               getName().c_str(), model_path_.c_str(), model_.spheres.size(), params_.backend.c_str(),
               params_.node.input.c_str(),
               params_.node.input == "raw" ? (" (extrinsics from " + params_.node.extrinsics + ")").c_str() : "",
               params_.node.approximate_sync ? "approximate" : "exact", params_.node.queue_size,
               left_image_.getTopic().c_str(), right_image_.getTopic().c_str());
}

void StereoGaPoseNodelet::loadParameters()
{
  // The whole private namespace through the core's loader: the node and `estimate --params` read one schema,
  // and `rosparam dump` of this node is a valid parameter file.
  try
  {
    XmlRpc::XmlRpcValue tree;
    std::string yaml = "{}";
    if (pnh_.getParam(pnh_.getNamespace(), tree) && tree.getType() == XmlRpc::XmlRpcValue::TypeStruct)
    {
      yaml = ros_conversions::toYaml(tree);
    }
    params_ = EstimatorParams::fromYamlString(yaml, "parameters of " + getName());
    model_path_ = params_.node.model.empty() ? packageDataFile("config/model_4ball.yaml") : params_.node.model;
    model_ = ObjectModel::loadFile(model_path_);
  }
  catch (const std::exception& e)
  {
    state_.init_error = e.what();
    NODELET_ERROR("%s: cannot start estimating: %s", getName().c_str(), e.what());
  }
  state_.tracking_enabled = params_.tracking.enabled;
  state_.backend = params_.backend;
}

void StereoGaPoseNodelet::subscribe()
{
  const NodeParams& n = params_.node;
  const int queue = std::max(1, n.queue_size);
  // TCP_NODELAY: without it the small camera_info messages wait for Nagle's timer, a frame of latency.
  const ros::TransportHints ros_hints = n.tcp_nodelay ? ros::TransportHints().tcpNoDelay() : ros::TransportHints();
  it_ = std::make_unique<image_transport::ImageTransport>(nh_);
  std::string transport = n.image_transport;
  if (transport == "compressed")
  {
    // image_transport_plugins' decoder when installed; else this package's own (same topic, same messages).
    const std::vector<std::string> loadable = it_->getLoadableTransports();
    const bool standard =
        std::any_of(loadable.begin(), loadable.end(),
                    [](const std::string& t) { return t == "compressed" || t == "image_transport/compressed"; });
    if (!standard)
    {
      transport = "sgp_compressed";
      NODELET_INFO(
          "%s: image_transport 'compressed' is not installed (image_transport_plugins); using this "
          "package's sgp_compressed decoder on the same topics",
          getName().c_str());
    }
  }
  // The transport is decided above: hints must not read ~image_transport again (that would undo the choice),
  // so they look in a namespace no one writes.
  const image_transport::TransportHints hints(transport, ros_hints, ros::NodeHandle(pnh_, "resolved_transport"),
                                              "image_transport");
  // Resolved here: this image_transport does not apply remappings to the transport's sub-topic.
  const std::string image = n.input == "raw" ? "image_raw" : "image_rect_color";
  left_image_.subscribe(*it_, nh_.resolveName("left/" + image), queue, hints);
  right_image_.subscribe(*it_, nh_.resolveName("right/" + image), queue, hints);
  left_info_.subscribe(nh_, "left/camera_info", queue, ros_hints);
  right_info_.subscribe(nh_, "right/camera_info", queue, ros_hints);
  state_.left_topic = left_image_.getTopic();
  state_.right_topic = right_image_.getTopic();
  const auto count = [this](std::uint64_t NodeState::*field)
  {
    return boost::function<void(const ImageConstPtr&)>(
        [this, field](const ImageConstPtr&)
        {
          std::lock_guard<std::mutex> lock(mutex_);
          ++(state_.*field);
        });
  };
  left_image_.registerCallback(count(&NodeState::left_in));
  right_image_.registerCallback(count(&NodeState::right_in));
  using boost::placeholders::_1;
  using boost::placeholders::_2;
  using boost::placeholders::_3;
  using boost::placeholders::_4;
  const auto cb = boost::bind(&StereoGaPoseNodelet::frameCallback, this, _1, _2, _3, _4);
  if (n.approximate_sync)
  {
    approx_sync_ = std::make_shared<message_filters::Synchronizer<ApproxPolicy>>(ApproxPolicy(queue), left_image_,
                                                                                 left_info_, right_image_, right_info_);
    approx_sync_->registerCallback(cb);
  }
  else
  {
    exact_sync_ = std::make_shared<message_filters::Synchronizer<ExactPolicy>>(ExactPolicy(queue), left_image_,
                                                                               left_info_, right_image_, right_info_);
    exact_sync_->registerCallback(cb);
  }
}

void StereoGaPoseNodelet::reconfigure(const Config& c)
{
  std::lock_guard<std::mutex> lock(mutex_);
  EstimatorParams next = fromConfig(c, params_);
  try
  {
    next.validate("dynamic_reconfigure of " + getName());
  }
  catch (const ConfigError& e)
  {
    NODELET_ERROR("%s: reconfigure refused: %s", getName().c_str(), e.what());
    return;
  }
  const bool rebuild = writeLiveChanges(pnh_, params_, next);
  params_ = next;
  state_.tracking_enabled = params_.tracking.enabled;
  if (rebuild)
  {
    estimator_.reset();  // rebuilt with the new settings on the next frame
  }
  else if (estimator_)
  {
    estimator_->setMinFitness(params_.min_fitness);
    estimator_->setFrameBudget(params_.ga.max_frame_ms);
  }
}

std::string StereoGaPoseNodelet::topicOf(Input culprit) const
{
  switch (culprit)
  {
    case Input::LeftImage:
      return left_image_.getTopic();
    case Input::RightImage:
      return right_image_.getTopic();
    case Input::LeftCalibration:
      return left_info_.getTopic();
    case Input::RightCalibration:
      return right_info_.getTopic();
    case Input::Unknown:
      break;
  }
  return left_image_.getTopic() + " / " + right_image_.getTopic();
}

StereoRig StereoGaPoseNodelet::buildRig(const CameraCalibration cal[2], const Image& l, const Image& r)
{
  if (params_.node.input != "raw")
  {
    return StereoRig(cal[0], cal[1]);
  }
  if (params_.node.extrinsics != "tf")
  {
    return StereoRig::raw(cal[0], cal[1]);
  }
  // A verging or pan-tilt head: where the right camera is at this image's stamp, from tf.
  if (l.header.frame_id.empty() || r.header.frame_id.empty() || l.header.frame_id == r.header.frame_id)
  {
    throw InputError("extrinsics: tf needs the two images in different optical frames, got '" + l.header.frame_id +
                         "' (" + topicOf(Input::LeftImage) + ") and '" + r.header.frame_id + "' (" +
                         topicOf(Input::RightImage) + ")",
                     Input::RightImage);
  }
  geometry_msgs::TransformStamped t;
  try
  {
    // p_right = T * p_left: the transform that takes left-frame coordinates into the right frame.
    t = tf_buffer_->lookupTransform(r.header.frame_id, l.header.frame_id, l.header.stamp, ros::Duration(0.05));
  }
  catch (const tf2::TransformException& ex)
  {
    throw InputError("extrinsics: tf has no transform from '" + l.header.frame_id + "' to '" + r.header.frame_id +
                         "' at the image stamp " + std::to_string(l.header.stamp.toSec()) + ": " + ex.what(),
                     Input::Unknown);
  }
  const auto& q = t.transform.rotation;
  const auto& v = t.transform.translation;
  last_tf_extrinsics_.R = Eigen::Quaterniond(q.w, q.x, q.y, q.z).normalized().toRotationMatrix();
  last_tf_extrinsics_.t = Eigen::Vector3d(v.x, v.y, v.z);
  return StereoRig::raw(cal[0], cal[1], &last_tf_extrinsics_);
}

void StereoGaPoseNodelet::updateRig(const Image& l, const CameraInfo& li, const Image& r, const CameraInfo& ri)
{
  const auto same_info = [](const CameraInfo& a, const CameraInfo& b)
  {
    return a.P == b.P && a.K == b.K && a.R == b.R && a.D == b.D && a.distortion_model == b.distortion_model &&
           a.width == b.width && a.height == b.height;
  };
  const bool per_frame = params_.node.input == "raw" && params_.node.extrinsics == "tf";
  const bool same = estimator_ && same_info(li, last_left_info_) && same_info(ri, last_right_info_);
  if (same && !per_frame)
  {
    return;
  }
  CameraCalibration cal[2] = {ros_conversions::fromCameraInfo(li), ros_conversions::fromCameraInfo(ri)};
  for (int cam = 0; cam < 2 && !same; ++cam)  // under tf only the extrinsics change from frame to frame
  {
    const Input culprit = cam == 0 ? Input::LeftCalibration : Input::RightCalibration;
    try
    {
      // Rectified input projects through P and accepts any D (it is the raw camera's); raw input needs K and D.
      if (params_.node.input == "raw")
      {
        cal[cam].validateRaw(topicOf(culprit));
      }
      else
      {
        cal[cam].validate(topicOf(culprit));
      }
    }
    catch (const ConfigError& e)
    {
      estimator_.reset();
      throw InputError(e.what(), culprit);
    }
  }
  StereoRig rig;
  try
  {
    rig = buildRig(cal, l, r);
  }
  catch (const ConfigError& e)
  {
    estimator_.reset();
    throw InputError(topicOf(Input::RightCalibration) + ": " + e.what(), Input::RightCalibration);
  }
  if (estimator_)
  {
    const RigExtrinsics& was = estimator_->rig().extrinsics();
    if (!per_frame || !(was.R == rig.extrinsics().R && was.t == rig.extrinsics().t))
    {
      estimator_->setRig(rig, per_frame);  // a turning head keeps its track: the pose is in the left frame
    }
  }
  else
  {
    estimator_ = makePoseEstimator(model_, rig, params_);
    if (estimator_->backendReason() != state_.backend_reason)
    {
      state_.backend_reason = estimator_->backendReason();
      NODELET_INFO("%s: %s", getName().c_str(), state_.backend_reason.c_str());
    }
  }
  last_left_info_ = li;
  last_right_info_ = ri;
}

void StereoGaPoseNodelet::frameCallback(const ImageConstPtr& l, const CameraInfoConstPtr& li, const ImageConstPtr& r,
                                        const CameraInfoConstPtr& ri)
{
  std::lock_guard<std::mutex> lock(mutex_);
  const ros::WallTime t0 = ros::WallTime::now();
  ++state_.frames;
  if (!state_.init_error.empty())
  {
    return;
  }
  PoseEstimate e;
  cv::Mat left, right;
  PixelOrder order = PixelOrder::BGR;
  try
  {
    const auto checked = [&](const Image& img, const CameraInfo& info, Input culprit)
    {
      try
      {
        order = pixelOrderFromEncoding(img.encoding);
        ros_conversions::checkImageMessage(img, info, topicOf(culprit));  // before cv_bridge: 64-bit sizes
      }
      catch (const InputError& ex)
      {
        throw InputError(ex.what(), culprit);
      }
    };
    checked(*l, *li, Input::LeftImage);
    checked(*r, *ri, Input::RightImage);
    if (r->encoding != l->encoding)
    {
      throw InputError("right image encoding '" + r->encoding + "' differs from the left's '" + l->encoding + "'",
                       Input::RightImage);
    }
    updateRig(*l, *li, *r, *ri);
    left = cv_bridge::toCvShare(l)->image;
    right = cv_bridge::toCvShare(r)->image;
    FrameOptions opt;
    opt.evaluation_points = publisher_->wantsDebug();
    state_.debug_active = opt.evaluation_points;
    e = estimator_->estimate(left, right, order, opt);
  }
  catch (const InputError& ex)
  {
    // Name the culprit topic once: messages from the message checks already start with it.
    const std::string topic = topicOf(ex.culprit()), said = ex.what();
    const std::string what = said.find(topic) == std::string::npos ? said + " (input " + topic + ")" : said;
    NODELET_ERROR_THROTTLE(1.0, "%s: no estimate: %s", getName().c_str(), what.c_str());
    state_.last_error = what;
    state_.last_error_time = ros::WallTime::now();
    publisher_->publishError(l->header, params_.backend, what);
    return;
  }
  catch (const std::exception& ex)
  {
    const std::string what = std::string(ex.what()) + " (inputs " + topicOf(Input::Unknown) + ")";
    NODELET_ERROR_THROTTLE(1.0, "%s: no estimate: %s", getName().c_str(), what.c_str());
    state_.last_error = what;
    state_.last_error_time = ros::WallTime::now();
    publisher_->publishError(l->header, params_.backend, what);
    return;
  }
  std_msgs::Header header = l->header;
  if (!params_.node.frame_id.empty())
  {
    header.frame_id = params_.node.frame_id;
  }
  const std::string child = params_.node.child_frame_id.empty() ? model_.frame_id : params_.node.child_frame_id;
  publisher_->publish(e, header, child, params_.node.publish_tf, left, right, order);
  state_.have_estimate = true;
  state_.last_valid = e.valid;
  state_.last_tracked = e.tracked;
  state_.last_fitness = e.fitness;
  state_.last_stop = stopReasonName(e.stop);
  if (e.valid)
  {
    valid_left_ = l;
    valid_right_ = r;
    valid_order_ = order;
    valid_search_pose_ = e.search_pose;
    valid_time_ = ros::WallTime::now();
  }
  state_.valid += e.valid;
  state_.backend = estimator_->backend().name();
  state_.backend_reason = estimator_->backendReason();
  diagnostics_->frameDone(l->header.stamp, (ros::WallTime::now() - t0).toSec() * 1000.0);
}

std::string StereoGaPoseNodelet::colorsText() const
{
  std::string out;
  for (const ColorClass& c : model_.colors)
  {
    char buf[160];
    std::snprintf(buf, sizeof buf, "%s%s: hue [%.1f, %.1f] S >= %.2f V >= %.2f", out.empty() ? "" : "; ",
                  c.name.c_str(), c.hue_lo_deg, c.hue_hi_deg, c.min_saturation, c.min_value);
    out += buf;
  }
  return out;
}

void StereoGaPoseNodelet::useColors(const std::vector<ColorClass>& colors)
{
  model_.colors = colors;  // the publisher keeps its marker colours: re-advertising would drop subscribers
  estimator_.reset();      // rebuilt with the new colours on the next frame (the track restarts)
  valid_left_.reset();
  valid_right_.reset();
}

bool StereoGaPoseNodelet::calibrateColors(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res)
{
  std::lock_guard<std::mutex> lock(mutex_);
  res.success = false;
  if (!estimator_ || !valid_left_ || (ros::WallTime::now() - valid_time_).toSec() > 2.0)
  {
    res.message =
        "no valid pose in the last 2 s: point the cameras at the marker until the node finds it (the "
        "model's windows must find it once; else run calibrate_colors with --boxes on saved images)";
    return true;
  }
  try
  {
    const cv::Mat images[2] = {cv_bridge::toCvShare(valid_left_)->image, cv_bridge::toCvShare(valid_right_)->image};
    std::vector<ColorSamples> samples;
    sampleAtPose(model_, estimator_->rig(), images, valid_order_, valid_search_pose_, &samples);
    const ColorCalibration cal = fitColors(model_, samples);
    ObjectModel fitted = model_;
    fitted.colors = cal.colors();
    std::string path = params_.node.colors_file;
    if (path.empty())
    {
      const char* ros_home = std::getenv("ROS_HOME");
      const char* home = std::getenv("HOME");
      path =
          std::string(ros_home ? ros_home : (std::string(home ? home : ".") + "/.ros")) + "/stereo_ga_pose_model.yaml";
    }
    try
    {
      fitted.saveFile(path, model_path_ + " with its colours refitted by " + getName() + "'s ~calibrate_colors");
    }
    catch (const ConfigError& e)
    {
      res.message = std::string(e.what()) + " (~colors_file)";
      return true;
    }
    useColors(fitted.colors);
    res.success = true;
    res.message = "refitted and in use; written to " + path + " (set ~model to it to keep it): " + colorsText();
    NODELET_INFO("%s: ~calibrate_colors: %s", getName().c_str(), res.message.c_str());
  }
  catch (const std::exception& e)
  {
    res.message = std::string("cannot fit the colours: ") + e.what();
  }
  return true;
}

bool StereoGaPoseNodelet::setColor(SetColor::Request& req, SetColor::Response& res)
{
  std::lock_guard<std::mutex> lock(mutex_);
  res.success = false;
  std::vector<ColorClass> colors = model_.colors;
  const auto it = std::find_if(colors.begin(), colors.end(), [&](const ColorClass& c) { return c.name == req.name; });
  const auto inRange = [](float v, float lo, float hi) { return std::isfinite(v) && v >= lo && v <= hi; };
  if (it == colors.end())
  {
    res.message = "field 'name': the model has no colour '" + req.name + "' (" + colorsText() + ")";
  }
  else if (!inRange(req.hue_lo_deg, 0.0f, 360.0f) || !inRange(req.hue_hi_deg, 0.0f, 360.0f))
  {
    res.message = "fields 'hue_lo_deg', 'hue_hi_deg' must be hues in [0, 360] degrees";
  }
  else if (!inRange(req.min_saturation, 0.0f, 1.0f) || !inRange(req.min_value, 0.0f, 1.0f))
  {
    res.message = "fields 'min_saturation', 'min_value' must be in [0, 1]";
  }
  else
  {
    it->hue_lo_deg = req.hue_lo_deg;
    it->hue_hi_deg = req.hue_hi_deg;
    it->min_saturation = req.min_saturation;
    it->min_value = req.min_value;
    useColors(colors);
    res.success = true;
    res.message = colorsText();
  }
  return true;
}

NodeState StereoGaPoseNodelet::snapshot()
{
  std::lock_guard<std::mutex> lock(mutex_);
  return state_;
}

}  // namespace stereo_ga_pose

PLUGINLIB_EXPORT_CLASS(stereo_ga_pose::StereoGaPoseNodelet, nodelet::Nodelet)
