#include "colour_pieces.h"

#include <algorithm>
#include <cstring>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace stereo_ga_pose
{
namespace detail
{
namespace
{
// Pixels [x0, x1) of row y.
struct Run
{
  int y, x0, x1;
};

int findRoot(std::vector<int>& parent, int i)
{
  while (parent[static_cast<std::size_t>(i)] != i)
  {
    parent[static_cast<std::size_t>(i)] = parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(i)])];
    i = parent[static_cast<std::size_t>(i)];
  }
  return i;
}

// One row's pixels carrying any bit of each of `colours`, as bits of 64-bit words (bit x % 64 of word c * nw + x / 64:
// pixel x has colour c), from one pass over the row; false where it has none of them. Eight label bytes at a time:
// a zero word (most of a label image) costs one test; otherwise each byte is folded to its low bit (any of the
// colour's bits set) and the eight low bits gathered into one byte by a multiply (the eight products land on
// distinct bits of the top byte).
bool rowMasks(const std::uint8_t* row, int cols, const std::vector<std::uint8_t>& colours, std::uint64_t* words)
{
  constexpr std::uint64_t kLow = 0x0101010101010101ULL, kGather = 0x0102040810204080ULL;
  const std::size_t nc = colours.size();
  const int nw = (cols + 63) / 64;
  std::fill(words, words + nc * static_cast<std::size_t>(nw), 0);
  bool any = false;
  int x = 0;
#if defined(__SSE2__)
  // 64 pixels at a time: per colour, (label & colour) == 0 per byte, its sign bits gathered (movemask).
  const __m128i zero = _mm_setzero_si128();
  for (; x + 64 <= cols; x += 64)
  {
    __m128i v[4];
    for (int k = 0; k < 4; ++k)
    {
      v[k] = _mm_loadu_si128(reinterpret_cast<const __m128i*>(row + x + 16 * k));
    }
    const __m128i all = _mm_or_si128(_mm_or_si128(v[0], v[1]), _mm_or_si128(v[2], v[3]));
    if (_mm_movemask_epi8(_mm_cmpeq_epi8(all, zero)) == 0xFFFF)
    {
      continue;
    }
    for (std::size_t c = 0; c < nc; ++c)
    {
      const __m128i bit = _mm_set1_epi8(static_cast<char>(colours[c]));
      std::uint64_t m = 0;
      for (int k = 0; k < 4; ++k)
      {
        const int none = _mm_movemask_epi8(_mm_cmpeq_epi8(_mm_and_si128(v[k], bit), zero));
        m |= static_cast<std::uint64_t>(~none & 0xFFFF) << (16 * k);
      }
      words[c * static_cast<std::size_t>(nw) + static_cast<std::size_t>(x / 64)] = m;
      any = any || m != 0;
    }
  }
#endif
  for (; x + 8 <= cols; x += 8)
  {
    std::uint64_t w = 0;
    std::memcpy(&w, row + x, 8);
    if (w == 0)
    {
      continue;
    }
    for (std::size_t c = 0; c < nc; ++c)
    {
      std::uint64_t v = w & (kLow * colours[c]);
      if (v == 0)
      {
        continue;
      }
      v |= v >> 4;
      v |= v >> 2;
      v |= v >> 1;
      v &= kLow;
      words[c * static_cast<std::size_t>(nw) + static_cast<std::size_t>(x / 64)] |= ((v * kGather) >> 56) << (x % 64);
      any = true;
    }
  }
  for (; x < cols; ++x)
  {
    for (std::size_t c = 0; c < nc; ++c)
    {
      if ((row[x] & colours[c]) != 0)
      {
        words[c * static_cast<std::size_t>(nw) + static_cast<std::size_t>(x / 64)] |= std::uint64_t{1} << (x % 64);
        any = true;
      }
    }
  }
  return any;
}

// A piece's figures, gathered at its root run.
struct Stats
{
  int area;
  int x0, y0, x1, y1;            // box [x0, x1) x [y0, y1)
  int left, right, top, bottom;  // pixels on the box's left and right columns, top and bottom rows
  std::int64_t sx, sy;           // twice the sum of the pixels' x, the sum of their y
};

struct Scratch
{
  std::vector<std::uint64_t> words;
  std::vector<std::vector<Run>> runs;
  std::vector<std::vector<int>> parent;
  std::vector<Stats> stats;
  std::vector<int> piece;
};

int lowestBit(std::uint64_t v)
{
  return __builtin_ctzll(v);  // v != 0
}

}  // namespace

// The connected pieces (8-connected) of every colour bit in `colours` with at least `min_area` pixels, from one scan
// of the label image: each row's runs of each bit, found a word of 64 pixels at a time, joined by union-find with
// the runs of the row above that touch them (diagonals included; both rows' runs are in order, so one merge walk
// finds every touching pair). Smaller pieces (sensor noise, texture) are not kept.
std::vector<std::vector<Group>> piecesOf(const cv::Mat& bits, const std::vector<std::uint8_t>& colours, int min_area)
{
  const std::size_t nc = colours.size();
  const int cols = bits.cols, nw = (cols + 63) / 64;
  // Scratch kept from call to call (per thread): a photo's labels give tens of thousands of runs, and fresh buffers
  // that large come from the system page by page, each page a fault, every frame.
  thread_local Scratch scratch;
  std::vector<std::uint64_t>& words = scratch.words;
  words.assign(nc * static_cast<std::size_t>(nw), 0);
  std::vector<std::vector<Run>>& runs = scratch.runs;
  std::vector<std::vector<int>>& parent = scratch.parent;
  runs.resize(std::max(runs.size(), nc));
  parent.resize(std::max(parent.size(), nc));
  for (std::size_t c = 0; c < nc; ++c)
  {
    runs[c].clear();
    parent[c].clear();
  }
  std::vector<std::size_t> prev_begin(nc, 0), prev_end(nc, 0);
  for (int y = 0; y < bits.rows; ++y)
  {
    if (!rowMasks(bits.ptr<std::uint8_t>(y), cols, colours, words.data()))
    {
      std::copy(prev_end.begin(), prev_end.end(), prev_begin.begin());  // no runs on this row: none above the next
      continue;
    }
    for (std::size_t c = 0; c < nc; ++c)
    {
      std::vector<Run>& rc = runs[c];
      std::vector<int>& pc = parent[c];
      const std::size_t row_begin = rc.size(), above_end = prev_end[c];
      std::size_t up = prev_begin[c];  // the first run above that can still touch this row's next run
      // A run [x0, x1) joins every run above that touches it: its first such run's piece (its parent at once, a
      // new run being its own root), then each other one's, by union (the lower index the root).
      const auto close = [&](int x0, int x1)
      {
        const int id = static_cast<int>(rc.size());
        rc.push_back({y, x0, x1});
        while (up < above_end && rc[up].x1 < x0)
        {
          ++up;
        }
        int root = id;
        for (std::size_t k = up; k < above_end && rc[k].x0 <= x1; ++k)
        {
          const int other = findRoot(pc, static_cast<int>(k));
          if (root == id)
          {
            root = other;
          }
          else if (other != root)
          {
            pc[static_cast<std::size_t>(std::max(root, other))] = std::min(root, other);
            root = std::min(root, other);
          }
        }
        pc.push_back(root);
      };
      // The row's runs from its transitions (a bit set where a pixel differs from the one before it), in pairs.
      const std::uint64_t* mine = words.data() + c * static_cast<std::size_t>(nw);
      std::uint64_t carry = 0;  // the last pixel of the word before: of the colour or not
      int open = -1;
      for (int wi = 0; wi < nw; ++wi)
      {
        const std::uint64_t m = mine[wi];
        std::uint64_t edges = m ^ ((m << 1) | carry);
        carry = m >> 63;
        while (edges != 0)
        {
          const int x = 64 * wi + lowestBit(edges);
          edges &= edges - 1;
          if (open < 0)
          {
            open = x;
          }
          else
          {
            close(open, x);
            open = -1;
          }
        }
      }
      if (open >= 0)
      {
        close(open, cols);
      }
      prev_begin[c] = row_begin;
      prev_end[c] = rc.size();
    }
  }
  // Each piece's figures, from its runs in order: a run whose parent is itself is a piece's first (its root, the
  // lowest index of its piece), any other has its parent's piece (a parent's index is lower). Then the pieces large
  // enough, in the order of their first run.
  std::vector<std::vector<Group>> out(nc);
  for (std::size_t c = 0; c < nc; ++c)
  {
    const std::vector<Run>& rc = runs[c];
    const std::vector<int>& pc = parent[c];
    std::vector<Stats>& stats = scratch.stats;
    std::vector<int>& piece = scratch.piece;
    stats.clear();
    piece.resize(rc.size());
    for (std::size_t k = 0; k < rc.size(); ++k)
    {
      const Run& run = rc[k];
      const std::size_t up = static_cast<std::size_t>(pc[k]);
      if (up == k)
      {
        piece[k] = static_cast<int>(stats.size());
        stats.push_back({0, run.x0, run.y, run.x1, run.y + 1, 0, 0, 0, 0, 0, 0});
      }
      else
      {
        piece[k] = piece[up];
      }
      Stats& st = stats[static_cast<std::size_t>(piece[k])];
      const int len = run.x1 - run.x0;
      st.area += len;
      // The box, and the pixels on its sides: only runs that start on its left column cover that column.
      if (run.x0 < st.x0)
      {
        st.x0 = run.x0;
        st.left = 0;
      }
      st.left += run.x0 == st.x0 ? 1 : 0;
      if (run.x1 > st.x1)
      {
        st.x1 = run.x1;
        st.right = 0;
      }
      st.right += run.x1 == st.x1 ? 1 : 0;
      st.top += run.y == st.y0 ? len : 0;  // rows come in order: the first is the top one
      if (run.y >= st.y1)
      {
        st.y1 = run.y + 1;
        st.bottom = 0;
      }
      st.bottom += len;                                                 // (a run on an earlier row was cleared above)
      st.sx += static_cast<std::int64_t>(len) * (run.x0 + run.x1 - 1);  // twice the sum of x
      st.sy += static_cast<std::int64_t>(len) * run.y;
    }
    for (const Stats& st : stats)
    {
      if (st.area >= min_area)
      {
        Group& g = out[c].emplace_back();
        g.box = cv::Rect(st.x0, st.y0, st.x1 - st.x0, st.y1 - st.y0);
        g.area = st.area;
        g.sum = Eigen::Vector2d(0.5 * static_cast<double>(st.sx), static_cast<double>(st.sy));
        g.left = st.left;
        g.right = st.right;
        g.top = st.top;
        g.bottom = st.bottom;
      }
    }
  }
  return out;
}

}  // namespace detail
}  // namespace stereo_ga_pose
