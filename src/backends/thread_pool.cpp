#include "stereo_ga_pose/backends/thread_pool.h"

#include <algorithm>

namespace stereo_ga_pose
{
ThreadPool::ThreadPool(int threads)
{
  if (threads <= 0)
  {
    threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  }
  for (int i = 1; i < threads; ++i)
  {
    workers_.emplace_back([this] { workerLoop(); });
  }
}

ThreadPool::~ThreadPool()
{
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  start_cv_.notify_all();
  for (auto& t : workers_)
  {
    t.join();
  }
}

void ThreadPool::runChunks()
{
  for (;;)
  {
    const std::size_t c = next_.fetch_add(1);
    if (c >= chunks_)
    {
      return;
    }
    const std::size_t b = c * chunk_;
    (*job_)(b, std::min(n_, b + chunk_));
  }
}

void ThreadPool::workerLoop()
{
  std::uint64_t seen = 0;
  for (;;)
  {
    {
      std::unique_lock<std::mutex> lock(mutex_);
      start_cv_.wait(lock, [&] { return stop_ || generation_ != seen; });
      if (stop_)
      {
        return;
      }
      seen = generation_;
    }
    runChunks();
    {
      std::lock_guard<std::mutex> lock(mutex_);
      ++finished_;
    }
    done_cv_.notify_one();
  }
}

void ThreadPool::parallelFor(std::size_t n, const std::function<void(std::size_t, std::size_t)>& f)
{
  if (n == 0)
  {
    return;
  }
  if (workers_.empty() || n < 2)
  {
    f(0, n);
    return;
  }
  {
    std::lock_guard<std::mutex> lock(mutex_);
    job_ = &f;
    n_ = n;
    chunks_ = std::min<std::size_t>(n, static_cast<std::size_t>(size()));
    chunk_ = (n + chunks_ - 1) / chunks_;
    chunks_ = (n + chunk_ - 1) / chunk_;
    next_ = 0;
    finished_ = 0;
    ++generation_;
  }
  start_cv_.notify_all();
  runChunks();
  std::unique_lock<std::mutex> lock(mutex_);
  done_cv_.wait(lock, [&] { return finished_ == workers_.size(); });
  job_ = nullptr;
}

}  // namespace stereo_ga_pose
