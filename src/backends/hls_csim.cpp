#include "stereo_ga_pose/backends/hls_csim.h"

#include <algorithm>

#include "sgp_fitness.h"
#include "sgp_ga.h"
#include "stereo_ga_pose/backends/device_buffers.h"

namespace stereo_ga_pose
{
void HlsCsimBackend::configure(const EvaluationSetup& setup)
{
  setup_ = setup;
  config_ = device_buffers::packConfig(setup);
  ++transfers_;
}

void HlsCsimBackend::upload(const LabelImage& left, const LabelImage& right)
{
  labels_ = device_buffers::packLabels(setup_, left, right);
  labels_dirty_ = true;
  ++transfers_;
}

void HlsCsimBackend::evaluate(const std::vector<Pose>& poses, std::vector<StereoCounts>& counts)
{
  counts.clear();
  const std::size_t chunk = static_cast<std::size_t>(device_buffers::maxPopulation());
  for (std::size_t b = 0; b < poses.size(); b += chunk)
  {
    const std::vector<Pose> part(poses.begin() + b, poses.begin() + std::min(poses.size(), b + chunk));
    device_buffers::packPoses(part, poses_);
    counts_.assign(part.size() * SGP_COUNTS_SIZE, 0);
    sgp_fitness(config_.data(), labels_.data(), poses_.data(), counts_.data(), static_cast<int>(part.size()),
                labels_dirty_ ? 1 : 0);
    labels_dirty_ = false;
    transfers_ += 2;
    std::vector<StereoCounts> c;
    device_buffers::unpackCounts(counts_, setup_, c);
    counts.insert(counts.end(), c.begin(), c.end());
  }
}

void HlsGaCsimBackend::configure(const EvaluationSetup& setup)
{
  HlsCsimBackend::configure(setup);
  label_ids_.clear();
}

bool HlsGaCsimBackend::runGeneticSearch(const GaRequest& req, GaOutcome* out)
{
  const int n = static_cast<int>((*req.gu)[SGP_GU_POPULATION]);
  if (n > SGP_HLS_GA_MAX_POP || (*req.gu)[SGP_GU_NUM_ANCHORS] > SGP_GA_MAX_ANCHORS)
  {
    return false;  // beyond the kernel's BRAM: the host GA runs it, with the same outcome
  }
  if (gu_ != *req.gu)
  {
    gu_ = *req.gu;
    ++transfers_;
  }
  std::vector<double> gd(SGP_GD_SIZE, 0.0);
  std::copy(req.gd->begin(), req.gd->end(), gd.begin());
  if (gd_ != gd)
  {
    gd_ = gd;
    ++transfers_;
  }
  std::vector<int> level_out;
  int final_out = 0;
  std::vector<double> res(static_cast<std::size_t>(device_buffers::gaOutputLayout(req, n, &level_out, &final_out)));
  run_in_.resize(std::max(run_in_.size(), req.levels.size()));
  std::vector<std::uint64_t> ids;
  for (std::size_t l = 0; l < req.levels.size(); ++l)
  {
    const GaLevelRequest& lv = req.levels[l];
    int num_seeds = 0;
    const std::vector<double> in = device_buffers::gaRunInput(req, l, n, &num_seeds);
    if (run_in_[l] != in)
    {
      run_in_[l] = in;
      ++transfers_;
    }
    if (lv.labels_id == 0 || std::find(label_ids_.begin(), label_ids_.end(), lv.labels_id) == label_ids_.end())
    {
      ++transfers_;
    }
    ids.push_back(lv.labels_id);
    labels_ = device_buffers::packLabels(setup_, *lv.left, *lv.right);
    sgp_ga(config_.data(), labels_.data(), gu_.data(), gd_.data(), run_in_[l].data(), num_seeds, l > 0 ? 1 : 0, lv.run,
           lv.generations, lv.stop_fitness, setup_.pointsPerCamera(), res.data(), level_out[l], final_out);
  }
  label_ids_ = ids;
  ++transfers_;  // the result read
  device_buffers::unpackGaOutcome(req, res, level_out, final_out, n, setup_, out);
  labels_dirty_ = true;  // evaluate() scores on the last level's labels, reloaded on chip
  return true;
}

}  // namespace stereo_ga_pose
