// stereo_ga_pose/NodeBenchNodelet: node_bench's load from inside the estimator's nodelet manager. Frames go to
// the estimator by pointer (no serialization, no copy); a frame's message is sent again only once nothing
// else holds it. The bench's own callbacks run on their own queue and thread, so the estimator's work never
// delays a pose's arrival time. When done it logs the report, publishes it latched on ~report
// (std_msgs/String, YAML), writes it to ~report_file when set, and with ~shutdown_when_done ends the manager.
#include <nodelet/nodelet.h>
#include <ros/callback_queue.h>
#include <std_msgs/String.h>

#include <memory>
#include <pluginlib/class_list_macros.hpp>
#include <thread>

#include "bench_driver.h"

namespace stereo_ga_pose
{
class NodeBenchNodelet : public nodelet::Nodelet
{
 public:
  ~NodeBenchNodelet() override
  {
    if (worker_.joinable())
    {
      worker_.join();
    }
    if (spinner_)
    {
      spinner_->stop();
    }
  }

 private:
  void onInit() override
  {
    ros::NodeHandle nh = getNodeHandle(), pnh = getPrivateNodeHandle();
    nh.setCallbackQueue(&queue_);
    report_pub_ = pnh.advertise<std_msgs::String>("report", 1, true);
    const std::string report_file = pnh.param<std::string>("report_file", "");
    const bool shutdown = pnh.param("shutdown_when_done", false);
    BenchDriver::Options options;
    try
    {
      options = BenchDriver::Options::fromParams(pnh);
    }
    catch (const std::exception& e)
    {
      NODELET_ERROR("%s: %s; not sending", getName().c_str(), e.what());
      publish(std::string("error: \"") + e.what() + "\"\n", report_file);
      return;
    }
    spinner_ = std::make_unique<ros::AsyncSpinner>(1, &queue_);
    spinner_->start();
    // onInit returns at once: the manager goes on loading (the estimator, typically) while this renders.
    worker_ = std::thread(
        [this, nh, options, report_file, shutdown]
        {
          BenchDriver bench(nh, options, true);
          bench.run();
          publish(bench.report(), report_file);
          if (shutdown)
          {
            ros::requestShutdown();
          }
        });
  }

  void publish(const std::string& report, const std::string& file)
  {
    NODELET_INFO("%s:\n%s", getName().c_str(), report.c_str());
    std_msgs::String msg;
    msg.data = report;
    report_pub_.publish(msg);
    if (!file.empty() && !BenchDriver::writeReport(file, report))
    {
      NODELET_ERROR("%s: cannot write ~report_file '%s'", getName().c_str(), file.c_str());
    }
  }

  ros::CallbackQueue queue_;
  std::unique_ptr<ros::AsyncSpinner> spinner_;
  ros::Publisher report_pub_;
  std::thread worker_;
};
}  // namespace stereo_ga_pose

PLUGINLIB_EXPORT_CLASS(stereo_ga_pose::NodeBenchNodelet, nodelet::Nodelet)
