// Host-build stand-in for Xilinx's hls_stream.h (not in Debian): an unbounded FIFO with the same read/write
// interface, so the kernel compiles with g++ and runs as Vitis HLS C simulation would. Never used by v++.
#pragma once

#include <deque>
#include <stdexcept>

namespace hls
{
template <typename T>
class stream
{
 public:
  stream() = default;
  explicit stream(const char*) {}
  void write(const T& v) { q_.push_back(v); }
  T read()
  {
    if (q_.empty())
    {
      throw std::runtime_error("hls::stream read from an empty stream (a dataflow stage read too much)");
    }
    T v = q_.front();
    q_.pop_front();
    return v;
  }
  bool empty() const { return q_.empty(); }
  std::size_t size() const { return q_.size(); }

 private:
  std::deque<T> q_;
};
}  // namespace hls
