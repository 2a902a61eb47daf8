// A persistent pool of worker threads for splitting one population's scoring across cores: threads are
// created once, and each call hands out chunks of an index range, the calling thread taking part.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace stereo_ga_pose
{
class ThreadPool
{
 public:
  /// `threads` counts the caller: 1 runs everything inline; 0 means std::thread::hardware_concurrency().
  explicit ThreadPool(int threads);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  int size() const { return static_cast<int>(workers_.size()) + 1; }

  /// Calls f(begin, end) on disjoint chunks covering [0, n), about `size()` of them; returns when all ran.
  void parallelFor(std::size_t n, const std::function<void(std::size_t, std::size_t)>& f);

 private:
  void workerLoop();
  void runChunks();

  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable start_cv_, done_cv_;
  std::uint64_t generation_ = 0;
  bool stop_ = false;
  const std::function<void(std::size_t, std::size_t)>* job_ = nullptr;
  std::size_t n_ = 0, chunk_ = 0, chunks_ = 0;
  std::atomic<std::size_t> next_{0};
  std::size_t finished_ = 0;
};

}  // namespace stereo_ga_pose
