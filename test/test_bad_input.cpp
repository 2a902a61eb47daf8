// Bad input (rostest), one case each: mono8, image size differing from camera_info, fx = 0, fx = NaN,
// missing right P, unsynchronized stamps, a model file that does not exist. For each: no crash, no pose,
// a specific message, diagnostics ERROR or WARN; and the node recovers when good input returns.
#include <diagnostic_msgs/DiagnosticStatus.h>
#include <geometry_msgs/PoseStamped.h>
#include <gtest/gtest.h>

#include <limits>
#include <opencv2/imgproc.hpp>

#include "ros_test_util.h"
#include "stereo_ga_pose/Estimate.h"

using namespace stereo_ga_pose;
using namespace stereo_ga_pose::rostest_util;
using Edit =
    std::function<void(sensor_msgs::Image&, sensor_msgs::CameraInfo&, sensor_msgs::Image&, sensor_msgs::CameraInfo&)>;

namespace
{
class BadInput : public ::testing::Test
{
 protected:
  static void SetUpTestSuite() { frames_ = new Frames(2); }
  static void TearDownTestSuite() { delete frames_; }

  void SetUp() override
  {
    pose_sub_ = nh_.subscribe<geometry_msgs::PoseStamped>(
        "/sgp/pose", 20, [this](const geometry_msgs::PoseStampedConstPtr&) { ++poses_; });
    est_sub_ = nh_.subscribe<stereo_ga_pose::Estimate>(
        "/sgp/estimate", 20, [this](const stereo_ga_pose::EstimateConstPtr& e) { last_error_ = e->error; });
    ASSERT_TRUE(spinUntil([&] { return pub_.connected(); }, 20.0));
  }

  /// Feeds frames (edited by `edit`, right stamps shifted by `right_offset`) for `seconds`.
  void feed(const Edit& edit, double seconds, double right_offset = 0.0)
  {
    ros::WallTime next = ros::WallTime::now();
    int k = 0;
    spinUntil(
        [&]
        {
          if (ros::WallTime::now() >= next)
          {
            const int i = k++ % 2;
            const ros::Time t = ros::Time::now();
            pub_.publish(frames_->left[i], frames_->right[i], frames_->renderer.left(), frames_->renderer.right(), t,
                         [&](sensor_msgs::Image& l, sensor_msgs::CameraInfo& li, sensor_msgs::Image& r,
                             sensor_msgs::CameraInfo& ri)
                         {
                           if (edit)
                           {
                             edit(l, li, r, ri);
                           }
                           r.header.stamp += ros::Duration(right_offset);
                           ri.header.stamp += ros::Duration(right_offset);
                         });
            next = ros::WallTime::now() + ros::WallDuration(0.1);
          }
          return false;
        },
        seconds);
  }

  /// The bad case: no pose while it lasts, the message names the problem, diagnostics at least `level`;
  /// then good input gives poses again.
  /// Returns what the node said.
  std::string expectRejected(const Edit& edit, const std::string& needle, std::uint8_t level, double right_offset = 0.0)
  {
    feed(nullptr, 0.5);  // settle: poses flow
    diag_.clear();
    last_error_.clear();
    feed(edit, 0.4, right_offset);  // let in-flight good frames drain
    poses_ = 0;
    feed(edit, 2.5, right_offset);
    EXPECT_EQ(poses_, 0) << "a pose was published from bad input (" << needle << ")";
    const auto* st = diag_.find("sgp: pose estimation");
    EXPECT_NE(st, nullptr) << "no diagnostics";
    if (!st)
    {
      return "";
    }
    EXPECT_GE(st->level, level) << st->message;
    const std::string said = last_error_.empty() ? st->message : last_error_;
    std::string diagnosed = st->message;
    for (const auto& kv : st->values)
    {
      diagnosed += "\n" + kv.key + ": " + kv.value;
    }
    EXPECT_NE(said.find(needle), std::string::npos) << "message '" << said << "' lacks '" << needle << "'";
    poses_ = 0;
    feed(nullptr, 3.0);
    EXPECT_GT(poses_, 0) << "the node did not recover when good input returned";
    return said + "\n" + diagnosed;
  }

  ros::NodeHandle nh_;
  StereoPublisher pub_{nh_, "/bad"};
  DiagnosticsWatcher diag_{nh_};
  ros::Subscriber pose_sub_, est_sub_;
  int poses_ = 0;
  std::string last_error_;
  static Frames* frames_;
};
Frames* BadInput::frames_ = nullptr;
constexpr std::uint8_t kWarn = diagnostic_msgs::DiagnosticStatus::WARN;
constexpr std::uint8_t kError = diagnostic_msgs::DiagnosticStatus::ERROR;
}  // namespace

TEST_F(BadInput, Mono8Image)
{
  expectRejected(
      [](sensor_msgs::Image& l, sensor_msgs::CameraInfo&, sensor_msgs::Image&, sensor_msgs::CameraInfo&)
      {
        cv::Mat grey;
        cv::cvtColor(cv_bridge::toCvCopy(l, "bgr8")->image, grey, cv::COLOR_BGR2GRAY);
        l = *cv_bridge::CvImage(l.header, "mono8", grey).toImageMsg();
      },
      "mono8", kError);
}

TEST_F(BadInput, ImageSizeDiffersFromCameraInfo)
{
  expectRejected(
      [](sensor_msgs::Image&, sensor_msgs::CameraInfo& li, sensor_msgs::Image&, sensor_msgs::CameraInfo& ri)
      {
        li.width = ri.width = 320;
        li.height = ri.height = 240;
      },
      "calibration says 320x240", kError);
}

TEST_F(BadInput, AMegabyteDistortionModelIsQuotedClipped)
{
  const std::string said =
      expectRejected([](sensor_msgs::Image&, sensor_msgs::CameraInfo& li, sensor_msgs::Image&, sensor_msgs::CameraInfo&)
                     { li.distortion_model = std::string(1000000, 'x'); },
                     "[1000000 chars]", kError);
  EXPECT_LT(said.size(), 3000u) << "the error or the diagnostics quote the whole field";
}

TEST_F(BadInput, ZeroFx)
{
  expectRejected([](sensor_msgs::Image&, sensor_msgs::CameraInfo& li, sensor_msgs::Image&, sensor_msgs::CameraInfo&)
                 { li.P[0] = 0.0; },
                 "fx and fy must be positive", kError);
}

// The cross-camera checks blame the camera whose matrix is wrong, not always the right one.
TEST_F(BadInput, ALeftPWithATranslationIsBlamedOnTheLeftCameraInfo)
{
  const std::string said =
      expectRejected([](sensor_msgs::Image&, sensor_msgs::CameraInfo& li, sensor_msgs::Image&, sensor_msgs::CameraInfo&)
                     { li.P[3] = -50.0; },
                     "/bad/left/camera_info: projection_matrix translation column must be zero", kError);
  EXPECT_EQ(said.find("right/camera_info"), std::string::npos) << said;
}

// K and P are checked against each other, so an all-zero K (an uncalibrated camera_info) is refused.
TEST_F(BadInput, AnAllZeroKIsRefused)
{
  expectRejected([](sensor_msgs::Image&, sensor_msgs::CameraInfo&, sensor_msgs::Image&, sensor_msgs::CameraInfo& ri)
                 { ri.K.fill(0.0); },
                 "/bad/right/camera_info: camera_matrix (K) fx and fy must be positive", kError);
}

TEST_F(BadInput, NanFx)
{
  expectRejected([](sensor_msgs::Image&, sensor_msgs::CameraInfo&, sensor_msgs::Image&, sensor_msgs::CameraInfo& ri)
                 { ri.P[0] = std::numeric_limits<double>::quiet_NaN(); },
                 "not finite", kError);
}

TEST_F(BadInput, MissingRightP)
{
  expectRejected([](sensor_msgs::Image&, sensor_msgs::CameraInfo&, sensor_msgs::Image&, sensor_msgs::CameraInfo& ri)
                 { ri.P.fill(0.0); },
                 "/bad/right/camera_info: missing field 'projection_matrix'", kError);
}

// A frame whose height * step wraps in 32 bits (16384 * 262208 = 2^32 + 2^20) over 1 MiB of data: cv_bridge's
// own check passes, so the node must check the sizes itself before converting (it used to crash here).
TEST_F(BadInput, CraftedSizeThatWraps32Bits)
{
  expectRejected(
      [](sensor_msgs::Image& l, sensor_msgs::CameraInfo& li, sensor_msgs::Image&, sensor_msgs::CameraInfo&)
      {
        l.height = 16384;
        l.width = 87402;
        l.step = 262208;
        l.data.assign(1u << 20, 0);
        li.height = l.height;
        li.width = l.width;
      },
      "height*step", kError);
}

TEST_F(BadInput, StepBelowTheRowSize)
{
  expectRejected([](sensor_msgs::Image& l, sensor_msgs::CameraInfo&, sensor_msgs::Image&, sensor_msgs::CameraInfo&)
                 { l.step = l.width; },
                 "/bad/left/image_rect_color: step", kError);
}

TEST_F(BadInput, UnsynchronizedStamps) { expectRejected(nullptr, "never synchronize", kWarn, 0.007); }

TEST_F(BadInput, ModelFileThatDoesNotExist)
{
  int poses = 0;
  ros::Subscriber s = nh_.subscribe<geometry_msgs::PoseStamped>(
      "/nomodel/pose", 5, [&](const geometry_msgs::PoseStampedConstPtr&) { ++poses; });
  diag_.clear();
  feed(nullptr, 3.0);
  const auto* st = diag_.find("nomodel: pose estimation");
  ASSERT_NE(st, nullptr) << "the node must stay up and report";
  EXPECT_EQ(st->level, kError);
  EXPECT_NE(st->message.find("/nonexistent/model.yaml"), std::string::npos) << st->message;
  EXPECT_EQ(poses, 0);
}

int main(int argc, char** argv)
{
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "test_bad_input");
  ros::NodeHandle nh;
  return RUN_ALL_TESTS();
}
