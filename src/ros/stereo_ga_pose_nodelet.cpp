// The ROS 1 shell around the core's PoseEstimator: synchronizes the four stereo topics, checks and converts
// the messages, forwards them to the estimator and hands the estimate to the publisher. The rig comes from a
// RigSource, the colour services live in ColorServices; parameters come from the core's schema, and live changes
// (dynamic_reconfigure) are written back where a restart reads them.
#include <cv_bridge/cv_bridge.h>
#include <dynamic_reconfigure/server.h>
#include <nodelet/nodelet.h>
#include <ros/ros.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>

#include <algorithm>
#include <mutex>
#include <pluginlib/class_list_macros.hpp>

#include "color_services.h"
#include "estimate_publisher.h"
#include "live_parameters.h"
#include "node_diagnostics.h"
#include "rig_source.h"
#include "stereo_ga_pose/backends/registry.h"
#include "stereo_ga_pose/core/data_paths.h"
#include "stereo_ga_pose/core/errors.h"
#include "stereo_ga_pose/ros/conversions.h"
#include "stereo_subscription.h"

namespace stereo_ga_pose
{
using sensor_msgs::CameraInfo;
using sensor_msgs::CameraInfoConstPtr;
using sensor_msgs::Image;
using sensor_msgs::ImageConstPtr;

class StereoGaPoseNodelet : public nodelet::Nodelet
{
 public:
  ~StereoGaPoseNodelet() override
  {
    inputs_.reset();  // subscriptions first: no callback may run while the rest is torn down
  }

 private:
  void onInit() override;
  void loadParameters();
  void subscribe();
  void reconfigure(const Config& config);
  void frameCallback(const ImageConstPtr& l, const CameraInfoConstPtr& li, const ImageConstPtr& r,
                     const CameraInfoConstPtr& ri);
  /// The estimator for this frame's rig: the one place it is built, and rebuilt after dropEstimator().
  void ensureEstimator(const Image& l, const CameraInfo& li, const Image& r, const CameraInfo& ri);
  /// Settings or colours changed: the estimator is rebuilt with them on the next frame (the track restarts).
  void dropEstimator();
  std::string topicOf(Input culprit) const;
  NodeState snapshot();
  /// The model's colours changed (a colour service): estimate with them from the next frame.
  void useColors(const std::vector<ColorClass>& colors);

  std::mutex mutex_;  // frame callback, reconfigure and diagnostics
  ros::NodeHandle nh_, pnh_;
  std::unique_ptr<StereoSubscription> inputs_;
  std::unique_ptr<EstimatePublisher> publisher_;
  std::unique_ptr<NodeDiagnostics> diagnostics_;
  std::unique_ptr<dynamic_reconfigure::Server<Config>> reconfigure_;
  boost::recursive_mutex reconfigure_mutex_;

  ObjectModel model_;
  EstimatorParams params_;
  std::unique_ptr<PoseEstimator> estimator_;  // owned here; built and rebuilt only by ensureEstimator()
  std::unique_ptr<RigSource> rig_source_;
  std::unique_ptr<ColorServices> colors_;
  std::string model_path_;
  NodeState state_;
};

void StereoGaPoseNodelet::onInit()
{
  nh_ = getNodeHandle();
  pnh_ = getPrivateNodeHandle();
  loadParameters();
  rig_source_ = std::make_unique<RigSource>(nh_, params_.node.input, params_.node.extrinsics,
                                            [this](Input culprit) { return topicOf(culprit); });
  diagnostics_ = std::make_unique<NodeDiagnostics>(nh_, pnh_, getName(), [this] { return snapshot(); });
  publisher_ = std::make_unique<EstimatePublisher>(pnh_, model_);
  colors_ = std::make_unique<ColorServices>(
      pnh_, mutex_, getName(), model_, model_path_, params_.node.colors_file,
      [this](const std::vector<ColorClass>& c) { useColors(c); },
      [this] { return estimator_ ? &estimator_->rig() : nullptr; });
  if (state_.init_error.empty())
  {
    reconfigure_ = std::make_unique<dynamic_reconfigure::Server<Config>>(reconfigure_mutex_, pnh_);
    reconfigure_->updateConfig(toConfig(params_));  // start from the parameters, not the .cfg defaults
    reconfigure_->setCallback([this](Config& cfg, uint32_t) { reconfigure(cfg); });
  }
  subscribe();
  NODELET_INFO("%s: model '%s' (%zu spheres), backend %s, input %s%s, %s sync, queue %d, listening on %s and %s",
               getName().c_str(), model_path_.c_str(), model_.spheres.size(), params_.backend.c_str(),
               params_.node.input.c_str(),
               params_.node.input == "raw" ? (" (extrinsics from " + params_.node.extrinsics + ")").c_str() : "",
               params_.node.approximate_sync ? "approximate" : "exact", params_.node.queue_size,
               state_.left_topic.c_str(), state_.right_topic.c_str());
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
  StereoSubscription::Options o;
  o.image = n.input == "raw" ? "image_raw" : "image_rect_color";
  o.image_transport = n.image_transport;
  o.queue_size = n.queue_size;
  o.tcp_nodelay = n.tcp_nodelay;
  o.approximate_sync = n.approximate_sync;
  using boost::placeholders::_1;
  using boost::placeholders::_2;
  using boost::placeholders::_3;
  using boost::placeholders::_4;
  inputs_ = std::make_unique<StereoSubscription>(nh_, pnh_, getName(), o,
                                                 boost::bind(&StereoGaPoseNodelet::frameCallback, this, _1, _2, _3, _4),
                                                 [this](int cam)
                                                 {
                                                   std::lock_guard<std::mutex> lock(mutex_);
                                                   ++(cam == 0 ? state_.left_in : state_.right_in);
                                                 });
  state_.left_topic = inputs_->topic(Input::LeftImage);
  state_.right_topic = inputs_->topic(Input::RightImage);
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
    dropEstimator();
  }
  else if (estimator_)
  {
    estimator_->setMinFitness(params_.min_fitness);
    estimator_->setFrameBudget(params_.ga.max_frame_ms);
  }
}

std::string StereoGaPoseNodelet::topicOf(Input culprit) const { return inputs_->topic(culprit); }

void StereoGaPoseNodelet::ensureEstimator(const Image& l, const CameraInfo& li, const Image& r, const CameraInfo& ri)
{
  StereoRig rig;
  if (!rig_source_->update(l, li, r, ri, estimator_ ? &estimator_->rig() : nullptr, &rig))
  {
    return;
  }
  if (estimator_)
  {
    estimator_->setRig(rig, rig_source_->perFrame());  // a turning head keeps its track: the pose is in the left frame
    return;
  }
  estimator_ = makePoseEstimator(model_, rig, params_);
  if (estimator_->backendReason() != state_.backend_reason)
  {
    state_.backend_reason = estimator_->backendReason();
    NODELET_INFO("%s: %s", getName().c_str(), state_.backend_reason.c_str());
  }
}

void StereoGaPoseNodelet::dropEstimator()
{
  estimator_.reset();
  colors_->forgetValid();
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
    ensureEstimator(*l, *li, *r, *ri);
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
    colors_->rememberValid(l, r, order, e.search_pose);
  }
  state_.valid += e.valid;
  state_.backend = estimator_->backend().name();
  state_.backend_reason = estimator_->backendReason();
  diagnostics_->frameDone(l->header.stamp, (ros::WallTime::now() - t0).toSec() * 1000.0);
}

void StereoGaPoseNodelet::useColors(const std::vector<ColorClass>& colors)
{
  model_.colors = colors;  // the publisher keeps its marker colours: re-advertising would drop subscribers
  dropEstimator();
}

NodeState StereoGaPoseNodelet::snapshot()
{
  std::lock_guard<std::mutex> lock(mutex_);
  return state_;
}

}  // namespace stereo_ga_pose

PLUGINLIB_EXPORT_CLASS(stereo_ga_pose::StereoGaPoseNodelet, nodelet::Nodelet)
