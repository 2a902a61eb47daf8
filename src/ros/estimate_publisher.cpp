#include "estimate_publisher.h"

#include <cv_bridge/cv_bridge.h>
#include <geometry_msgs/PoseStamped.h>
#include <geometry_msgs/PoseWithCovarianceStamped.h>
#include <geometry_msgs/TransformStamped.h>
#include <sensor_msgs/image_encodings.h>
#include <visualization_msgs/MarkerArray.h>

#include <opencv2/imgproc.hpp>

#include "stereo_ga_pose/Estimate.h"
#include "stereo_ga_pose/core/color.h"
#include "stereo_ga_pose/ros/conversions.h"

namespace stereo_ga_pose
{
namespace
{
cv::Mat toBgr(const cv::Mat& img, PixelOrder order)
{
  cv::Mat out;
  switch (order)
  {
    case PixelOrder::BGR:
      out = img.clone();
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
  return out;
}
}  // namespace

EstimatePublisher::EstimatePublisher(ros::NodeHandle& pnh, const ObjectModel& model) : model_(model)
{
  for (const auto& s : model_.spheres)
  {
    sphere_hue_.push_back(model_.colors[s.color].hueCentreDeg());
  }
  pose_pub_ = pnh.advertise<geometry_msgs::PoseStamped>("pose", 5);
  pose_cov_pub_ = pnh.advertise<geometry_msgs::PoseWithCovarianceStamped>("pose_with_covariance", 5);
  estimate_pub_ = pnh.advertise<stereo_ga_pose::Estimate>("estimate", 5);
  markers_pub_ = pnh.advertise<visualization_msgs::MarkerArray>("markers", 5);
  image_transport::ImageTransport it(pnh);
  debug_pub_ = it.advertise("debug_image", 1);
}

void EstimatePublisher::publishError(const std_msgs::Header& header, const std::string& backend,
                                     const std::string& error)
{
  stereo_ga_pose::Estimate msg;
  msg.header = header;
  msg.valid = false;
  msg.error = error;
  msg.backend = backend;
  estimate_pub_.publish(msg);
}

void EstimatePublisher::publish(const PoseEstimate& e, const std_msgs::Header& header, const std::string& child_frame,
                                bool publish_tf, const cv::Mat& left, const cv::Mat& right, PixelOrder order)
{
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
  estimate_pub_.publish(msg);
  if (wantsDebug())
  {
    publishDebug(e, header, left, right, order);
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
  if (publish_tf)
  {
    geometry_msgs::TransformStamped tf;
    tf.header = header;
    tf.child_frame_id = child_frame;
    tf.transform.translation.x = e.pose.t.x();
    tf.transform.translation.y = e.pose.t.y();
    tf.transform.translation.z = e.pose.t.z();
    tf.transform.rotation = msg.pose.orientation;
    tf_.sendTransform(tf);
  }
  if (markers_pub_.getNumSubscribers() == 0)
  {
    return;
  }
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

void EstimatePublisher::publishDebug(const PoseEstimate& e, const std_msgs::Header& header, const cv::Mat& left,
                                     const cv::Mat& right, PixelOrder order)
{
  // Left and right side by side, each with the evaluation points the fitness scored there: green where the
  // point agrees with its area (inner hit, outer miss), red where it does not.
  cv::Mat img[2] = {toBgr(left, order), toBgr(right, order)};
  for (const auto& p : e.points)
  {
    if (!p.in_image || p.camera < 0 || p.camera > 1)
    {
      continue;
    }
    const cv::Scalar colour = p.hit == p.inner ? cv::Scalar(0, 255, 0) : cv::Scalar(0, 0, 255);
    cv::circle(img[p.camera], cv::Point(p.u, p.v), p.inner ? 1 : 2, colour, p.inner ? cv::FILLED : 1);
  }
  char text[128];
  std::snprintf(text, sizeof text, "fitness %.3f %s%s", e.fitness, e.valid ? "valid" : "NOT VALID",
                e.tracked ? " (tracking)" : "");
  cv::putText(img[0], text, cv::Point(8, 20), cv::FONT_HERSHEY_SIMPLEX, 0.6, cv::Scalar(255, 255, 255), 2);
  cv::Mat both;
  if (img[0].rows == img[1].rows)
  {
    cv::hconcat(img[0], img[1], both);
  }
  else
  {
    both = img[0];
  }
  debug_pub_.publish(cv_bridge::CvImage(header, sensor_msgs::image_encodings::BGR8, both).toImageMsg());
}

}  // namespace stereo_ga_pose
