#include "estimate_publisher.h"

#include <cv_bridge/cv_bridge.h>
#include <geometry_msgs/PoseStamped.h>
#include <geometry_msgs/PoseWithCovarianceStamped.h>
#include <geometry_msgs/TransformStamped.h>
#include <sensor_msgs/image_encodings.h>

#include <opencv2/imgproc.hpp>

#include "stereo_ga_pose/Estimate.h"
#include "stereo_ga_pose/core/color.h"
#include "stereo_ga_pose/ros/conversions.h"

namespace stereo_ga_pose
{
namespace
{
// Converts into `out` (an image of the same size, 8UC3, possibly a view into a larger one).
void toBgr(const cv::Mat& img, PixelOrder order, cv::Mat& out)
{
  switch (order)
  {
    case PixelOrder::BGR:
      img.copyTo(out);
      break;
    case PixelOrder::RGB:
      cv::cvtColor(img, out, cv::COLOR_RGB2BGR);
      break;
    case PixelOrder::BGRA:
      cv::cvtColor(img, out, cv::COLOR_BGRA2BGR);
      break;
    case PixelOrder::RGBA:
      cv::cvtColor(img, out, cv::COLOR_RGBA2BGR);
      break;
  }
}
}  // namespace

EstimatePublisher::EstimatePublisher(ros::NodeHandle& pnh, const std::vector<ObjectModel>& models, double debug_rate_hz)
    : debug_period_s_(debug_rate_hz > 0.0 ? 1.0 / debug_rate_hz : 0.0)
{
  for (const ObjectModel& model : models)
  {
    ModelOutput out;
    out.model = model;
    for (const auto& s : model.spheres)
    {
      out.sphere_hue.push_back(model.colors[s.color].hueCentreDeg());
    }
    // One model: today's ~pose; several: each under ~<frame_id>/, as apriltag_ros gives each tag its own frame.
    ros::NodeHandle nh = models.size() == 1 ? pnh : ros::NodeHandle(pnh, model.frame_id);
    out.pose_pub = nh.advertise<geometry_msgs::PoseStamped>("pose", 5);
    out.pose_cov_pub = nh.advertise<geometry_msgs::PoseWithCovarianceStamped>("pose_with_covariance", 5);
    out.estimate_pub = nh.advertise<stereo_ga_pose::Estimate>("estimate", 5);
    outputs_.push_back(std::move(out));
  }
  markers_pub_ = pnh.advertise<visualization_msgs::MarkerArray>("markers", 5);
  image_transport::ImageTransport it(pnh);
  debug_pub_ = it.advertise("debug_image", 1);
  drawer_ = std::thread([this] { drawLoop(); });
}

EstimatePublisher::~EstimatePublisher()
{
  {
    std::lock_guard<std::mutex> lock(debug_mutex_);
    stop_ = true;
  }
  debug_cv_.notify_all();
  drawer_.join();
}

bool EstimatePublisher::debugDue()
{
  if (!debugWatched())
  {
    return false;
  }
  const ros::WallTime now = ros::WallTime::now();
  std::lock_guard<std::mutex> lock(debug_mutex_);
  if (drawing_ || debug_job_ || (now - last_debug_).toSec() < debug_period_s_)
  {
    return false;
  }
  last_debug_ = now;
  return true;
}

void EstimatePublisher::drawLoop()
{
  for (;;)
  {
    std::unique_ptr<DebugJob> job;
    {
      std::unique_lock<std::mutex> lock(debug_mutex_);
      debug_cv_.wait(lock, [this] { return stop_ || debug_job_; });
      if (stop_)
      {
        return;
      }
      job = std::move(debug_job_);
      drawing_ = true;
    }
    try
    {
      publishDebug(*job);
    }
    catch (const std::exception& e)
    {
      ROS_ERROR_THROTTLE(5.0, "debug_image: cannot draw: %s", e.what());
    }
    std::lock_guard<std::mutex> lock(debug_mutex_);
    drawing_ = false;
  }
}

void EstimatePublisher::publishError(const std_msgs::Header& header, const std::string& backend,
                                     const std::string& error)
{
  stereo_ga_pose::Estimate msg;
  msg.header = header;
  msg.valid = false;
  msg.error = error;
  msg.backend = backend;
  for (const ModelOutput& out : outputs_)
  {
    out.estimate_pub.publish(msg);
  }
}

void EstimatePublisher::publish(const std::vector<PoseEstimate>& estimates, const std_msgs::Header& header,
                                const std::vector<std::string>& child_frames, bool publish_tf, const DebugFrame* debug)
{
  const bool markers = markers_pub_.getNumSubscribers() > 0;
  visualization_msgs::MarkerArray arr;
  for (std::size_t i = 0; i < outputs_.size() && i < estimates.size(); ++i)
  {
    const PoseEstimate& e = estimates[i];
    stereo_ga_pose::Estimate msg;
    msg.header = header;
    msg.valid = e.valid;
    msg.tracking = e.tracked;
    msg.fitness = e.fitness;
    msg.generations = e.generations;
    msg.attempts = e.attempts;
    msg.stop = stopReasonName(e.stop);
    msg.compute_ms = e.timing.total_ms;
    msg.classify_ms = e.timing.classify_ms;
    msg.search_ms = e.timing.search_ms;
    msg.refine_ms = e.timing.refine_ms;
    msg.backend = e.backend;
    msg.pose = ros_conversions::toPoseMsg(e.pose);
    if (e.valid)  // no pose, no tf for an invalid estimate: a wrong pose is worse than none
    {
      publishPose(outputs_[i], e, msg.pose, header, child_frames[i], publish_tf);
      if (markers)
      {
        addMarkers(outputs_[i], e, header, &arr);
      }
    }
    outputs_[i].estimate_pub.publish(msg);
  }
  if (!arr.markers.empty())
  {
    markers_pub_.publish(arr);
  }
  if (debug)
  {
    auto job = std::make_unique<DebugJob>();
    job->estimates = estimates;
    job->header = header;
    job->frame = *debug;
    {
      std::lock_guard<std::mutex> lock(debug_mutex_);
      debug_job_ = std::move(job);
    }
    debug_cv_.notify_one();
  }
}

void EstimatePublisher::publishPose(const ModelOutput& out, const PoseEstimate& e, const geometry_msgs::Pose& pose,
                                    const std_msgs::Header& header, const std::string& child_frame, bool publish_tf)
{
  geometry_msgs::PoseStamped ps;
  ps.header = header;
  ps.pose = pose;
  out.pose_pub.publish(ps);
  geometry_msgs::PoseWithCovarianceStamped pc;
  pc.header = header;
  pc.pose.pose = pose;
  for (int i = 0; i < 6; ++i)
  {
    for (int j = 0; j < 6; ++j)
    {
      pc.pose.covariance[i * 6 + j] = e.covariance(i, j);
    }
  }
  out.pose_cov_pub.publish(pc);
  if (publish_tf)
  {
    geometry_msgs::TransformStamped tf;
    tf.header = header;
    tf.child_frame_id = child_frame;
    tf.transform.translation.x = e.pose.t.x();
    tf.transform.translation.y = e.pose.t.y();
    tf.transform.translation.z = e.pose.t.z();
    tf.transform.rotation = pose.orientation;
    tf_.sendTransform(tf);
  }
}

void EstimatePublisher::addMarkers(const ModelOutput& out, const PoseEstimate& e, const std_msgs::Header& header,
                                   visualization_msgs::MarkerArray* arr) const
{
  const ObjectModel& model = out.model;
  for (std::size_t i = 0; i < model.spheres.size(); ++i)
  {
    visualization_msgs::Marker m;
    m.header = header;
    m.ns = outputs_.size() == 1 ? "stereo_ga_pose" : model.frame_id;
    m.id = static_cast<int>(i);
    m.type = visualization_msgs::Marker::SPHERE;
    m.action = visualization_msgs::Marker::ADD;
    const Eigen::Vector3d c = e.pose.apply(model.spheres[i].center);
    m.pose.position.x = c.x();
    m.pose.position.y = c.y();
    m.pose.position.z = c.z();
    m.pose.orientation.w = 1.0;
    m.scale.x = m.scale.y = m.scale.z = 2.0 * model.spheres[i].radius;
    const cv::Vec3b bgr = bgrFromHsv(out.sphere_hue[i], 0.8, 0.9);
    m.color.r = bgr[2] / 255.0f;
    m.color.g = bgr[1] / 255.0f;
    m.color.b = bgr[0] / 255.0f;
    m.color.a = 0.9f;
    m.lifetime = ros::Duration(0.5);
    arr->markers.push_back(m);
  }
}

void EstimatePublisher::publishDebug(const DebugJob& job)
{
  // Left and right side by side, each with the evaluation points the fitness scored there: green where the
  // point agrees with its area (inner hit, outer miss), red where it does not. Drawn straight into the message's
  // buffer: one conversion per image, no further copy.
  const cv::Mat& l = job.frame.left;
  const cv::Mat& r = job.frame.right;
  const bool side_by_side = l.rows == r.rows;
  auto msg = boost::make_shared<sensor_msgs::Image>();
  msg->header = job.header;
  msg->encoding = sensor_msgs::image_encodings::BGR8;
  msg->height = static_cast<std::uint32_t>(l.rows);
  msg->width = static_cast<std::uint32_t>(l.cols + (side_by_side ? r.cols : 0));
  msg->step = msg->width * 3;
  msg->data.resize(static_cast<std::size_t>(msg->step) * msg->height);
  cv::Mat both(l.rows, static_cast<int>(msg->width), CV_8UC3, msg->data.data(), msg->step);
  cv::Mat img[2] = {both(cv::Rect(0, 0, l.cols, l.rows)),
                    side_by_side ? both(cv::Rect(l.cols, 0, r.cols, r.rows)) : cv::Mat()};
  for (int c = 0; c < (side_by_side ? 2 : 1); ++c)
  {
    toBgr(c == 0 ? l : r, job.frame.order, img[c]);
  }
  for (std::size_t i = 0; i < job.estimates.size(); ++i)
  {
    const PoseEstimate& e = job.estimates[i];
    for (const auto& p : e.points)
    {
      if (!p.in_image || p.camera < 0 || p.camera > 1 || img[p.camera].empty())
      {
        continue;
      }
      const cv::Scalar colour = p.hit == p.inner ? cv::Scalar(0, 255, 0) : cv::Scalar(0, 0, 255);
      cv::circle(img[p.camera], cv::Point(p.u, p.v), p.inner ? 1 : 2, colour, p.inner ? cv::FILLED : 1);
    }
    // One line per model (named when there are several).
    const std::string name = job.estimates.size() == 1 ? "" : outputs_[i].model.frame_id + ": ";
    char text[192];
    std::snprintf(text, sizeof text, "%sfitness %.3f %s%s", name.c_str(), e.fitness, e.valid ? "valid" : "NOT VALID",
                  e.tracked ? " (tracking)" : "");
    cv::putText(img[0], text, cv::Point(8, 20 + 22 * static_cast<int>(i)), cv::FONT_HERSHEY_SIMPLEX, 0.6,
                cv::Scalar(255, 255, 255), 2);
  }
  debug_pub_.publish(msg);
}

}  // namespace stereo_ga_pose
