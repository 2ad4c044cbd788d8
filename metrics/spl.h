#pragma once

// Success weighted by path length, SPL = (1/N) sum_i S_i * l_i / max(l_i, p_i) (Batra et al.
// 2020), with p_i the distance the episode drove and l_i a reference path length for its task.
// The paper's l_i is not the shortest path but the distance a reference operator drove on the
// same task (paper, "Metrics"); kShortest is Batra's own: the shortest path, as computed when the
// episode ran.

#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "harness/store/store.h"
#include "tasks/spl_references.h"

namespace horti::metrics {

enum class SplReferenceRule {
  // l_i = the distance of the first successful episode of agent "expert" on the same env and
  // task_id (lowest episode id).
  kExpert,
  // l_i = the distance of the first successful episode of agent "human" on the same env and
  // task_id among the episodes the table reports (so a noisy-map table uses the noisy-map human
  // runs): the rule of the authors' evaluation.
  kPaper,
  // l_i = the episode's own shortest_m: the shortest path from its start that achieves its
  // navigation subgoals, over the best order and choice of plants, on its map's planning grid
  // (harness/episode/shortest_reference.h). Episodes without one (imports; databases written
  // before schema 3) have no reference.
  kShortest,
};
const char* SplReferenceRuleName(SplReferenceRule rule);  // "expert", "paper", "shortest"
// The rule named `name`, nullopt for any other name.
std::optional<SplReferenceRule> ParseSplReferenceRule(const std::string& name);

// The expert's reference lengths shipped beside each default suite (tasks/spl_references.h).
using ShippedReferences = tasks::SplReferences;

// Where an episode's reference length came from.
enum class ReferenceSource {
  kNone,      // it has none
  kDatabase,  // a reference agent's episode among the candidates
  kShipped,   // the shipped references of its suite (kExpert only)
  kEpisode,   // its own shortest_m (kShortest)
};

// Reference path lengths: per (env, task_id) under kExpert and kPaper, per episode under
// kShortest.
class SplReference {
 public:
  // kExpert, kPaper: the first successful episode of the rule's reference agent in `candidates`
  // (in their order, which LoadEpisodes gives by episode id) for each (env, task_id). kExpert
  // falls back on `shipped`: the shipped references of an episode's env whose suite hash equals
  // the episode's (a task of another suite with the same id is not the same task). kShortest:
  // needs no candidates.
  static SplReference Build(const std::vector<store::EpisodeRow>& candidates, SplReferenceRule rule,
                            const std::vector<ShippedReferences>& shipped = {});

  SplReferenceRule rule() const { return rule_; }
  // The reference length for `episode`, nullopt when there is none.
  std::optional<double> For(const store::EpisodeRow& episode) const;
  // Where For(episode) comes from.
  ReferenceSource SourceOf(const store::EpisodeRow& episode) const;
  // kExpert and kPaper: the length for (env, task_id), nullopt when there is none.
  std::optional<double> Find(const std::string& env, const std::string& task_id) const;
  size_t size() const { return lengths_.size(); }

 private:
  const ShippedReferences* ShippedFor(const store::EpisodeRow& episode) const;

  SplReferenceRule rule_ = SplReferenceRule::kExpert;
  std::map<std::pair<std::string, std::string>, double> lengths_;
  std::vector<ShippedReferences> shipped_;
};

// One episode's SPL term S_i * l_i / max(l_i, p_i), or nullopt when the episode succeeded but has
// no usable reference (none, or one of length 0, which cannot weigh a path: under kShortest, an
// episode whose start pose already achieved every navigation subgoal). Such terms count 0 in SPL,
// as in the authors' evaluation, and are counted so that reports can say so.
std::optional<double> SplTerm(const store::EpisodeRow& episode, const SplReference& reference);

}  // namespace horti::metrics
