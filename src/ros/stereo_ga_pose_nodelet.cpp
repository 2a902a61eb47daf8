// The ROS 1 shell around the core's MultiPoseEstimator (one model, ~model, or several, ~models): synchronizes the
// four stereo topics, checks and converts the messages, forwards them to the estimator and hands the estimates to
// the publisher. The rig comes from a
// RigSource, the colour services live in ColorServices; parameters come from the core's schema, and live changes
// (dynamic_reconfigure) are written back where a restart reads them.
#include <cv_bridge/cv_bridge.h>
#include <dynamic_reconfigure/server.h>
#include <nodelet/nodelet.h>
#include <ros/ros.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sys/stat.h>

#include <algorithm>
#include <functional>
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
#include "stereo_ga_pose/core/multi_pose_estimator.h"
#include "stereo_ga_pose/ros/conversions.h"
#include "stereo_subscription.h"

namespace stereo_ga_pose
{
namespace
{
/// Sets one field of a reconfigure message to the value a request asked for.
using FieldChange = std::function<void(dynamic_reconfigure::Config&)>;

/// One FieldChange per entry of a request's list (`bools`, `ints` or `doubles`).
template <typename List>
void addChanges(const List& wanted, List dynamic_reconfigure::Config::*list, std::vector<FieldChange>* changes)
{
  for (const auto& w : wanted)
  {
    changes->push_back(
        [w, list](dynamic_reconfigure::Config& m)
        {
          for (auto& x : m.*list)
          {
            if (x.name == w.name)
            {
              x.value = w.value;
            }
          }
        });
  }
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
    inputs_.reset();  // subscriptions first: no callback may run while the rest is torn down
  }

 private:
  void onInit() override;
  void loadParameters();
  void loadModels();
  void loadSavedColors();
  void subscribe();
  void reconfigure(Config& config);
  void frameCallback(const ImageConstPtr& l, const CameraInfoConstPtr& li, const ImageConstPtr& r,
                     const CameraInfoConstPtr& ri);
  /// The estimator for this frame's rig: the one place it is built, and rebuilt after dropEstimator().
  void ensureEstimator(const Image& l, const CameraInfo& li, const Image& r, const CameraInfo& ri);
  /// Settings or colours changed: the estimator is rebuilt with them on the next frame (the track restarts).
  void dropEstimator();
  std::string topicOf(Input culprit) const;
  NodeState snapshot();
  void noteError(const std::string& what);
  /// Model i's colours changed (a colour service): estimate with them from the next frame.
  void useColors(std::size_t i, const std::vector<ColorClass>& colors);
  /// Model i's tf child frame.
  std::string childFrame(std::size_t i) const;

  std::mutex mutex_;  // the estimator's: frame callback, reconfigure and the colour services
  /// state_'s own: held only to copy or update it, so diagnostics and the input counters never wait on a frame.
  std::mutex state_mutex_;
  template <typename F>
  void updateState(F f)
  {
    std::lock_guard<std::mutex> lock(state_mutex_);
    f(state_);
  }
  ros::NodeHandle nh_, pnh_;
  std::unique_ptr<StereoSubscription> inputs_;
  std::unique_ptr<EstimatePublisher> publisher_;
  std::unique_ptr<NodeDiagnostics> diagnostics_;
  std::unique_ptr<dynamic_reconfigure::Server<Config>> reconfigure_;
  boost::recursive_mutex reconfigure_mutex_;

  std::vector<ObjectModel> models_;  // filled once by loadModels() (the colour services hold references)
  std::vector<std::string> model_paths_;
  EstimatorParams params_;
  std::unique_ptr<MultiPoseEstimator> estimator_;  // owned here; built and rebuilt only by ensureEstimator()
  std::unique_ptr<RigSource> rig_source_;
  std::vector<std::unique_ptr<ColorServices>> colors_;  // per model
  std::string init_error_;                              // set once in onInit (also in state_): the node cannot estimate
  std::string last_backend_reason_;
  NodeState state_;  // under state_mutex_ only
};

void StereoGaPoseNodelet::onInit()
{
  nh_ = getNodeHandle();
  pnh_ = getPrivateNodeHandle();
  loadParameters();
  rig_source_ = std::make_unique<RigSource>(nh_, params_.node.input, params_.node.extrinsics,
                                            [this](Input culprit) { return topicOf(culprit); });
  std::vector<std::string> names;
  for (const ObjectModel& m : models_)
  {
    names.push_back(m.frame_id);
  }
  diagnostics_ = std::make_unique<NodeDiagnostics>(
      nh_, pnh_, getName(), params_.node.expected_rate, [this] { return snapshot(); }, names);
  publisher_ = std::make_unique<EstimatePublisher>(pnh_, models_, params_.node.debug_image_rate);
  const bool several = models_.size() > 1;
  for (std::size_t i = 0; i < models_.size(); ++i)
  {
    // One model: ~calibrate_colors, ...; several: ~<frame_id>/calibrate_colors, each writing a file of its own.
    ros::NodeHandle nh = several ? ros::NodeHandle(pnh_, models_[i].frame_id) : pnh_;
    colors_.push_back(std::make_unique<ColorServices>(
        nh, mutex_, getName(), models_[i], model_paths_[i], several ? "" : params_.node.colors_file,
        several ? "stereo_ga_pose_" + models_[i].frame_id + ".yaml" : "stereo_ga_pose_model.yaml",
        [this, i](const std::vector<ColorClass>& c) { useColors(i, c); },
        [this] { return estimator_ ? &estimator_->at(0).rig() : nullptr; }));
  }
  if (init_error_.empty())
  {
    reconfigure_ = std::make_unique<dynamic_reconfigure::Server<Config>>(reconfigure_mutex_, pnh_);
    reconfigure_->updateConfig(toConfig(params_));  // start from the parameters, not the .cfg defaults
    reconfigure_->setCallback([this](Config& cfg, uint32_t) { reconfigure(cfg); });
  }
  subscribe();
  std::string what;
  for (std::size_t i = 0; i < models_.size(); ++i)
  {
    what += (i ? ", '" : "'") + model_paths_[i] + "' (" + std::to_string(models_[i].spheres.size()) + " spheres" +
            (several ? ", on " + publisher_->poseTopic(i) : "") + ")";
  }
  NODELET_INFO("%s: model%s %s, backend %s, input %s%s, %s sync, queue %d, listening on %s and %s", getName().c_str(),
               several ? "s" : "", what.c_str(), params_.backend.c_str(), params_.node.input.c_str(),
               params_.node.input == "raw" ? (" (extrinsics from " + params_.node.extrinsics + ")").c_str() : "",
               params_.node.approximate_sync ? "approximate" : "exact", params_.node.queue_size,
               inputs_->topic(Input::LeftImage).c_str(), inputs_->topic(Input::RightImage).c_str());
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
    loadModels();
  }
  catch (const std::exception& e)
  {
    init_error_ = e.what();
    NODELET_ERROR("%s: cannot start estimating: %s", getName().c_str(), e.what());
    // Nothing is estimated; the single model's topics and services still answer (with the error).
    models_.assign(1, ObjectModel());
    model_paths_.assign(1, params_.node.model);
  }
  updateState(
      [this](NodeState& st)
      {
        st.init_error = init_error_;
        st.tracking_enabled = params_.tracking.enabled;
        st.backend = params_.backend;
      });
}

void StereoGaPoseNodelet::loadModels()
{
  model_paths_ = params_.node.models;
  if (model_paths_.empty())
  {
    model_paths_.push_back(params_.node.model.empty() ? packageDataFile("config/model_4ball.yaml")
                                                      : params_.node.model);
  }
  std::vector<const ObjectModel*> loaded;
  models_.reserve(model_paths_.size());  // the pointers stay valid while it fills
  for (const std::string& path : model_paths_)
  {
    models_.push_back(ObjectModel::loadFile(path));
    loaded.push_back(&models_.back());
  }
  try
  {
    sharedColorClasses(loaded);  // what the estimator would refuse on the first frame, refused at start
  }
  catch (const ConfigError& e)
  {
    throw ConfigError(std::string("~models: ") + e.what());
  }
  if (models_.size() == 1)
  {
    loadSavedColors();
  }
}

void StereoGaPoseNodelet::loadSavedColors()
{
  // Colours kept by ~calibrate_colors or ~save_colors survive a respawn: ~colors_file, when set and present,
  // gives the colours (by name; the geometry stays ~model's).
  const std::string& path = params_.node.colors_file;
  struct stat st;
  if (path.empty() || ::stat(path.c_str(), &st) != 0)
  {
    return;
  }
  const ObjectModel saved = ObjectModel::loadFile(path);
  ObjectModel& model = models_[0];
  std::vector<ColorClass> colors = model.colors;
  for (ColorClass& c : colors)
  {
    const auto it =
        std::find_if(saved.colors.begin(), saved.colors.end(), [&](const ColorClass& s) { return s.name == c.name; });
    if (it == saved.colors.end())
    {
      throw ConfigError("~colors_file '" + path + "' has no colour '" + c.name + "', which the model '" +
                        model_paths_[0] +
                        "' uses: it was saved for another model (remove it or point ~colors_file elsewhere)");
    }
    c = *it;
  }
  model.colors = colors;
  NODELET_INFO("%s: colours from ~colors_file '%s'", getName().c_str(), path.c_str());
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
  inputs_ = std::make_unique<StereoSubscription>(
      nh_, pnh_, getName(), o, boost::bind(&StereoGaPoseNodelet::frameCallback, this, _1, _2, _3, _4),
      [this](int cam) { updateState([cam](NodeState& st) { ++(cam == 0 ? st.left_in : st.right_in); }); });
  updateState(
      [this](NodeState& st)
      {
        st.left_topic = inputs_->topic(Input::LeftImage);
        st.right_topic = inputs_->topic(Input::RightImage);
      });
}

void StereoGaPoseNodelet::reconfigure(Config& c)
{
  std::lock_guard<std::mutex> lock(mutex_);
  // Each changed field on its own: a refused one keeps its value in force, the others still apply, and the
  // reply (c) carries what is in force. A field refused next to another that makes it valid (elite below a
  // smaller population) is tried again once the others are in.
  dynamic_reconfigure::Config wanted;
  c.__toMessage__(wanted);
  EstimatorParams next = params_;
  std::vector<std::string> refused;
  const auto tryField = [&](const FieldChange& set, bool last) -> bool
  {
    Config base = toConfig(next);
    dynamic_reconfigure::Config m;
    base.__toMessage__(m);
    set(m);
    Config one = base;
    one.__fromMessage__(m);
    EstimatorParams candidate = fromConfig(one, next);
    try
    {
      candidate.validate("dynamic_reconfigure of " + getName());
      next = candidate;
      return true;
    }
    catch (const ConfigError& e)
    {
      if (last)
      {
        refused.push_back(e.what());
      }
      return false;
    }
  };
  std::vector<FieldChange> changes;
  addChanges(wanted.bools, &dynamic_reconfigure::Config::bools, &changes);
  addChanges(wanted.ints, &dynamic_reconfigure::Config::ints, &changes);
  addChanges(wanted.doubles, &dynamic_reconfigure::Config::doubles, &changes);
  std::vector<FieldChange> again;
  for (const auto& f : changes)
  {
    if (!tryField(f, false))
    {
      again.push_back(f);
    }
  }
  for (const auto& f : again)
  {
    tryField(f, true);
  }
  c = toConfig(next);  // the reply: the values in force
  if (!refused.empty())
  {
    std::string all;
    for (const std::string& r : refused)
    {
      all += (all.empty() ? "" : "; ") + r;
    }
    NODELET_ERROR("%s: reconfigure refused (the rest applied): %s", getName().c_str(), all.c_str());
    updateState(
        [&](NodeState& st)
        {
          st.reconfigure_error = all;
          st.reconfigure_error_time = ros::WallTime::now();
        });
  }
  const bool rebuild = writeLiveChanges(pnh_, params_, next);
  params_ = next;
  updateState([&](NodeState& st) { st.tracking_enabled = params_.tracking.enabled; });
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
  if (!rig_source_->update(l, li, r, ri, estimator_ ? &estimator_->at(0).rig() : nullptr, &rig))
  {
    return;
  }
  if (estimator_)
  {
    estimator_->setRig(rig, rig_source_->perFrame());  // a turning head keeps its track: the pose is in the left frame
    return;
  }
  std::vector<std::unique_ptr<PoseEstimator>> each;
  for (const ObjectModel& m : models_)
  {
    each.push_back(makePoseEstimator(m, rig, params_));
  }
  estimator_ = std::make_unique<MultiPoseEstimator>(std::move(each));
  if (estimator_->at(0).backendReason() != last_backend_reason_)
  {
    last_backend_reason_ = estimator_->at(0).backendReason();
    NODELET_INFO("%s: %s", getName().c_str(), last_backend_reason_.c_str());
  }
}

void StereoGaPoseNodelet::dropEstimator()
{
  estimator_.reset();
  for (auto& c : colors_)
  {
    c->forgetValid();
  }
}

void StereoGaPoseNodelet::frameCallback(const ImageConstPtr& l, const CameraInfoConstPtr& li, const ImageConstPtr& r,
                                        const CameraInfoConstPtr& ri)
{
  std::lock_guard<std::mutex> lock(mutex_);
  const ros::WallTime t0 = ros::WallTime::now();
  updateState([](NodeState& st) { ++st.frames; });
  if (!init_error_.empty())
  {
    return;
  }
  std::vector<PoseEstimate> es;
  DebugFrame debug;
  bool want_debug = false;
  try
  {
    const auto checked = [&](const Image& img, const CameraInfo& info, Input culprit)
    {
      try
      {
        debug.order = pixelOrderFromEncoding(img.encoding);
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
      throw InputError(
          "right image encoding '" + clipped(r->encoding) + "' differs from the left's '" + clipped(l->encoding) + "'",
          Input::RightImage);
    }
    ensureEstimator(*l, *li, *r, *ri);
    debug.left = cv_bridge::toCvShare(l)->image;
    debug.right = cv_bridge::toCvShare(r)->image;
    FrameOptions opt;
    want_debug = publisher_->debugDue();
    opt.evaluation_points = want_debug;
    es = estimator_->estimate(debug.left, debug.right, debug.order, opt);
  }
  catch (const InputError& ex)
  {
    // Name the culprit topic once: messages from the message checks already start with it.
    // A message quotes input strings clipped (core/errors.h); the whole line is bounded too, for any not clipped.
    const std::string topic = topicOf(ex.culprit()), said = clipped(ex.what(), 1000);
    const std::string what = said.find(topic) == std::string::npos ? said + " (input " + topic + ")" : said;
    NODELET_ERROR_THROTTLE(1.0, "%s: no estimate: %s", getName().c_str(), what.c_str());
    noteError(what);
    publisher_->publishError(l->header, params_.backend, what);
    return;
  }
  catch (const std::exception& ex)
  {
    const std::string what = clipped(ex.what(), 1000) + " (inputs " + topicOf(Input::Unknown) + ")";
    NODELET_ERROR_THROTTLE(1.0, "%s: no estimate: %s", getName().c_str(), what.c_str());
    noteError(what);
    publisher_->publishError(l->header, params_.backend, what);
    return;
  }
  std_msgs::Header header = l->header;
  if (!params_.node.frame_id.empty())
  {
    header.frame_id = params_.node.frame_id;
  }
  std::vector<std::string> children;
  for (std::size_t i = 0; i < models_.size(); ++i)
  {
    children.push_back(childFrame(i));
  }
  if (want_debug)
  {
    debug.left_msg = l;
    debug.right_msg = r;
  }
  // The pose, its covariance and tf go out first; the overlay (if due) is drawn on the publisher's own thread.
  publisher_->publish(es, header, children, params_.node.publish_tf, want_debug ? &debug : nullptr);
  for (std::size_t i = 0; i < es.size(); ++i)
  {
    if (es[i].valid)
    {
      colors_[i]->rememberValid(l, r, debug.order, es[i].search_pose);
    }
  }
  const std::string backend = estimator_->at(0).backend().name(), reason = estimator_->at(0).backendReason();
  // The node's line: every model valid (tracked) or not; the per-model lines say which.
  const bool all_valid = std::all_of(es.begin(), es.end(), [](const PoseEstimate& e) { return e.valid; });
  const bool all_tracked = std::all_of(es.begin(), es.end(), [](const PoseEstimate& e) { return e.tracked; });
  const bool any_cut =
      std::any_of(es.begin(), es.end(), [](const PoseEstimate& e) { return e.stop == StopReason::Budget; });
  const auto worst = std::min_element(es.begin(), es.end(),
                                      [](const PoseEstimate& a, const PoseEstimate& b)
                                      { return a.valid != b.valid ? !a.valid : a.fitness < b.fitness; });
  const bool watched = publisher_->debugWatched();
  updateState(
      [&](NodeState& st)
      {
        st.have_estimate = true;
        st.last_valid = all_valid;
        st.last_tracked = all_tracked;
        st.last_fitness = worst->fitness;
        st.last_stop = stopReasonName(worst->stop);
        st.valid += all_valid;
        st.budget_cut += any_cut;
        st.models.resize(es.size());
        for (std::size_t i = 0; i < es.size(); ++i)
        {
          ModelState& m = st.models[i];
          m.frame_id = models_[i].frame_id;
          m.have_estimate = true;
          m.last_valid = es[i].valid;
          m.last_tracked = es[i].tracked;
          m.last_excluded = es[i].excluded;
          m.last_fitness = es[i].fitness;
          m.last_stop = stopReasonName(es[i].stop);
          m.valid += es[i].valid;
        }
        st.backend = backend;
        st.backend_reason = reason;
        st.debug_active = watched;
      });
  diagnostics_->frameDone(l->header.stamp, (ros::WallTime::now() - t0).toSec() * 1000.0);
}

void StereoGaPoseNodelet::noteError(const std::string& what)
{
  updateState(
      [&](NodeState& st)
      {
        st.last_error = what;
        st.last_error_time = ros::WallTime::now();
      });
}

std::string StereoGaPoseNodelet::childFrame(std::size_t i) const
{
  return params_.node.child_frame_id.empty() ? models_[i].frame_id : params_.node.child_frame_id;
}

void StereoGaPoseNodelet::useColors(std::size_t i, const std::vector<ColorClass>& colors)
{
  models_[i].colors = colors;  // the publisher keeps its marker colours: re-advertising would drop subscribers
  dropEstimator();
}

NodeState StereoGaPoseNodelet::snapshot()
{
  std::lock_guard<std::mutex> lock(state_mutex_);
  return state_;
}

}  // namespace stereo_ga_pose

PLUGINLIB_EXPORT_CLASS(stereo_ga_pose::StereoGaPoseNodelet, nodelet::Nodelet)
