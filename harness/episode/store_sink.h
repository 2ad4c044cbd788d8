#pragma once

#include <cstdint>
#include <string>

#include "harness/episode/episode_runner.h"
#include "harness/store/store.h"
#include "tasks/task.h"

namespace horti::episode {

// Writes an episode into the results store as it runs: the subgoals when it begins, every step
// (committed one by one), subgoal achievements and skips, tip captures (image blob + ground
// truth), and the outcome.
class StoreSink : public EpisodeSink {
 public:
  // Begins episode (run_id, task.id, repeat) in `store` (restarting it if a killed process left it
  // unfinished) and records its subgoals.
  StoreSink(store::Store& store, int64_t run_id, const tasks::Task& task, int repeat, uint64_t seed,
            const std::string& suite_hash);
  void OnStep(const StepRecord& step) override;
  void OnFinish(const EpisodeOutcome& outcome) override;
  int64_t episode_id() const { return episode_id_; }

 private:
  store::Store& store_;
  int64_t episode_id_ = 0;
};

// The judge's ground truth of a capture as JSON (visible objects, pixels, centroid offsets).
std::string CaptureTruthJson(const tools::TipCapture& capture);

}  // namespace horti::episode
