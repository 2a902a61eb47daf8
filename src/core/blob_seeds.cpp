#include "stereo_ga_pose/core/blob_seeds.h"

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <numeric>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "blob.h"
#include "colour_pieces.h"
#include "outline.h"

namespace stereo_ga_pose
{
namespace
{
using detail::Group;
using detail::piecesOf;

struct Blob
{
  Eigen::Vector2d c;
  double radius_px;  // of the disc of its area
};

// A blob whose pixels fill less than this share of its bounding box's inscribed ellipse is partly hidden (a pole
// across it, a box's edge): its bounding box, not its centroid, says where the ball is and how large.
constexpr double kMinFill = 0.8;
// A whole ball's box is about square (off the axis its ellipse is at most ~1.15 times longer one way); a box longer
// than this one way is a ball cut along its long side.
constexpr double kCutAspect = 1.25;

// The blobs of one colour bit: connected pieces (8-connected), those of one ball cut apart by a thin occluder joined
// again, the largest kept. A pole one ball radius wide leaves two pieces of about 0.7 ball radii (of the disc of
// their area) a ball radius apart: pieces whose boxes come within kJoinReach such radii of each other are
// joined when the joined box stays about square and its inscribed ellipse is filled by a third or more (the reach
// measured in the larger piece's radii).
constexpr double kJoinReach = 2.0;
constexpr double kJoinAspect = 1.3;
constexpr double kJoinFill = 0.3;
constexpr double kMaxRadiusRatio = 1.4;
// A piece that fills its box's ellipse and is about square: a whole ball's disc.
bool isRound(const Group& g)
{
  const double w = g.box.width, h = g.box.height;
  return g.area / (0.25 * M_PI * w * h) >= kMinFill && std::max(w, h) / std::max(1.0, std::min(w, h)) <= kCutAspect;
}

// `max_radius_px`: the largest image radius a ball of this colour can have in the depth range (with the radius
// ratio a blob may exceed it by). Larger pieces are background of the ball's colour (grass behind a green ball, a
// wall of its paint) or a ball merged with such background: neither can seed, and kept they would push the balls'
// own blobs out of the largest few.
std::vector<Blob> blobsOf(std::vector<Group> groups, const BlobSeedOptions& o, double max_radius_px)
{
  groups.erase(
      std::remove_if(groups.begin(), groups.end(),
                     [&](const Group& g)
                     { return g.area < o.min_pixels || 0.5 * std::max(g.box.width, g.box.height) > max_radius_px; }),
      groups.end());
  // Sensor noise leaves many small pieces: only the largest few can be a ball or a ball's part.
  constexpr std::size_t kMaxPieces = 48;
  std::sort(groups.begin(), groups.end(), [](const Group& a, const Group& b) { return a.area > b.area; });
  if (groups.size() > kMaxPieces)
  {
    groups.resize(kMaxPieces);
  }
  // Joined, pair by pair: the first pair that joins (a before b, each in order of area) is joined, a taking b in,
  // and the pairs are looked at again from the first. A pair that did not join and whose pieces have not changed
  // since will not join now: such pairs are marked (per piece, a bit per other piece) and passed over.
  const std::size_t n = groups.size();
  static_assert(kMaxPieces <= 64, "a bit per piece in one word");
  std::vector<std::uint64_t> failed(n, 0);  // bit b of failed[a]: the pair (a, b) did not join
  std::vector<bool> gone(n, false);         // joined into an earlier piece
  // Each piece's reach (px), kept while its area is: a photo of a ball's colour gives the full kMaxPieces, and
  // their pairs are looked at many times.
  const auto reachOf = [](const Group& g)
  { return static_cast<int>(std::ceil(kJoinReach * std::sqrt(g.area / M_PI))); };
  std::vector<int> reach_of(n);
  for (std::size_t k = 0; k < n; ++k)
  {
    reach_of[k] = reachOf(groups[k]);
  }
  const auto joins = [&](std::size_t a, std::size_t b)
  {
    const Group &ga = groups[a], &gb = groups[b];
    const int reach = reach_of[a];
    const cv::Rect grown(gb.box.x - reach, gb.box.y - reach, gb.box.width + 2 * reach, gb.box.height + 2 * reach);
    if ((grown & ga.box).area() <= 0)
    {
      return false;
    }
    const cv::Rect joined = ga.box | gb.box;
    const double aspect =
        static_cast<double>(std::max(joined.width, joined.height)) / std::max(1, std::min(joined.width, joined.height));
    const double fill = (ga.area + gb.area) / (0.25 * M_PI * joined.width * joined.height);
    return aspect <= kJoinAspect && fill >= kJoinFill;
  };
  for (bool merged = true; merged;)
  {
    merged = false;
    for (std::size_t a = 0; a < n && !merged; ++a)
    {
      for (std::size_t b = a + 1; b < n && !merged && !gone[a]; ++b)
      {
        if (gone[b] || (failed[a] >> b & 1) != 0)
        {
          continue;
        }
        if (!joins(a, b))
        {
          failed[a] |= std::uint64_t{1} << b;
          continue;
        }
        detail::join(groups[a], groups[b]);
        reach_of[a] = reachOf(groups[a]);
        gone[b] = true;
        failed[a] = 0;  // a has changed: every pair with it is to be looked at again
        for (std::size_t k = 0; k < a; ++k)
        {
          failed[k] &= ~(std::uint64_t{1} << a);
        }
        merged = true;
      }
    }
  }
  std::size_t kept = 0;
  for (std::size_t k = 0; k < n; ++k)
  {
    if (!gone[k])
    {
      if (kept != k)
      {
        groups[kept] = std::move(groups[k]);
      }
      ++kept;
    }
  }
  groups.resize(kept);
  // The largest few, the round ones (a whole ball's disc) first: leaves, stripes and lettering of a ball's colour
  // behind it are often larger than the ball, rarely round.
  std::sort(groups.begin(), groups.end(),
            [&](const Group& a, const Group& b)
            {
              const bool ra = isRound(a), rb = isRound(b);
              return ra != rb ? ra : a.area > b.area;
            });
  if (groups.size() > static_cast<std::size_t>(o.max_blobs))
  {
    groups.resize(static_cast<std::size_t>(o.max_blobs));
  }
  std::vector<Blob> out;
  for (const Group& g : groups)
  {
    const double w = g.box.width, h = g.box.height;
    const double fill = g.area / (0.25 * M_PI * w * h);
    const double aspect = std::max(w, h) / std::max(1.0, std::min(w, h));
    if (fill >= kMinFill && aspect <= kCutAspect)
    {
      out.push_back({g.sum / g.area, std::sqrt(g.area / M_PI)});
      continue;
    }
    // Partly hidden: the box's long side is the ball's diameter (pixel centres span it less one pixel). Pieces on
    // both sides of a thin occluder: the box is the ball's. One piece, cut along its long side: the ball's centre is
    // a radius in from its curved side, which is the box side with fewer of its pixels (the cut side is straight).
    const double r = 0.5 * std::max(w, h);
    Eigen::Vector2d c(g.box.x + 0.5 * (w - 1.0), g.box.y + 0.5 * (h - 1.0));
    if (aspect > kCutAspect)
    {
      const bool vertical_cut = w < h;
      const int lo = vertical_cut ? g.box.x : g.box.y;
      const int hi = lo + (vertical_cut ? g.box.width : g.box.height) - 1;
      const int on_lo = vertical_cut ? g.left : g.top, on_hi = vertical_cut ? g.right : g.bottom;
      const double centre = on_lo > on_hi ? hi - (r - 0.5) : lo + (r - 0.5);
      c[vertical_cut ? 0 : 1] = centre;
    }
    out.push_back({c, r});
  }
  return out;
}

// A sphere's centre triangulated from one blob in each image.
struct Point
{
  Eigen::Vector3d p;
  double sigma_m;   // its position uncertainty, mostly depth: disparity error times Z^2 / (f b)
  double misfit;    // |log| of the blobs' size against the sphere's at p (0: the right size)
  int left, right;  // the blobs used
};

// Blobs of a ball can be smaller than its image (partly hidden: down to a quarter of its area, radius ratio 0.5) and
// a little larger (blur, a neighbour's blob merged, kMaxRadiusRatio above); their centroids may be pulled off by up
// to half a radius.
constexpr double kMinRadiusRatio = 0.45;
constexpr double kEpipolarPx = 1.5;
constexpr double kCentroidShiftRadii = 0.5;
constexpr int kMaxPointsPerSphere = 4;

std::vector<Point> pointsOf(const StereoRig& rig, const EvaluationSetup::SphereTerm& s, const std::vector<Blob>& l,
                            const std::vector<Blob>& r, const BlobSeedOptions& o)
{
  std::vector<Point> out;
  const double reach = s.center.norm() + s.radius;  // the sphere's distance from the object origin
  const double fb = rig.fx(0) * rig.baseline();
  // A rectified pair whose P share their second and third rows puts a point on the same row in both images, at a
  // disparity fx b / Z plus the principal points' offset: a pair of blobs off the row, or at a disparity outside
  // the depth range, by more than both reprojection tolerances below (their radii at the smallest ratio) cannot
  // pass them, and is not triangulated.
  const auto& Pl = rig.termMatrix(0);
  const auto& Pr = rig.termMatrix(1);
  const bool rows = !rig.isRaw() && std::equal(Pl.begin() + 4, Pl.end(), Pr.begin() + 4);
  const bool same_fx = rows && Pl[0] == Pr[0] && Pl[1] == Pr[1];  // and the disparity is fx b / Z + the offset
  const double inf = std::numeric_limits<double>::infinity();
  const double d_lo = same_fx ? fb / (o.z_max + reach) + (Pl[2] - Pr[2]) : -inf;
  const double d_hi = same_fx && o.z_min - reach > 0.0 ? fb / (o.z_min - reach) + (Pl[2] - Pr[2]) : inf;
  for (std::size_t a = 0; a < l.size(); ++a)
  {
    for (std::size_t b = 0; b < r.size(); ++b)
    {
      if (rows)
      {
        const double tol =
            2.0 * kEpipolarPx + kCentroidShiftRadii * (l[a].radius_px + r[b].radius_px) / kMinRadiusRatio;
        const double d = l[a].c.x() - r[b].c.x();
        if (std::abs(l[a].c.y() - r[b].c.y()) > tol || d < d_lo - tol || d > d_hi + tol)
        {
          continue;
        }
      }
      const Eigen::Vector3d p = rig.triangulate(l[a].c, r[b].c);
      double depth[2] = {0.0, 0.0};
      if (!p.allFinite())
      {
        continue;
      }
      const Eigen::Vector2d uv[2] = {rig.project(0, p, &depth[0]), rig.project(1, p, &depth[1])};
      if (!(depth[0] > o.z_min - reach && depth[0] < o.z_max + reach) || !(depth[1] > s.radius))
      {
        continue;
      }
      double misfit = 0.0, shift_px = 0.0;
      bool ok = true;
      const Blob* blobs[2] = {&l[a], &r[b]};
      for (int cam = 0; cam < 2 && ok; ++cam)
      {
        Eigen::Vector2d c;
        double rx = 0.0, ry = 0.0;
        if (!rig.projectSphere(cam, p, s.radius, &c, &rx, &ry))
        {
          ok = false;
          break;
        }
        const double rp = 0.5 * (rx + ry), ratio = blobs[cam]->radius_px / rp;
        ok = ratio >= kMinRadiusRatio && ratio <= kMaxRadiusRatio &&
             (uv[cam] - blobs[cam]->c).norm() <= kEpipolarPx + kCentroidShiftRadii * rp;
        misfit = std::max(misfit, std::abs(std::log(ratio)));
        // A blob short of its disc has its centroid pulled towards what remains, differently in each image.
        shift_px = std::max(shift_px, 1.0 + std::max(0.0, 1.0 - ratio) * rp);
      }
      if (ok)
      {
        const double z = depth[0];
        out.push_back({p, z * z / fb * shift_px * std::sqrt(2.0), misfit, static_cast<int>(a), static_cast<int>(b)});
      }
    }
  }
  std::sort(out.begin(), out.end(), [](const Point& x, const Point& y) { return x.misfit < y.misfit; });
  if (out.size() > static_cast<std::size_t>(kMaxPointsPerSphere))
  {
    out.resize(kMaxPointsPerSphere);
  }
  return out;
}

struct Assignment
{
  std::vector<int> point;  // per sphere: index into its points, -1 where missing
  int present = 0;
  double cost = 0.0;  // mean squared distance error, in units of its tolerance
};

// The rigid alignment of the model's centres onto the chosen points; false where it is degenerate.
bool align(const EvaluationSetup& setup, const std::vector<std::vector<Point>>& pts, const std::vector<int>& choice,
           int skip, Pose* pose)
{
  std::vector<int> used;
  for (std::size_t i = 0; i < choice.size(); ++i)
  {
    if (choice[i] >= 0 && static_cast<int>(i) != skip)
    {
      used.push_back(static_cast<int>(i));
    }
  }
  if (used.size() < 3)
  {
    return false;
  }
  Eigen::Matrix3Xd src(3, used.size()), dst(3, used.size());
  for (std::size_t j = 0; j < used.size(); ++j)
  {
    src.col(static_cast<Eigen::Index>(j)) = setup.spheres[used[j]].center;
    dst.col(static_cast<Eigen::Index>(j)) = pts[used[j]][choice[used[j]]].p;
  }
  // Collinear centres leave the turn about their line open: the centred points' second singular value is about
  // zero. Their scatter's singular values are theirs squared; its fixed-size 3x3 SVD is the one umeyama() uses (a
  // 3xN SVD costs seconds of every build for no gain).
  const Eigen::Matrix3Xd centred = src.colwise() - src.rowwise().mean();
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(centred * centred.transpose());
  if (svd.singularValues()(1) < 1e-6 * std::max(1e-18, svd.singularValues()(0)))
  {
    return false;
  }
  const Eigen::Matrix4d T = Eigen::umeyama(src, dst, false);
  if (!T.allFinite())
  {
    return false;
  }
  pose->q = Eigen::Quaterniond(Eigen::Matrix3d(T.topLeftCorner<3, 3>())).normalized();
  pose->t = T.topRightCorner<3, 1>();
  return pose->t.allFinite();
}

// Circles in the colour image's outlines inside `box` (a colour piece's) with radii in [r_lo, r_hi] px, each added
// as a blob of the colour `bit` (detail::findOutlineCircles). A ball against a background of its own colour merges
// with it in the labels, but its outline still shows in the image: shading, brightness and saturation differ at its
// limb. The circles are several and not all balls; pairing across the images (size and epipolar), the model's
// distances and the GA's fitness sort them out.
constexpr std::size_t kMaxMergedPieces = 3;  // per colour and image, the largest
constexpr int kMaxCirclesPerPiece = 4;
constexpr int kMaxCirclesPredicted = 2;      // where a pose puts a ball: its circle, or one inside or around it
constexpr int kMaxPieceSide = 160;           // px: larger pieces (a sky, a wall of the colour) are not searched
constexpr double kMinCircleSupport = 0.45;   // detail::outlineSupport of a circle kept
constexpr double kMinCircleRadius = 5.0;     // px, where nothing says where a ball is
constexpr double kMinPredictedRadius = 3.0;  // px, around where a pose puts it
constexpr double kPredictedReach = 1.5;      // radii around there
constexpr double kPredictedSupport = 0.6;    // the predicted circle, polished, is the ball's from this support
constexpr double kPredictedShift = 0.5;      // radii it may have moved

void addOutlineCircles(const cv::Mat& image, const cv::Mat& bits, cv::Rect box, std::uint8_t bit, double r_lo,
                       double r_hi, int max_circles, std::vector<Blob>* blobs)
{
  box = cv::Rect(box.x - 2, box.y - 2, box.width + 4, box.height + 4) & cv::Rect(0, 0, bits.cols, bits.rows);
  r_hi = std::min(r_hi, 0.5 * std::max(box.width, box.height));
  if (box.width < 2.0 * r_lo || box.height < 2.0 * r_lo || box.width > kMaxPieceSide || box.height > kMaxPieceSide ||
      r_hi < r_lo)
  {
    return;
  }
  for (const detail::OutlineCircle& k :
       detail::findOutlineCircles(image, bits, bit, box, r_lo, r_hi, kMinCircleSupport, max_circles))
  {
    blobs->push_back({k.c, k.radius_px});
  }
}

// The poses of the blobs `blobs` (per image, per colour index): each sphere's points, their assignments and each
// assignment's alignment.
std::vector<std::vector<Point>> spherePoints(const EvaluationSetup& setup,
                                             const std::vector<std::vector<Blob>> blobs[2],
                                             const std::vector<int>& colour_of, const BlobSeedOptions& o)
{
  std::vector<std::vector<Point>> pts(setup.spheres.size());
  for (std::size_t i = 0; i < setup.spheres.size(); ++i)
  {
    const int c = colour_of[i];
    pts[i] = pointsOf(setup.rig, setup.spheres[i], blobs[0][c], blobs[1][c], o);
  }
  return pts;
}

// The distance tolerance between two spheres' points.
double pairTolerance(const EvaluationSetup& setup, int i, int j, const Point& a, const Point& b)
{
  const double d = (setup.spheres[i].center - setup.spheres[j].center).norm();
  return 0.1 * d + 2.5 * std::hypot(a.sigma_m, b.sigma_m);
}

std::vector<Pose> posesOf(const EvaluationSetup& setup, const std::vector<std::vector<Point>>& pts,
                          const std::vector<int>& colour_of, const BlobSeedOptions& o, Assignment* best = nullptr)
{
  if (best)
  {
    *best = Assignment();
  }
  std::vector<Pose> seeds;
  const int ns = static_cast<int>(setup.spheres.size());
  int with_points = 0;
  for (const auto& p : pts)
  {
    with_points += p.empty() ? 0 : 1;
  }
  if (with_points < 3)
  {
    return seeds;
  }

  // Every assignment of points (or none) to spheres whose pairwise distances match the model's, with at least
  // three spheres: a depth-first walk, at most (kMaxPointsPerSphere + 1)^spheres leaves, pruned by each pair.
  std::vector<Assignment> found;
  std::vector<int> choice(static_cast<std::size_t>(ns), -1);
  const auto walk = [&](auto&& self, int i, int present, double cost) -> void
  {
    if (present + (ns - i) < 3 || found.size() > 4096)
    {
      return;
    }
    if (i == ns)
    {
      found.push_back({choice, present, cost});
      return;
    }
    const auto& mine = pts[static_cast<std::size_t>(i)];
    for (int k = 0; k < static_cast<int>(mine.size()); ++k)
    {
      double add = 0.0;
      bool ok = true;
      for (int j = 0; j < i && ok; ++j)
      {
        const int cj = choice[static_cast<std::size_t>(j)];
        if (cj < 0)
        {
          continue;
        }
        const Point& a = mine[static_cast<std::size_t>(k)];
        const Point& b = pts[static_cast<std::size_t>(j)][static_cast<std::size_t>(cj)];
        // Two spheres of one colour cannot share a blob.
        if (colour_of[static_cast<std::size_t>(i)] == colour_of[static_cast<std::size_t>(j)] &&
            (a.left == b.left || a.right == b.right))
        {
          ok = false;
          break;
        }
        const double d = (setup.spheres[i].center - setup.spheres[j].center).norm();
        const double e = ((a.p - b.p).norm() - d) / pairTolerance(setup, i, j, a, b);
        ok = std::abs(e) <= 1.0;
        add += e * e;
      }
      if (ok)
      {
        choice[static_cast<std::size_t>(i)] = k;
        self(self, i + 1, present + 1, cost + add);
      }
    }
    choice[static_cast<std::size_t>(i)] = -1;
    self(self, i + 1, present, cost);
  };
  walk(walk, 0, 0, 0.0);
  std::sort(found.begin(), found.end(),
            [](const Assignment& a, const Assignment& b)
            { return a.present > b.present || (a.present == b.present && a.cost < b.cost); });
  if (best && !found.empty())
  {
    *best = found.front();
  }

  // Best first, each assignment's alignment and then (an occluded ball's point may be centimetres off in depth)
  // those leaving one of its spheres out, so that one bad point does not spoil every seed.
  const auto add = [&](const Pose& p)
  {
    for (const Pose& q : seeds)
    {
      if ((q.t - p.t).norm() < 1e-3 && q.q.angularDistance(p.q) < 0.01)
      {
        return;
      }
    }
    seeds.push_back(p);
  };
  for (const Assignment& a : found)
  {
    for (int skip = -1; skip < ns; ++skip)
    {
      if (static_cast<int>(seeds.size()) >= o.max_seeds)
      {
        return seeds;
      }
      if (skip >= 0 && (a.point[static_cast<std::size_t>(skip)] < 0 || a.present <= 3))
      {
        continue;
      }
      Pose p;
      if (align(setup, pts, a.point, skip, &p))
      {
        add(p);
      }
    }
  }
  return seeds;
}

// Poses through two spheres' points: where no three spheres' blobs pair up (balls merged with background of their
// colour), two that do fix the pose but for a turn about the line through them. The turn is swept in kSweepSteps,
// then halved twice about the best, scored by the other spheres' support in both images; each pair of points
// consistent with the model's distance gives its best turn, and the best-supported of those are the seeds.
constexpr int kSweepSteps = 36;
// The mean outline support, over the other balls and both images, from which a sweep's best pose is clear.
constexpr double kSweepClear = 0.6;

std::vector<Pose> sweepSeeds(const EvaluationSetup& setup, const std::vector<std::vector<Point>>& pts,
                             const std::vector<int>& colour_of, const LabelImage labels[2], const BlobSeedOptions& o,
                             double* best_score = nullptr)
{
  struct Candidate
  {
    Pose pose;
    double score;
  };
  std::vector<Candidate> found;
  const int ns = static_cast<int>(setup.spheres.size());
  // Each pose scored by the other spheres' outline support, leaving out the rays it puts under a nearer sphere (a
  // ball half hidden behind another scores by the arc that shows, as the refinement judges it).
  // Per camera, each sphere's disc (centre, largest semi-axis or -1 where not seen), semi-axes and range. The two
  // spheres on the axis stay put as the pose turns about it: theirs are projected once per pair (`fixAxis`).
  std::vector<Eigen::Vector3d> disc[2], in_front;
  std::vector<Eigen::Vector2d> radii[2];
  std::vector<double> ranges[2];
  for (int cam = 0; cam < 2; ++cam)
  {
    disc[cam].resize(static_cast<std::size_t>(ns));
    radii[cam].resize(static_cast<std::size_t>(ns));
    ranges[cam].resize(static_cast<std::size_t>(ns));
  }
  const auto project = [&](const Pose& pose, int cam, std::size_t k)
  { detail::sphereDisc(setup, pose, cam, k, &disc[cam][k], &radii[cam][k], &ranges[cam][k]); };
  const auto fixAxis = [&](const Pose& pose, int i, int j)
  {
    for (int cam = 0; cam < 2; ++cam)
    {
      project(pose, cam, static_cast<std::size_t>(i));
      project(pose, cam, static_cast<std::size_t>(j));
    }
  };
  const auto score = [&](const Pose& pose, int i, int j)
  {
    double sum = 0.0;
    for (int cam = 0; cam < 2; ++cam)
    {
      for (std::size_t k = 0; k < disc[cam].size(); ++k)
      {
        if (static_cast<int>(k) != i && static_cast<int>(k) != j)
        {
          project(pose, cam, k);
        }
      }
      for (std::size_t k = 0; k < disc[cam].size(); ++k)
      {
        if (static_cast<int>(k) == i || static_cast<int>(k) == j || !(disc[cam][k].z() > 0.0))
        {
          continue;
        }
        detail::discsInFront(disc[cam], ranges[cam], k, &in_front);
        sum +=
            detail::outlineSupport(o.images[cam], labels[cam].bits, setup.spheres[k].color_bit, disc[cam][k].head<2>(),
                                   radii[cam][k].x(), radii[cam][k].y(), in_front.empty() ? nullptr : &in_front);
      }
    }
    return sum;
  };
  for (int i = 0; i < ns; ++i)
  {
    for (int j = i + 1; j < ns; ++j)
    {
      const Eigen::Vector3d ci = setup.spheres[static_cast<std::size_t>(i)].center,
                            cj = setup.spheres[static_cast<std::size_t>(j)].center;
      const double d = (cj - ci).norm();
      if (d < 1e-6)
      {
        continue;
      }
      for (const Point& a : pts[static_cast<std::size_t>(i)])
      {
        for (const Point& b : pts[static_cast<std::size_t>(j)])
        {
          if (colour_of[static_cast<std::size_t>(i)] == colour_of[static_cast<std::size_t>(j)] &&
              (a.left == b.left || a.right == b.right))
          {
            continue;
          }
          const double dist = (b.p - a.p).norm();
          if (std::abs(dist - d) > pairTolerance(setup, i, j, a, b))
          {
            continue;
          }
          const Eigen::Vector3d axis = (b.p - a.p) / dist;
          const Eigen::Quaterniond q0 = Eigen::Quaterniond::FromTwoVectors((cj - ci) / d, axis);
          const Eigen::Vector3d mid_w = 0.5 * (a.p + b.p), mid_m = 0.5 * (ci + cj);
          const auto at = [&](double theta)
          {
            Pose p;
            p.q = (Eigen::Quaterniond(Eigen::AngleAxisd(theta, axis)) * q0).normalized();
            p.t = mid_w - p.q * mid_m;
            return p;
          };
          fixAxis(at(0.0), i, j);
          double best_theta = 0.0, best = -1.0;
          for (int k = 0; k < kSweepSteps; ++k)
          {
            const double theta = 2.0 * M_PI * k / kSweepSteps;
            const double v = score(at(theta), i, j);
            if (v > best)
            {
              best = v;
              best_theta = theta;
            }
          }
          for (double step = M_PI / kSweepSteps; step > 0.2 * M_PI / kSweepSteps; step *= 0.5)
          {
            const double centre = best_theta;
            for (const double theta : {centre - step, centre + step})
            {
              const double v = score(at(theta), i, j);
              if (v > best)
              {
                best = v;
                best_theta = theta;
              }
            }
          }
          if (best > 0.0)
          {
            found.push_back({at(best_theta), best});
          }
        }
      }
    }
  }
  std::sort(found.begin(), found.end(), [](const Candidate& x, const Candidate& y) { return x.score > y.score; });
  if (best_score)
  {
    *best_score = found.empty() ? 0.0 : found.front().score;
  }
  std::vector<Pose> seeds;
  for (const Candidate& c : found)
  {
    if (static_cast<int>(seeds.size()) >= o.max_seeds)
    {
      break;
    }
    const bool seen = std::any_of(seeds.begin(), seeds.end(),
                                  [&](const Pose& q)
                                  { return (q.t - c.pose.t).norm() < 2e-3 && q.q.angularDistance(c.pose.q) < 0.03; });
    if (!seen)
    {
      seeds.push_back(c.pose);
    }
  }
  return seeds;
}

}  // namespace

// What the outline search needs of the blob stage: the blobs, the pieces a merged ball can hide in, the best
// assignment and its poses.
struct BlobSeeder::State
{
  const EvaluationSetup& setup;
  const LabelImage* labels;
  BlobSeedOptions o;
  int ns = 0;
  std::vector<std::uint8_t> bits;  // the colour bits, each once
  std::vector<int> colour_of;      // each sphere's index into bits
  double r_lo = 0.0, r_hi = 0.0;   // px: the radii a ball can have in the depth range
  std::vector<std::vector<Blob>> blobs[2];
  struct Piece
  {
    cv::Rect box;
    bool round;
  };
  std::vector<std::vector<Piece>> boxes[2];  // per image and colour: its largest pieces, largest first
  Assignment best;
  std::vector<Pose> poses;  // the blobs' own
  bool cut = false;         // out_of_time left a piece unsearched

  State(const EvaluationSetup& s, const LabelImage l[2], const BlobSeedOptions& options)
      : setup(s), labels(l), o(options)
  {
  }
};

BlobSeeder::BlobSeeder(const EvaluationSetup& setup, const LabelImage labels[2], const BlobSeedOptions& o)
    : state_(std::make_unique<State>(setup, labels, o))
{
  State& st = *state_;
  const int ns = st.ns = static_cast<int>(setup.spheres.size());
  if (o.max_seeds <= 0 || ns < 3 || labels[0].bits.empty() || labels[1].bits.empty())
  {
    st.ns = 0;
    return;
  }
  // Each sphere's colour bit by index, and per bit the largest image radius of one of its balls: its sphere at
  // the near end of the depth range.
  std::vector<double> max_radius;
  st.colour_of.resize(static_cast<std::size_t>(ns));
  const double f = std::max(setup.rig.fx(0), setup.rig.fx(1));
  for (int i = 0; i < ns; ++i)
  {
    const auto& s = setup.spheres[static_cast<std::size_t>(i)];
    const auto at = std::find(st.bits.begin(), st.bits.end(), s.color_bit);
    const std::size_t c = static_cast<std::size_t>(at - st.bits.begin());
    if (at == st.bits.end())
    {
      st.bits.push_back(s.color_bit);
      max_radius.push_back(0.0);
    }
    st.colour_of[static_cast<std::size_t>(i)] = static_cast<int>(c);
    const double near = std::max(o.z_min - (s.center.norm() + s.radius), 2.0 * s.radius);
    max_radius[c] = std::max(max_radius[c], kMaxRadiusRatio * f * s.radius / near + 2.0);
  }
  // The radii a ball can have in the depth range, for the circles in its outline (kMinCircleRadius at least: a
  // smaller circle's outline is a few pixels, which texture matches anywhere).
  for (const auto& s : setup.spheres)
  {
    const double reach = s.center.norm() + s.radius;
    const double lo = 0.8 * f * s.radius / (o.z_max + reach);
    st.r_lo = st.r_lo > 0.0 ? std::min(st.r_lo, lo) : lo;
    st.r_hi = std::max(st.r_hi, f * s.radius / std::max(o.z_min - reach, 2.0 * s.radius));
  }
  st.r_lo = std::max(st.r_lo, kMinCircleRadius);
  // Blobs per colour bit and image, from one scan of each image, and the boxes of each colour's largest pieces:
  // where a ball merged with its colour's background can be.
  for (int cam = 0; cam < 2; ++cam)
  {
    std::size_t c = 0;
    for (std::vector<Group>& pieces : piecesOf(labels[cam].bits, st.bits, o.min_pixels))
    {
      // Where a ball can have merged with background of its colour: the largest pieces not smaller than the
      // smallest ball.
      std::vector<std::size_t> order;
      for (std::size_t k = 0; k < pieces.size(); ++k)
      {
        if (pieces[k].area >= M_PI * st.r_lo * st.r_lo)
        {
          order.push_back(k);
        }
      }
      const std::size_t largest = std::min(order.size(), kMaxMergedPieces);
      std::partial_sort(order.begin(), order.begin() + static_cast<std::ptrdiff_t>(largest), order.end(),
                        [&](std::size_t a, std::size_t b) { return pieces[a].area > pieces[b].area; });
      st.boxes[cam].emplace_back();
      for (std::size_t k = 0; k < largest; ++k)
      {
        st.boxes[cam].back().push_back({pieces[order[k]].box, isRound(pieces[order[k]])});
      }
      st.blobs[cam].push_back(blobsOf(std::move(pieces), o, max_radius[c++]));
    }
  }
  st.poses = posesOf(setup, spherePoints(setup, st.blobs, st.colour_of, o), st.colour_of, o, &st.best);
}

BlobSeeder::~BlobSeeder() = default;

const std::vector<Pose>& BlobSeeder::blobPoses() const { return state_->poses; }

bool BlobSeeder::cut() const { return state_->cut; }

bool BlobSeeder::canSearchOutlines(bool trust_blobs) const
{
  const State& st = *state_;
  if (st.ns == 0 || (trust_blobs && st.best.present == st.ns))
  {
    return false;
  }
  for (int cam = 0; cam < 2; ++cam)
  {
    const cv::Mat& image = st.o.images[cam];
    if (image.empty() || image.size() != st.labels[cam].bits.size() || image.depth() != CV_8U ||
        (image.channels() != 3 && image.channels() != 4))
    {
      return false;
    }
  }
  return true;
}

std::vector<Pose> BlobSeeder::withOutlines(bool trust_blobs, const Pose* hint)
{
  if (!canSearchOutlines(trust_blobs))
  {
    return blobPoses();
  }
  State& st = *state_;
  const EvaluationSetup& setup = st.setup;
  const BlobSeedOptions& o = st.o;
  const LabelImage* labels = st.labels;
  const int ns = st.ns;
  auto& blobs = st.blobs;
  // Where three or more spheres' blobs agree (and their poses are trusted), each sphere's image where their pose
  // puts it (centre, mean radius).
  const bool agreed = trust_blobs && st.best.present >= 3 && !st.poses.empty();
  std::vector<std::array<Eigen::Vector3d, 2>> image_of(static_cast<std::size_t>(ns));
  const Pose* agreed_pose = hint ? hint : (agreed ? &st.poses.front() : nullptr);
  for (int i = 0; i < ns && agreed; ++i)
  {
    const auto& s = setup.spheres[static_cast<std::size_t>(i)];
    for (int cam = 0; cam < 2; ++cam)
    {
      Eigen::Vector2d uv;
      double rx = 0.0, ry = 0.0;
      const bool seen = setup.rig.projectSphere(cam, agreed_pose->apply(s.center), s.radius, &uv, &rx, &ry);
      image_of[static_cast<std::size_t>(i)][static_cast<std::size_t>(cam)] =
          seen ? Eigen::Vector3d(uv.x(), uv.y(), 0.5 * (rx + ry)) : Eigen::Vector3d::Zero();
    }
  }
  // The spheres they lack are there, merged with background of their colour or hidden: circles are looked for
  // there first, of about the size the pose predicts.
  for (int i = 0; i < ns && agreed; ++i)
  {
    const std::size_t c = static_cast<std::size_t>(st.colour_of[static_cast<std::size_t>(i)]);
    for (int cam = 0; cam < 2 && st.best.point[static_cast<std::size_t>(i)] < 0; ++cam)
    {
      const Eigen::Vector3d& at = image_of[static_cast<std::size_t>(i)][static_cast<std::size_t>(cam)];
      const double r = at.z();
      if (r > 0.0)
      {
        // The predicted circle itself, brought to its best support, where that stays near it; the gradient's votes
        // over the area around it only where it does not.
        const double r_lo = std::max(kMinPredictedRadius, 0.75 * r), r_hi = 1.3 * r;
        const Eigen::Vector2d c0(at.x(), at.y());
        const detail::OutlineCircle k =
            detail::polishOutlineCircle(o.images[cam], labels[cam].bits, st.bits[c], {c0, r, 0.0}, r_lo, r_hi);
        if (k.support >= kPredictedSupport && (k.c - c0).norm() <= kPredictedShift * r)
        {
          blobs[cam][c].push_back({k.c, k.radius_px});
          continue;
        }
        const int reach = static_cast<int>(std::ceil(kPredictedReach * r));
        const cv::Rect box(static_cast<int>(at.x()) - reach, static_cast<int>(at.y()) - reach, 2 * reach + 1,
                           2 * reach + 1);
        addOutlineCircles(o.images[cam], labels[cam].bits, box, st.bits[c], r_lo, r_hi, kMaxCirclesPredicted,
                          &blobs[cam][c]);
      }
    }
  }
  // Then, while spheres are still missing, a round piece of a ball's predicted size in the colour of a sphere
  // they found is that ball: only the rest can hide a merged one.
  std::vector<double> predicted[2] = {std::vector<double>(st.bits.size(), 0.0),
                                      std::vector<double>(st.bits.size(), 0.0)};
  bool whole = !agreed;
  if (agreed)
  {
    Assignment best;
    std::vector<Pose> completed = posesOf(setup, spherePoints(setup, blobs, st.colour_of, o), st.colour_of, o, &best);
    // With every sphere now, those are the poses.
    if (best.present == ns && !completed.empty())
    {
      return completed;
    }
    whole = best.present < ns;
    // (The circles can push a blob's point out of a sphere's few, so the assignment may now be another, or none.)
    for (std::size_t i = 0; i < best.point.size(); ++i)
    {
      for (int cam = 0; cam < 2 && best.point[i] >= 0; ++cam)
      {
        predicted[cam][static_cast<std::size_t>(st.colour_of[i])] = image_of[i][static_cast<std::size_t>(cam)].z();
      }
    }
  }
  // The sweep's poses, then the assignments' of the same points, up to max_seeds.
  const auto withAssignments = [&](std::vector<Pose> seeds, const std::vector<std::vector<Point>>& pts)
  {
    for (const Pose& p : posesOf(setup, pts, st.colour_of, o))
    {
      if (static_cast<int>(seeds.size()) < o.max_seeds)
      {
        seeds.push_back(p);
      }
    }
    return seeds;
  };
  // Two balls that still form blobs fix the pose but for a turn about the line through them, which the other
  // balls' outlines settle: where that sweep over the points so far finds a pose whose other balls stand out
  // clearly in both images, the pieces need no search.
  if (whole && trust_blobs)
  {
    double best_score = 0.0;
    const std::vector<std::vector<Point>> pts = spherePoints(setup, blobs, st.colour_of, o);
    std::vector<Pose> seeds = sweepSeeds(setup, pts, st.colour_of, labels, o, &best_score);
    if (best_score >= kSweepClear * 2 * (ns - 2))
    {
      return withAssignments(std::move(seeds), pts);
    }
  }
  const auto ball = [&](int cam, std::size_t c, const State::Piece& p)
  {
    const double r = predicted[cam][c], half = 0.5 * std::max(p.box.width, p.box.height);
    return p.round && r > 0.0 && half > 0.7 * r && half < 1.4 * r;
  };
  // Otherwise (or if that found none of them) each colour's largest piece in both images first, then the second
  // largest, ..., until the time share is spent.
  for (std::size_t k = 0; k < kMaxMergedPieces && whole; ++k)
  {
    for (std::size_t c = 0; c < st.bits.size(); ++c)
    {
      for (int cam = 0; cam < 2; ++cam)
      {
        if (k >= st.boxes[cam][c].size() || ball(cam, c, st.boxes[cam][c][k]))
        {
          continue;
        }
        if (st.cut || (o.out_of_time && o.out_of_time()))
        {
          st.cut = true;
          continue;
        }
        addOutlineCircles(o.images[cam], labels[cam].bits, st.boxes[cam][c][k].box, st.bits[c], st.r_lo, st.r_hi,
                          kMaxCirclesPerPiece, &blobs[cam][c]);
      }
    }
  }
  const std::vector<std::vector<Point>> pts = spherePoints(setup, blobs, st.colour_of, o);
  return withAssignments(sweepSeeds(setup, pts, st.colour_of, labels, o), pts);
}

std::vector<Pose> blobSeeds(const EvaluationSetup& setup, const LabelImage labels[2], const BlobSeedOptions& o)
{
  BlobSeeder seeder(setup, labels, o);
  return seeder.canSearchOutlines() ? seeder.withOutlines() : seeder.blobPoses();
}

}  // namespace stereo_ga_pose
