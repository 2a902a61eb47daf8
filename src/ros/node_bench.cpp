// node_bench: publishes rendered 640x480 stereo pairs (raw, stamped now) to a running stereo_ga_pose at a
// given rate and reports what came back: poses per second, drops, and the latency from publication to pose
// receipt (median, p99). Run against the node with tracking on, as on a robot. The same load, sent by
// pointer from inside the estimator's nodelet manager, is the stereo_ga_pose/NodeBenchNodelet
// (launch/node_bench.launch in_manager:=true).
// Soak mode (`_soak_frames:=N`): N frames at the rate with `_malformed_fraction` of them malformed (mono8,
// size mismatch, a height*step that wraps 32 bits, NaN fx, truncated data, in turn); prints the delivered and
// processed fractions, the errors the node reported, and the node's RSS and thread count at start, middle and
// end (read from /proc through the node's getPid). `_debug_subscriber:=true` also subscribes to ~debug_image;
// `_report_file:=PATH` also writes the report there.
#include <cstdio>
#include <stdexcept>

#include "bench_driver.h"

int main(int argc, char** argv)
{
  ros::init(argc, argv, "node_bench");
  ros::NodeHandle nh, pnh("~");
  try
  {
    stereo_ga_pose::BenchDriver bench(nh, stereo_ga_pose::BenchDriver::Options::fromParams(pnh), false);
    ros::AsyncSpinner spinner(1);
    spinner.start();
    const std::string report_file = pnh.param<std::string>("report_file", "");
    bench.run();
    const std::string report = bench.report();
    std::fputs(report.c_str(), stdout);
    if (!report_file.empty() && !stereo_ga_pose::BenchDriver::writeReport(report_file, report))
    {
      std::fprintf(stderr, "node_bench: cannot write ~report_file '%s'\n", report_file.c_str());
      return 2;
    }
  }
  catch (const std::exception& e)
  {
    std::fprintf(stderr, "node_bench: %s\n", e.what());
    return 2;
  }
  return 0;
}
