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

// A piece's figures: of one label, or of every label joined to it while it is their root.
struct Stats
{
  int area;
  int x0, y0, x1, y1;            // box [x0, x1) x [y0, y1)
  int left, right, top, bottom;  // pixels on the box's left and right columns, top and bottom rows
  std::int64_t sx, sy;           // twice the sum of the pixels' x, the sum of their y
};

// The pixels on a side of two pieces' joined box (at `edge`): those of each piece whose own box reaches it.
int side(int at_a, int at_b, int edge, int na, int nb) { return (at_a == edge ? na : 0) + (at_b == edge ? nb : 0); }

// Piece b's figures taken into piece a's, as join(Group&, const Group&) does.
void join(Stats& a, const Stats& b)
{
  const int x0 = std::min(a.x0, b.x0), x1 = std::max(a.x1, b.x1), y0 = std::min(a.y0, b.y0), y1 = std::max(a.y1, b.y1);
  a.left = side(a.x0, b.x0, x0, a.left, b.left);
  a.right = side(a.x1, b.x1, x1, a.right, b.right);
  a.top = side(a.y0, b.y0, y0, a.top, b.top);
  a.bottom = side(a.y1, b.y1, y1, a.bottom, b.bottom);
  a.x0 = x0;
  a.x1 = x1;
  a.y0 = y0;
  a.y1 = y1;
  a.area += b.area;
  a.sx += b.sx;
  a.sy += b.sy;
}

// A run of the row before: its pixels [x0, x1) and its piece's label when it was found.
struct Run
{
  int x0, x1, label;
};

// Per colour: the runs of the row before and of this one, and the labels' union-find and figures.
struct Colour
{
  std::vector<Run> above, here;
  std::vector<int> parent;
  std::vector<Stats> stats;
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

int lowestBit(std::uint64_t v)
{
  return __builtin_ctzll(v);  // v != 0
}

}  // namespace

// The connected pieces (8-connected) of every colour bit in `colours` with at least `min_area` pixels, from one scan
// of the label image: each row's runs of each bit, found a word of 64 pixels at a time from its transitions, each
// joined to the pieces of the runs above that touch it (diagonals included; both rows' runs are in order, so one
// walk finds every touching pair). A run touching none starts a piece, with a new label; a run touching several
// joins their pieces (union-find on labels, the lower label the root, which takes the other's figures). Each
// piece's figures grow run by run, so no run is kept past the next row. Smaller pieces (sensor noise, texture) are
// not kept.
std::vector<std::vector<Group>> piecesOf(const cv::Mat& bits, const std::vector<std::uint8_t>& colours, int min_area)
{
  const std::size_t nc = colours.size();
  const int cols = bits.cols, nw = (cols + 63) / 64;
  // Scratch kept from call to call (per thread): a photo's labels give thousands of pieces, and fresh buffers come
  // from the system page by page, each page a fault, every frame.
  thread_local std::vector<std::uint64_t> words;
  thread_local std::vector<Colour> per;
  words.assign(nc * static_cast<std::size_t>(nw), 0);
  per.resize(std::max(per.size(), nc));
  for (std::size_t c = 0; c < nc; ++c)
  {
    per[c].above.clear();
    per[c].parent.clear();
    per[c].stats.clear();
  }
  for (int y = 0; y < bits.rows; ++y)
  {
    if (!rowMasks(bits.ptr<std::uint8_t>(y), cols, colours, words.data()))
    {
      for (std::size_t c = 0; c < nc; ++c)
      {
        per[c].above.clear();  // no runs on this row: none above the next
      }
      continue;
    }
    for (std::size_t c = 0; c < nc; ++c)
    {
      Colour& col = per[c];
      std::vector<int>& parent = col.parent;
      std::vector<Stats>& stats = col.stats;
      const std::vector<Run>& above = col.above;
      std::vector<Run>& here = col.here;
      here.clear();
      std::size_t up = 0;  // the first run above that can still touch this row's next run
      // Inlined: a call per run was 9 % of the scan's instructions (a photo's labels have thousands of runs).
      const auto close = [&](int x0, int x1) __attribute__((always_inline))
      {
        while (up < above.size() && above[up].x1 < x0)
        {
          ++up;
        }
        int label = -1;
        for (std::size_t k = up; k < above.size() && above[k].x0 <= x1; ++k)
        {
          const int other = findRoot(parent, above[k].label);
          if (label < 0)
          {
            label = other;
          }
          else if (other != label)
          {
            const int root = std::min(label, other), child = std::max(label, other);
            parent[static_cast<std::size_t>(child)] = root;
            join(stats[static_cast<std::size_t>(root)], stats[static_cast<std::size_t>(child)]);
            label = root;
          }
        }
        const int len = x1 - x0;
        if (label < 0)
        {
          label = static_cast<int>(stats.size());
          parent.push_back(label);
          stats.push_back({len, x0, y, x1, y + 1, 1, 1, len, len, static_cast<std::int64_t>(len) * (x0 + x1 - 1),
                           static_cast<std::int64_t>(len) * y});
        }
        else
        {
          // The rows come in order: this run is on the piece's last row or below it, never above its top.
          Stats& st = stats[static_cast<std::size_t>(label)];
          st.area += len;
          if (x0 < st.x0)
          {
            st.x0 = x0;
            st.left = 0;
          }
          st.left += x0 == st.x0 ? 1 : 0;  // only a run that starts on the box's left column covers it
          if (x1 > st.x1)
          {
            st.x1 = x1;
            st.right = 0;
          }
          st.right += x1 == st.x1 ? 1 : 0;
          st.top += y == st.y0 ? len : 0;
          if (y >= st.y1)
          {
            st.y1 = y + 1;
            st.bottom = 0;
          }
          st.bottom += len;
          st.sx += static_cast<std::int64_t>(len) * (x0 + x1 - 1);  // twice the sum of x
          st.sy += static_cast<std::int64_t>(len) * y;
        }
        here.push_back({x0, x1, label});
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
      std::swap(col.above, col.here);
    }
  }
  // The pieces large enough, in the order of their labels: of their first runs.
  std::vector<std::vector<Group>> out(nc);
  for (std::size_t c = 0; c < nc; ++c)
  {
    const Colour& col = per[c];
    for (std::size_t k = 0; k < col.stats.size(); ++k)
    {
      const Stats& st = col.stats[k];
      if (col.parent[k] == static_cast<int>(k) && st.area >= min_area)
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

void join(Group& a, const Group& b)
{
  const cv::Rect box = a.box | b.box;
  a.left = side(a.box.x, b.box.x, box.x, a.left, b.left);
  a.right = side(a.box.br().x, b.box.br().x, box.br().x, a.right, b.right);
  a.top = side(a.box.y, b.box.y, box.y, a.top, b.top);
  a.bottom = side(a.box.br().y, b.box.br().y, box.br().y, a.bottom, b.bottom);
  a.box = box;
  a.area += b.area;
  a.sum += b.sum;
}

}  // namespace detail
}  // namespace stereo_ga_pose
