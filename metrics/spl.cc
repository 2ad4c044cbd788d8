#include "metrics/spl.h"

#include <algorithm>

#include "core/vocabulary.h"

namespace horti::metrics {

const char* SplReferenceRuleName(SplReferenceRule rule) {
  switch (rule) {
    case SplReferenceRule::kExpert:
      return "expert";
    case SplReferenceRule::kPaper:
      return "paper";
    case SplReferenceRule::kShortest:
      return "shortest";
  }
  return "?";
}

std::optional<SplReferenceRule> ParseSplReferenceRule(const std::string& name) {
  for (SplReferenceRule rule :
       {SplReferenceRule::kExpert, SplReferenceRule::kPaper, SplReferenceRule::kShortest}) {
    if (name == SplReferenceRuleName(rule)) return rule;
  }
  return std::nullopt;
}

SplReference SplReference::Build(const std::vector<store::EpisodeRow>& candidates,
                                 SplReferenceRule rule,
                                 const std::vector<ShippedReferences>& shipped) {
  SplReference reference;
  reference.rule_ = rule;
  if (rule == SplReferenceRule::kShortest) return reference;
  if (rule == SplReferenceRule::kExpert) reference.shipped_ = shipped;
  const char* agent =
      ToString(rule == SplReferenceRule::kExpert ? AgentKind::kExpert : AgentKind::kHuman);
  for (const store::EpisodeRow& e : candidates) {
    if (e.agent != agent || !e.success) continue;
    reference.lengths_.emplace(std::make_pair(e.env, e.task_id), e.traveled_m);  // keeps the first
  }
  return reference;
}

std::optional<double> SplReference::Find(const std::string& env, const std::string& task_id) const {
  const auto it = lengths_.find({env, task_id});
  if (it == lengths_.end()) return std::nullopt;
  return it->second;
}

const ShippedReferences* SplReference::ShippedFor(const store::EpisodeRow& episode) const {
  for (const ShippedReferences& s : shipped_) {
    if (s.env == episode.env && s.suite_hash == episode.suite_hash) return &s;
  }
  return nullptr;
}

std::optional<double> SplReference::For(const store::EpisodeRow& episode) const {
  if (rule_ == SplReferenceRule::kShortest) return episode.shortest_m;
  if (const std::optional<double> own = Find(episode.env, episode.task_id)) return own;
  if (const ShippedReferences* s = ShippedFor(episode)) return s->Find(episode.task_id);
  return std::nullopt;
}

ReferenceSource SplReference::SourceOf(const store::EpisodeRow& episode) const {
  if (rule_ == SplReferenceRule::kShortest) {
    return episode.shortest_m ? ReferenceSource::kEpisode : ReferenceSource::kNone;
  }
  if (Find(episode.env, episode.task_id)) return ReferenceSource::kDatabase;
  const ShippedReferences* s = ShippedFor(episode);
  if (s != nullptr && s->Find(episode.task_id)) return ReferenceSource::kShipped;
  return ReferenceSource::kNone;
}

std::optional<double> SplTerm(const store::EpisodeRow& episode, const SplReference& reference) {
  if (!episode.success) return 0.0;
  const std::optional<double> l = reference.For(episode);
  if (!l || *l <= 0) return std::nullopt;
  return *l / std::max(*l, episode.traveled_m);
}

}  // namespace horti::metrics
