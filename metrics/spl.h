#pragma once

// Success weighted by path length, SPL = (1/N) sum_i S_i * l_i / max(l_i, p_i) (Batra et al.
// 2020), with p_i the distance the episode drove and l_i a reference path length for its task:
// not the shortest path but the distance a reference operator drove on the same task (paper,
// "Metrics").

#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "harness/store/store.h"

namespace horti::metrics {

enum class SplReferenceRule {
  // l_i = the distance of the first successful episode of agent "expert" on the same env and
  // task_id (lowest episode id).
  kExpert,
  // l_i = the distance of the first successful episode of agent "human" on the same env and
  // task_id among the episodes the table reports (so a noisy-map table uses the noisy-map human
  // runs): the rule of the authors' evaluation.
  kPaper,
};
const char* SplReferenceRuleName(SplReferenceRule rule);  // "expert", "paper"

// Reference path lengths per (env, task_id).
class SplReference {
 public:
  // The first successful episode of the rule's reference agent in `candidates` (in their order,
  // which LoadEpisodes gives by episode id) for each (env, task_id).
  static SplReference Build(const std::vector<store::EpisodeRow>& candidates,
                            SplReferenceRule rule);

  std::optional<double> Find(const std::string& env, const std::string& task_id) const;
  size_t size() const { return lengths_.size(); }

 private:
  std::map<std::pair<std::string, std::string>, double> lengths_;
};

// One episode's SPL term S_i * l_i / max(l_i, p_i), or nullopt when the episode succeeded but has
// no usable reference (none, or one of length 0, which cannot weigh a path). Such terms count 0
// in SPL, as in the authors' evaluation, and are counted so that reports can say so.
std::optional<double> SplTerm(const store::EpisodeRow& episode, const SplReference& reference);

}  // namespace horti::metrics
