// Pose hypotheses for a cold search from the colour blobs in the label images: each ball's colour blobs are
// paired across the two images (epipolar and size consistent), triangulated, combined into assignments of blobs to
// the model's spheres whose distances match the model's, and each assignment of three or more spheres gives the
// rigid alignment (Kabsch) of the model onto its points. They go into the first population of a cold search's
// first attempt; the GA's fitness then decides, so a distractor's blob costs nothing but a seat in the population.
// Where a ball is half hidden (a pole across it), its blob's centroid is pulled off and the GA, started far away,
// rarely finds such a pose from random individuals; started near it, it does.
#pragma once

#include <functional>
#include <memory>
#include <opencv2/core.hpp>
#include <vector>

#include "stereo_ga_pose/core/evaluation.h"
#include "stereo_ga_pose/core/label_image.h"
#include "stereo_ga_pose/core/pose.h"

namespace stereo_ga_pose
{
struct BlobSeedOptions
{
  int max_seeds = 8;   // at most this many poses (0: none)
  double z_min = 0.3;  // depth range of the object origin (the search's), metres
  double z_max = 2.0;
  int max_blobs = 4;   // largest blobs per colour and image considered
  int min_pixels = 4;  // smaller blobs are noise
  /// The colour images beside the labels (8-bit, 3 or 4 channels, the labels' size), or empty. Where the blobs give
  /// no pose with every sphere (balls merged with background of their own colour), circles of high outline support
  /// in the images (core/outline.h) stand in as their colour's blobs, and poses are swept about the line through
  /// two spheres' blobs, scored by the other spheres' outline support.
  cv::Mat images[2];
  /// Checked before each search for circles: true ends it (the frame's time share for seeds is spent); null: never.
  std::function<bool()> out_of_time;
};

/// The blob stage in two steps, so that a search can stop after the cheap one. The constructor scans both label
/// images once and pairs the blobs (blobPoses()). Where no assignment holds every sphere, withOutlines() looks for
/// the missing balls' circles in the colour images (where the blobs' pose puts them, then in their colour's largest
/// pieces) and sweeps poses through two spheres' points: several times the cost, for balls merged with background
/// of their own colour. `labels` must outlive the seeder.
class BlobSeeder
{
 public:
  BlobSeeder(const EvaluationSetup& setup, const LabelImage labels[2], const BlobSeedOptions& options);
  ~BlobSeeder();
  BlobSeeder(const BlobSeeder&) = delete;
  BlobSeeder& operator=(const BlobSeeder&) = delete;

  /// The poses of the blobs alone, as blobSeeds() describes.
  const std::vector<Pose>& blobPoses() const;
  /// True where both colour images are usable and the blobs' best assignment lacks a sphere (or, with
  /// `trust_blobs` false, whatever it holds): withOutlines() can add to blobPoses().
  bool canSearchOutlines(bool trust_blobs = true) const;
  /// The poses with the outlines' circles as blobs (blobPoses() where canSearchOutlines() is false). With
  /// `trust_blobs` false (the blobs' poses were judged and none holds: blobs of background that happen to sit at
  /// the model's distances), no circle is looked for where their pose puts a ball: every colour's largest pieces
  /// are searched. Call it once, or a second time with `trust_blobs` false after a first with it true: the circles
  /// found the first time stay, and every colour's largest pieces are searched too.
  /// `hint`: the blobs' best pose as the caller refined it, if it has one, from which the missing balls are
  /// predicted (else the blobs' own best alignment).
  std::vector<Pose> withOutlines(bool trust_blobs = true, const Pose* hint = nullptr);
  /// True once out_of_time has left one of the pieces withOutlines() searches unsearched: its poses may lack a
  /// rival that the whole search would have found.
  bool cut() const;

 private:
  struct State;
  std::unique_ptr<State> state_;
};

/// Up to `max_seeds` distinct poses, the most spheres and the best-matching distances first. Empty for a model
/// without spheres, fewer than three spheres in view of both cameras, or no consistent assignment.
/// (BlobSeeder's withOutlines() where it can search outlines, else its blobPoses().)
std::vector<Pose> blobSeeds(const EvaluationSetup& setup, const LabelImage labels[2], const BlobSeedOptions& options);

}  // namespace stereo_ga_pose
