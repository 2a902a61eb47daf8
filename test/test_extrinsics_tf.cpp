// Raw input with `extrinsics: tf` against a running node (rostest): a verged head whose right camera turns
// from -0.8 to -3 degrees between frames, told only through tf (the camera_info keeps the old R and P); a
// transform that tf does not have; and both images in the same frame. Poses must follow the turn; the bad
// cases publish no pose, name the problem and put diagnostics at ERROR, and the node recovers after them.
#include <diagnostic_msgs/DiagnosticStatus.h>
#include <geometry_msgs/PoseStamped.h>
#include <geometry_msgs/TransformStamped.h>
#include <gtest/gtest.h>
#include <tf2_ros/transform_broadcaster.h>

#include "ros_test_util.h"
#include "stereo_ga_pose/Estimate.h"

using namespace stereo_ga_pose;
using namespace stereo_ga_pose::rostest_util;

namespace
{
constexpr char kLeft[] = "tfrig_left_optical";
constexpr char kRight[] = "tfrig_right_optical";

struct Head
{
  std::unique_ptr<StereoRenderer> renderer;
  cv::Mat left, right;
};

class ExtrinsicsTf : public ::testing::Test
{
 protected:
  static void SetUpTestSuite()
  {
    model_ =
        new ObjectModel(ObjectModel::loadFile(ros::package::getPath("stereo_ga_pose") + "/config/model_4ball.yaml"));
    truth_ = new Pose();
    truth_->t = Eigen::Vector3d(0.03, -0.02, 0.7);
    truth_->q = Eigen::Quaterniond(Eigen::AngleAxisd(0.4, Eigen::Vector3d(0.3, 1.0, 0.2).normalized()));
    for (int i = 0; i < 2; ++i)
    {
      RenderOptions o = RenderOptions::verged();
      o.cameras[1].yaw_deg = i == 0 ? -0.8 : -3.0;
      heads_[i].renderer = std::make_unique<StereoRenderer>(*model_, o);
      heads_[i].renderer->render(*truth_, SceneExtras(), 3, &heads_[i].left, &heads_[i].right);
    }
  }
  static void TearDownTestSuite()
  {
    delete model_;
    delete truth_;
    for (auto& h : heads_)
    {
      h.renderer.reset();
    }
  }

  void SetUp() override
  {
    pose_sub_ = nh_.subscribe<geometry_msgs::PoseStamped>("/stereo_ga_pose/pose", 20,
                                                          [this](const geometry_msgs::PoseStampedConstPtr& m)
                                                          {
                                                            ++poses_;
                                                            const auto& q = m->pose.orientation;
                                                            const auto& p = m->pose.position;
                                                            last_pose_.t = Eigen::Vector3d(p.x, p.y, p.z);
                                                            last_pose_.q = Eigen::Quaterniond(q.w, q.x, q.y, q.z);
                                                          });
    est_sub_ = nh_.subscribe<stereo_ga_pose::Estimate>(
        "/stereo_ga_pose/estimate", 20, [this](const stereo_ga_pose::EstimateConstPtr& e) { last_error_ = e->error; });
    ASSERT_TRUE(spinUntil([&] { return pub_.connected(); }, 20.0));
  }

  /// Frames of head `h` for `seconds`, its true left-to-right transform on tf unless `publish_tf` is false,
  /// the right image in `right_frame`; the camera_info always the first head's (its R and P are stale).
  void feed(int h, double seconds, bool publish_tf = true, const std::string& right_frame = kRight)
  {
    ros::WallTime next = ros::WallTime::now();
    spinUntil(
        [&]
        {
          if (ros::WallTime::now() >= next)
          {
            const ros::Time t = ros::Time::now();
            if (publish_tf)
            {
              const RigExtrinsics& e = heads_[h].renderer->rig().extrinsics();
              geometry_msgs::TransformStamped tf;
              tf.header.stamp = t;
              tf.header.frame_id = kRight;  // p_right = R p_left + t: the left frame's pose in the right one
              tf.child_frame_id = kLeft;
              const Eigen::Quaterniond q(e.R);
              tf.transform.rotation.x = q.x();
              tf.transform.rotation.y = q.y();
              tf.transform.rotation.z = q.z();
              tf.transform.rotation.w = q.w();
              tf.transform.translation.x = e.t.x();
              tf.transform.translation.y = e.t.y();
              tf.transform.translation.z = e.t.z();
              if (tamper_)
              {
                tamper_(tf);
              }
              tf_.sendTransform(tf);
            }
            pub_.publish(heads_[h].left, heads_[h].right, heads_[0].renderer->left(), heads_[0].renderer->right(), t,
                         [&](sensor_msgs::Image& l, sensor_msgs::CameraInfo& li, sensor_msgs::Image& r,
                             sensor_msgs::CameraInfo& ri)
                         {
                           l.header.frame_id = li.header.frame_id = kLeft;
                           r.header.frame_id = ri.header.frame_id = right_frame;
                         });
            next = ros::WallTime::now() + ros::WallDuration(0.1);
          }
          return false;
        },
        seconds);
  }

  void expectPoseNearTruth(const char* what)
  {
    ASSERT_GT(poses_, 0) << what << ": no pose";
    EXPECT_LT((last_pose_.t - truth_->t).norm(), 0.010) << what;
    EXPECT_LT(rotationDistance(last_pose_.q, truth_->q) * 180.0 / M_PI, 5.0) << what;
  }

  std::string expectRejected(bool publish_tf, const std::string& right_frame, const std::string& needle,
                             std::function<void(geometry_msgs::TransformStamped&)> tamper = nullptr)
  {
    feed(0, 0.5);
    diag_.clear();
    last_error_.clear();
    tamper_ = tamper;
    feed(0, 0.4, publish_tf, right_frame);  // let in-flight good frames drain
    poses_ = 0;
    feed(0, 2.5, publish_tf, right_frame);
    tamper_ = nullptr;
    EXPECT_EQ(poses_, 0) << "a pose was published from bad input (" << needle << ")";
    const auto* st = diag_.find("stereo_ga_pose: pose estimation");
    EXPECT_NE(st, nullptr) << "no diagnostics";
    if (!st)
    {
      return "";
    }
    EXPECT_GE(st->level, diagnostic_msgs::DiagnosticStatus::ERROR) << st->message;
    const std::string said = last_error_.empty() ? st->message : last_error_;
    EXPECT_NE(said.find(needle), std::string::npos) << "message '" << said << "' lacks '" << needle << "'";
    poses_ = 0;
    feed(0, 2.0);
    EXPECT_GT(poses_, 0) << "the node did not recover when good input returned";
    return said;
  }

  ros::NodeHandle nh_;
  StereoPublisher pub_{nh_, "/tfrig", "image_raw"};
  tf2_ros::TransformBroadcaster tf_;
  DiagnosticsWatcher diag_{nh_};
  ros::Subscriber pose_sub_, est_sub_;
  int poses_ = 0;
  Pose last_pose_;
  std::string last_error_;
  std::function<void(geometry_msgs::TransformStamped&)> tamper_;
  static ObjectModel* model_;
  static Pose* truth_;
  static Head heads_[2];
};
ObjectModel* ExtrinsicsTf::model_ = nullptr;
Pose* ExtrinsicsTf::truth_ = nullptr;
Head ExtrinsicsTf::heads_[2];
}  // namespace

TEST_F(ExtrinsicsTf, TurningHeadFollowsTf)
{
  feed(0, 1.5);
  expectPoseNearTruth("right camera at -0.8 deg");
  poses_ = 0;
  feed(1, 0.4);  // in-flight frames of the first head drain
  poses_ = 0;
  feed(1, 1.5);
  expectPoseNearTruth("right camera turned to -3 deg, only tf says so");
}

TEST_F(ExtrinsicsTf, MissingTransform) { expectRejected(true, "tfrig_right_unknown", "no transform"); }

TEST_F(ExtrinsicsTf, SameFrameOnBothImages) { expectRejected(true, kLeft, "different optical frames"); }

// A bad transform on tf is blamed on tf (with both frames), never on a camera_info; 1e300 m is not "a zero
// baseline".
TEST_F(ExtrinsicsTf, AnAbsurdTranslationIsBlamedOnTf)
{
  const std::string said =
      expectRejected(true, kRight, "must be finite and at most 1000 m",
                     [](geometry_msgs::TransformStamped& t) { t.transform.translation.x = 1e300; });
  EXPECT_NE(said.find("tf from '" + std::string(kLeft) + "' to '" + std::string(kRight) + "'"), std::string::npos)
      << said;
  EXPECT_EQ(said.find("camera_info"), std::string::npos) << said;
  EXPECT_EQ(said.find("baseline"), std::string::npos) << said;
}

TEST_F(ExtrinsicsTf, AZeroBaselineIsBlamedOnTf)
{
  const std::string said =
      expectRejected(true, kRight, "baseline",
                     [](geometry_msgs::TransformStamped& t)
                     { t.transform.translation.x = t.transform.translation.y = t.transform.translation.z = 0.0; });
  EXPECT_NE(said.find("extrinsics: tf from"), std::string::npos) << said;
  EXPECT_EQ(said.find("camera_info"), std::string::npos) << said;
}

int main(int argc, char** argv)
{
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "test_extrinsics_tf");
  ros::NodeHandle nh;
  return RUN_ALL_TESTS();
}
