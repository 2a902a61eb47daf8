#include "stereo_ga_pose/backends/cpu_fast.h"

#include <algorithm>
#include <cmath>

#include "cpu_fast_simd.h"

namespace stereo_ga_pose
{
namespace
{
constexpr std::size_t kBlock = 16;  // offsets are padded to whole AVX-512 steps

// Hits among `n` points at centre + (rx, ry) * offset, as pointCoordinate computes them (float, the centre
// and radii already rounded to float), and r = 0 outside the image.
inline int countHitsChecked(const std::uint8_t* img, int w, int h, std::uint8_t bit, float cx, float cy, float rx,
                            float ry, const float* ox, const float* oy, std::size_t n)
{
  int hits = 0;
  const float wf = static_cast<float>(w), hf = static_cast<float>(h);
  for (std::size_t k = 0; k < n; ++k)
  {
    const float u = cx + rx * ox[k] + 0.5f;
    const float v = cy + ry * oy[k] + 0.5f;
    if (u >= 0.0f && v >= 0.0f && u < wf && v < hf)
    {
      hits += (img[static_cast<int>(v) * w + static_cast<int>(u)] & bit) != 0;
    }
  }
  return hits;
}

// A raw camera's pattern: each point from its sphere's quadratics (rawPoint), r = 0 outside the image.
SGP_FMA_CLONES int countHitsRaw(const std::uint8_t* img, int w, int h, std::uint8_t bit, const float qu[6],
                                const float qv[6], const float* ox, const float* oy, std::size_t n)
{
  int hits = 0;
  const float wf = static_cast<float>(w), hf = static_cast<float>(h);
  for (std::size_t k = 0; k < n; ++k)
  {
    const float u = rawPoint(qu, ox[k], oy[k]), v = rawPoint(qv, ox[k], oy[k]);
    if (u >= 0.0f && v >= 0.0f && u < wf && v < hf)
    {
      hits += (img[static_cast<int>(v) * w + static_cast<int>(u)] & bit) != 0;
    }
  }
  return hits;
}

// The same for a pattern known to lie inside the image: no range test, truncation equals floor.
inline int countHitsInside(const std::uint8_t* img, int w, std::uint8_t bit, float cx, float cy, float rx, float ry,
                           const float* ox, const float* oy, std::size_t n)
{
  int hits = 0;
  for (std::size_t k = 0; k < n; ++k)
  {
    const int u = static_cast<int>(cx + rx * ox[k] + 0.5f);
    const int v = static_cast<int>(cy + ry * oy[k] + 0.5f);
    hits += (img[v * w + u] & bit) != 0;
  }
  return hits;
}
}  // namespace

CpuFastBackend::CpuFastBackend(int threads, SimdLevel kernel) : pool_(threads)
{
  kernel_ = usableSimdLevel(kernel);
  raw_avx2_ = kernel_ == SimdLevel::kAvx2 && cpuHasFma();
}

CpuFastBackend::~CpuFastBackend() = default;

void CpuFastBackend::configure(const EvaluationSetup& setup)
{
  setup_ = setup;
  n_in_ = setup.inner_offsets.size();
  n_out_ = setup.outer_offsets.size();
  const std::size_t n = n_in_ + n_out_;
  n_padded_ = (n + kBlock - 1) / kBlock * kBlock;
  ox_.assign(n_padded_, 0.0f);
  oy_.assign(n_padded_, 0.0f);
  stencil_ = RawStencil::of(setup);
  in_mask_.assign(n_padded_ / kBlock, 0);
  out_mask_.assign(n_padded_ / kBlock, 0);
  in_lanes_.assign(n_padded_, 0);
  out_lanes_.assign(n_padded_, 0);
  max_ox_ = max_oy_ = 0.0;
  for (std::size_t k = 0; k < n; ++k)
  {
    const Eigen::Vector2d& o = k < n_in_ ? setup.inner_offsets[k] : setup.outer_offsets[k - n_in_];
    ox_[k] = static_cast<float>(o.x());
    oy_[k] = static_cast<float>(o.y());
    (k < n_in_ ? in_mask_ : out_mask_)[k / kBlock] |= static_cast<std::uint16_t>(1u << (k % kBlock));
    (k < n_in_ ? in_lanes_ : out_lanes_)[k] = ~0u;
    max_ox_ = std::max(max_ox_, std::abs(o.x()));
    max_oy_ = std::max(max_oy_, std::abs(o.y()));
  }
  // Spheres in groups of four; a short last group repeats sphere 0 in its empty lanes (never scored).
  const std::size_t ns = setup.spheres.size();
  quads_.assign((ns + 3) / 4 * 16, 0.0);
  for (std::size_t g = 0; g < quads_.size() / 16; ++g)
  {
    for (std::size_t l = 0; l < 4; ++l)
    {
      const std::size_t s = 4 * g + l < ns ? 4 * g + l : 0;
      const auto& sp = setup.spheres[s];
      quads_[16 * g + l] = sp.center.x();
      quads_[16 * g + 4 + l] = sp.center.y();
      quads_[16 * g + 8 + l] = sp.center.z();
      quads_[16 * g + 12 + l] = sp.radius;
    }
  }
  for (int cam = 0; cam < 2; ++cam)
  {
    std::copy(setup.rig.termMatrix(cam).begin(), setup.rig.termMatrix(cam).end(), cam_geometry_[cam]);
    for (int k = 0; k < 3; ++k)
    {
      cam_geometry_[cam][12 + k] = setup.rig.centre(cam)(k);
    }
    cam_geometry_[cam][15] = setup.rig.termScale(cam, 0);
    cam_geometry_[cam][16] = setup.rig.termScale(cam, 1);
  }
  sphere_bits_.clear();
  for (const auto& sp : setup.spheres)
  {
    sphere_bits_.push_back(sp.color_bit);
  }
  cam_lanes_.assign(19 * 8, 0.0);
  for (int row = 0; row < 15; ++row)
  {
    for (int l = 0; l < 8; ++l)
    {
      cam_lanes_[8 * row + l] = cam_geometry_[l / 4][row];
    }
  }
  for (int l = 0; l < 8; ++l)
  {
    cam_lanes_[8 * 17 + l] = cam_geometry_[l / 4][15];
    cam_lanes_[8 * 18 + l] = cam_geometry_[l / 4][16];
  }
  laneBounds();
}

void CpuFastBackend::laneBounds()
{
  // Before any upload the bounds are -2 and nothing counts as inside: the checked path, always correct. Raw
  // cameras' discs live in the normalized plane, so no bound applies there either.
  cam_lanes_.resize(19 * 8, 0.0);
  const bool raw = setup_.rig.isRaw();
  for (int l = 0; l < 8; ++l)
  {
    cam_lanes_[8 * 15 + l] = raw ? -2.0 : labels_[l / 4].cols - 2.0;
    cam_lanes_[8 * 16 + l] = raw ? -2.0 : labels_[l / 4].rows - 2.0;
  }
  raw_lanes_.reset();
  if (raw && kernel_ == SimdLevel::kAvx512)
  {
    const PointDistortion d[2] = {setup_.rig.pointDistortion(0), setup_.rig.pointDistortion(1)};
    const int w[2] = {labels_[0].cols, labels_[1].cols}, h[2] = {labels_[0].rows, labels_[1].rows};
    raw_lanes_ = std::make_unique<simd::RawLanes>(simd::rawLanes(d, stencil_, w, h));
  }
}

void CpuFastBackend::upload(const LabelImage& left, const LabelImage& right)
{
  const LabelImage* in[2] = {&left, &right};
  for (int i = 0; i < 2; ++i)
  {
    labels_[i] = in[i]->bits.isContinuous() ? in[i]->bits : in[i]->bits.clone();
  }
  laneBounds();
}

void CpuFastBackend::project(const Pose& pose, simd::ProjectedQuad* pq) const
{
  const Eigen::Matrix3d R = pose.rotationMatrix();
  const std::size_t ns = setup_.spheres.size(), groups = (ns + 3) / 4;
  if (kernel_ != SimdLevel::kScalar)
  {
    const double Rrow[9] = {R(0, 0), R(0, 1), R(0, 2), R(1, 0), R(1, 1), R(1, 2), R(2, 0), R(2, 1), R(2, 2)};
    const double t[3] = {pose.t.x(), pose.t.y(), pose.t.z()};
    const double max_o[2] = {max_ox_, max_oy_};
    if (kernel_ == SimdLevel::kAvx512)
    {
      for (std::size_t g = 0; g < groups; ++g)
      {
        simd::projectQuadPairAvx512(Rrow, t, *reinterpret_cast<const simd::SphereQuad*>(&quads_[16 * g]),
                                    cam_lanes_.data(), max_o, &pq[g], &pq[groups + g]);
        if (raw_lanes_)
        {
          simd::rawQuadPairAvx512(*raw_lanes_, &pq[g], &pq[groups + g]);
        }
      }
      return;
    }
    const auto quad = kernel_ == SimdLevel::kNeon ? simd::projectQuadNeon : simd::projectQuadAvx2;
    for (int cam = 0; cam < 2; ++cam)
    {
      for (std::size_t g = 0; g < groups; ++g)
      {
        quad(Rrow, t, *reinterpret_cast<const simd::SphereQuad*>(&quads_[16 * g]),
             *reinterpret_cast<const simd::CameraGeometry*>(cam_geometry_[cam]), &pq[cam * groups + g]);
        finish(cam, &pq[cam * groups + g]);
      }
    }
    return;
  }
  for (int cam = 0; cam < 2; ++cam)
  {
    for (std::size_t s = 0; s < 4 * groups; ++s)
    {
      simd::ProjectedQuad& q = pq[cam * groups + s / 4];
      Eigen::Vector2d uv = Eigen::Vector2d::Zero();
      const std::size_t l = s % 4;
      q.rx[l] = q.ry[l] = 0.0;
      q.visible[l] = s < ns && projectTerm(setup_, R, pose, s, cam, &uv, &q.rx[l], &q.ry[l]);  // padding: hidden
      q.u[l] = uv.x();
      q.v[l] = uv.y();
    }
    for (std::size_t g = 0; g < groups; ++g)
    {
      finish(cam, &pq[cam * groups + g]);
    }
  }
}

void CpuFastBackend::finish(int cam, simd::ProjectedQuad* q) const
{
  const double w = labels_[cam].cols, h = labels_[cam].rows;
  const bool raw = setup_.rig.isRaw();
  for (std::size_t l = 0; l < 4; ++l)
  {
    const double cx = q->u[l], cy = q->v[l], rx = q->rx[l], ry = q->ry[l];
    // The extreme offsets bound every point; a pixel of margin covers the 0.5 shift and float rounding
    // (1e-4 px), so a pattern passing this test has every point in [1, w-2] x [1, h-2]. A raw camera's
    // pattern is bounded by its quadratics' reach around their centre value (which holds the 0.5).
    bool inside = false;
    if (raw && q->visible[l])
    {
      float qu[6], qv[6];
      rawSphereQuadratics(setup_.rig.pointDistortion(cam), stencil_, cx, cy, rx, ry, qu, qv);
      for (int k = 0; k < 6; ++k)
      {
        q->qu[k][l] = qu[k];
        q->qv[k][l] = qv[k];
      }
      const float ru = rawReach(qu, stencil_), rv = rawReach(qv, stencil_);
      inside = qu[0] - ru >= 1.0f && qv[0] - rv >= 1.0f && qu[0] + ru < static_cast<float>(w - 2.0) &&
               qv[0] + rv < static_cast<float>(h - 2.0);
    }
    else if (!raw)
    {
      inside = cx - rx * max_ox_ >= 1.0 && cy - ry * max_oy_ >= 1.0 && cx + rx * max_ox_ < w - 2.0 &&
               cy + ry * max_oy_ < h - 2.0;
    }
    q->kind[l] = !q->visible[l] ? simd::kHidden : (inside ? simd::kInside : simd::kBorder);
    q->fu[l] = static_cast<float>(cx);
    q->fv[l] = static_cast<float>(cy);
    q->frx[l] = static_cast<float>(rx);
    q->fry[l] = static_cast<float>(ry);
  }
}

StereoCounts CpuFastBackend::score(const simd::ProjectedQuad* pq) const
{
  StereoCounts c;
  const int points = setup_.pointsPerCamera();
  const std::size_t ns = setup_.spheres.size(), groups = (ns + 3) / 4;
  const bool raw = setup_.rig.isRaw();
  if (kernel_ == SimdLevel::kAvx512)
  {
    const simd::PoseScoring g{{labels_[0].data, labels_[1].data},
                              {labels_[0].cols, labels_[1].cols},
                              {labels_[0].rows, labels_[1].rows},
                              ox_.data(),
                              oy_.data(),
                              in_mask_.data(),
                              out_mask_.data(),
                              n_padded_,
                              sphere_bits_.data(),
                              ns,
                              groups};
    std::int32_t n[2][2];
    if (raw)
    {
      simd::scoreRawPoseAvx512(g, pq, n);
    }
    else
    {
      simd::scorePoseAvx512(g, pq, n);
    }
    c.cam[0] = {n[0][0], n[0][1], points};
    c.cam[1] = {n[1][0], n[1][1], points};
    return c;
  }
  const float* ox = ox_.data();
  const float* oy = oy_.data();
  for (int cam = 0; cam < 2; ++cam)
  {
    CameraCounts& cc = c.cam[cam];
    cc.points = points;
    const cv::Mat& img = labels_[cam];
    const int w = img.cols, h = img.rows;
    for (std::size_t s = 0; s < ns; ++s)
    {
      const simd::ProjectedQuad& q = pq[cam * groups + s / 4];
      const std::size_t l = s % 4;
      if (q.kind[l] == simd::kHidden)
      {
        continue;
      }
      const std::uint8_t bit = setup_.spheres[s].color_bit;
      const bool inside = q.kind[l] == simd::kInside;
      const float cx = q.fu[l], cy = q.fv[l], rx = q.frx[l], ry = q.fry[l];
      if (raw)
      {
        float qu[6], qv[6];
        for (int k = 0; k < 6; ++k)
        {
          qu[k] = q.qu[k][l];
          qv[k] = q.qv[k][l];
        }
        if (inside && raw_avx2_)
        {
          simd::countRawInsideAvx2(img.data, w, bit, qu, qv, ox, oy, in_mask_.data(), out_mask_.data(), n_padded_,
                                   &cc.inner_hits, &cc.outer_hits);
          continue;
        }
        if (inside && kernel_ == SimdLevel::kNeon)
        {
          simd::countRawInsideNeon(img.data, w, bit, qu, qv, ox, oy, in_lanes_.data(), out_lanes_.data(), n_padded_,
                                   &cc.inner_hits, &cc.outer_hits);
          continue;
        }
        cc.inner_hits += countHitsRaw(img.data, w, h, bit, qu, qv, ox, oy, n_in_);
        cc.outer_hits += countHitsRaw(img.data, w, h, bit, qu, qv, ox + n_in_, oy + n_in_, n_out_);
      }
      else if (!inside)
      {
        cc.inner_hits += countHitsChecked(img.data, w, h, bit, cx, cy, rx, ry, ox, oy, n_in_);
        cc.outer_hits += countHitsChecked(img.data, w, h, bit, cx, cy, rx, ry, ox + n_in_, oy + n_in_, n_out_);
      }
      else if (kernel_ == SimdLevel::kAvx2)
      {
        simd::countInsideAvx2(img.data, w, bit, cx, cy, rx, ry, ox, oy, in_mask_.data(), out_mask_.data(), n_padded_,
                              &cc.inner_hits, &cc.outer_hits);
      }
      else if (kernel_ == SimdLevel::kNeon)
      {
        simd::countInsideNeon(img.data, w, bit, cx, cy, rx, ry, ox, oy, in_lanes_.data(), out_lanes_.data(), n_padded_,
                              &cc.inner_hits, &cc.outer_hits);
      }
      else
      {
        cc.inner_hits += countHitsInside(img.data, w, bit, cx, cy, rx, ry, ox, oy, n_in_);
        cc.outer_hits += countHitsInside(img.data, w, bit, cx, cy, rx, ry, ox + n_in_, oy + n_in_, n_out_);
      }
    }
  }
  return c;
}

StereoCounts CpuFastBackend::countOne(const Pose& pose) const
{
  std::vector<simd::ProjectedQuad> pq(2 * ((setup_.spheres.size() + 3) / 4));
  project(pose, pq.data());
  return score(pq.data());
}

void CpuFastBackend::evaluate(const std::vector<Pose>& poses, std::vector<StereoCounts>& counts)
{
  counts.resize(poses.size());
  const std::size_t per_pose = 2 * ((setup_.spheres.size() + 3) / 4);
  const auto run = [&](std::size_t b, std::size_t e)
  {
    // Blocks of poses: all projections first (independent divisions and square roots that overlap), then
    // the point loops, so no gather waits on the projection it depends on.
    constexpr std::size_t kBlockPoses = 8;
    std::vector<simd::ProjectedQuad> pq(kBlockPoses * per_pose);
    for (std::size_t i0 = b; i0 < e; i0 += kBlockPoses)
    {
      const std::size_t i1 = std::min(e, i0 + kBlockPoses);
      for (std::size_t i = i0; i < i1; ++i)
      {
        project(poses[i], &pq[(i - i0) * per_pose]);
      }
      for (std::size_t i = i0; i < i1; ++i)
      {
        counts[i] = score(&pq[(i - i0) * per_pose]);
      }
    }
  };
  if (poses.size() < kMinParallel)
  {
    run(0, poses.size());
  }
  else
  {
    pool_.parallelFor(poses.size(), run);
  }
}

}  // namespace stereo_ga_pose
