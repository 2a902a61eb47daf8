// make_sample_bag: renders the default marker moving at 30 Hz and writes a rosbag like a real stereo camera
// would: JPEG compressed images (rectified, or raw from the verged rig), camera_info, and the ground truth on
// /ground_truth/pose (the left camera's optical frame).
#include <geometry_msgs/PoseStamped.h>
#include <rosbag/bag.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/CompressedImage.h>

#include <CLI/CLI.hpp>
#include <iostream>
#include <opencv2/imgcodecs.hpp>

#include "stereo_ga_pose/core/data_paths.h"
#include "stereo_ga_pose/render/stereo_renderer.h"
#include "stereo_ga_pose/ros/conversions.h"

using namespace stereo_ga_pose;

int main(int argc, char** argv)
{
  CLI::App app{"Write the sample stereo bag of the default marker (compressed images, camera_info, ground truth)."};
  std::string model_path, out = "sample.bag";
  std::string ns = "/stereo", frame = "stereo_left_optical";
  int frames = 90, quality = 85;
  double fps = 30.0;
  std::uint64_t seed = 4;
  RenderOptions ro;
  ro.noise_sigma = 1.5;
  app.add_option("--model", model_path, "object model YAML (default: the package's config/model_4ball.yaml)");
  app.add_option("--out", out, "bag file to write")->capture_default_str();
  app.add_option("--frames", frames, "stereo pairs")->capture_default_str();
  app.add_option("--fps", fps, "frame rate")->capture_default_str();
  app.add_option("--seed", seed, "motion seed")->capture_default_str();
  app.add_option("--jpeg-quality", quality, "JPEG quality")->capture_default_str();
  app.add_option("--namespace", ns, "camera namespace")->capture_default_str();
  app.add_option("--frame-id", frame, "left optical frame")->capture_default_str();
  std::string rig = "ideal";
  app.add_option("--rig", rig,
                 "ideal: rectified images on image_rect_color; verged: the toed-in, distorted rig's raw images on "
                 "image_raw with the full K, D, R, P (as a driver and a stereo calibration give them)")
      ->check(CLI::IsMember({"ideal", "verged"}))
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  if (rig == "verged")
  {
    ro = RenderOptions::verged(ro);
  }
  const std::string image_topic = rig == "verged" ? "image_raw" : "image_rect_color";
  try
  {
    const ObjectModel model =
        ObjectModel::loadFile(model_path.empty() ? packageDataFile("config/model_4ball.yaml") : model_path);
    const StereoRenderer renderer(model, ro);
    const std::vector<Pose> poses = renderer.movingSequence(frames, fps, seed);
    rosbag::Bag bag(out, rosbag::bagmode::Write);
    const ros::Time t0(1700000000, 0);
    std::mt19937_64 rng(seed);
    for (int i = 0; i < frames; ++i)
    {
      std_msgs::Header h;
      h.seq = i;
      h.stamp = t0 + ros::Duration(i / fps);
      h.frame_id = frame;
      cv::Mat l, r;
      renderer.render(poses[i], SceneExtras(), seed * 1000 + i, &l, &r);
      const cv::Mat* imgs[2] = {&l, &r};
      const char* side[2] = {"left", "right"};
      const CameraCalibration* cal[2] = {&renderer.left(), &renderer.right()};
      for (int c = 0; c < 2; ++c)
      {
        sensor_msgs::CompressedImage ci;
        ci.header = h;
        if (c == 1)
        {
          ci.header.frame_id = "stereo_right_optical";
        }
        ci.format = "bgr8; jpeg compressed bgr8";
        cv::imencode(".jpg", *imgs[c], ci.data, {cv::IMWRITE_JPEG_QUALITY, quality});
        bag.write(ns + "/" + side[c] + "/" + image_topic + "/compressed", h.stamp, ci);
        sensor_msgs::CameraInfo info = ros_conversions::toCameraInfo(*cal[c]);
        info.header = ci.header;
        bag.write(ns + "/" + side[c] + "/camera_info", h.stamp, info);
      }
      geometry_msgs::PoseStamped gt;
      gt.header = h;
      gt.pose = ros_conversions::toPoseMsg(poses[i]);
      bag.write("/ground_truth/pose", h.stamp, gt);
    }
    bag.close();
    std::cerr << "make_sample_bag: wrote " << frames << " stereo pairs at " << fps << " Hz to " << out << std::endl;
  }
  catch (const std::exception& e)
  {
    std::cerr << "make_sample_bag: error: " << e.what() << std::endl;
    return 2;
  }
  return 0;
}
