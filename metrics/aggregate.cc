#include "metrics/aggregate.h"

#include <array>
#include <cmath>

#include "core/error.h"
#include "core/vocabulary.h"

namespace horti::metrics {
namespace {

constexpr std::array<std::pair<Dimension, const char*>, 9> kDimensionNames = {{
    {Dimension::kCategory, "category"},
    {Dimension::kEnv, "env"},
    {Dimension::kAgent, "agent"},
    {Dimension::kModel, "model"},
    {Dimension::kPromptPack, "prompt"},
    {Dimension::kMode, "mode"},
    {Dimension::kMap, "map"},
    {Dimension::kFewShot, "few_shot"},
    {Dimension::kLabel, "label"},
}};

// Mean of the means and mean of the stds of the non-empty summaries.
MeanStd AverageSummaries(const std::vector<const MeanStd*>& summaries) {
  MeanStd out;
  double mean = 0, std = 0;
  int groups = 0;
  for (const MeanStd* s : summaries) {
    if (s->n == 0) continue;
    mean += s->mean;
    std += s->std;
    out.n += s->n;
    ++groups;
  }
  if (groups == 0) return out;
  out.mean = mean / groups;
  out.std = std / groups;
  return out;
}

}  // namespace

const char* CategoryName(int category) {
  switch (category) {
    case 0:
      return "Single Plant - Single Target";
    case 1:
      return "Single Plant - Multiple Target";
    case 2:
      return "Multiple Plant - Single Target";
    case 3:
      return "Multiple Plant - Multiple Target";
    default:
      HORTI_UNREACHABLE("task category outside 0..3");
  }
}

GroupStats ComputeGroupStats(const std::vector<store::EpisodeRow>& episodes,
                             const SplReference& reference, const StatsOptions& options) {
  GroupStats g;
  std::vector<double> success, completion, spl, tool_calls_successful, tool_calls_all, tokens;
  double cost = 0;
  bool cost_known = options.prices != nullptr;
  for (const store::EpisodeRow& e : episodes) {
    if (!IsScored(e.termination)) {
      ++g.excluded;
      continue;
    }
    ++g.trials;
    success.push_back(e.success ? 100.0 : 0.0);
    completion.push_back(100.0 * e.completion);
    tool_calls_all.push_back(e.tool_calls);
    tokens.push_back(static_cast<double>(e.total_tokens));
    if (e.success) {
      ++g.successes;
      tool_calls_successful.push_back(e.tool_calls);
    }
    const std::optional<double> term = SplTerm(e, reference);
    if (!term) ++g.spl_unreferenced;
    spl.push_back(100.0 * term.value_or(0.0));
    if (cost_known) {
      const std::optional<double> c = EpisodeCostUsd(e, *options.prices);
      cost_known = c.has_value();
      cost += c.value_or(0);
    }
  }
  if (g.trials == 0) return g;
  g.success_rate_pct = ComputeMeanStd(success).mean;
  g.completion_pct = ComputeMeanStd(completion);
  g.spl_pct = ComputeMeanStd(spl).mean;
  g.spl_na = g.successes > 0 && g.spl_unreferenced == g.successes;
  g.tool_calls_successful = ComputeMeanStd(tool_calls_successful);
  g.tool_calls_all = ComputeMeanStd(tool_calls_all);
  g.total_tokens = ComputeMeanStd(tokens);
  if (cost_known) g.cost_usd = cost / g.trials;
  if (options.bootstrap) {
    const std::vector<Interval> ci =
        BootstrapMeanIntervals({success, completion, spl}, options.bootstrap_options);
    g.intervals = GroupIntervals{ci[0], ci[1], ci[2]};
  }
  return g;
}

GroupStats AverageOverCategories(const std::vector<GroupStats>& categories) {
  GroupStats out;
  std::vector<const GroupStats*> present;
  for (const GroupStats& c : categories) {
    out.excluded += c.excluded;
    if (c.trials == 0) continue;
    present.push_back(&c);
    out.trials += c.trials;
    out.successes += c.successes;
    out.spl_unreferenced += c.spl_unreferenced;
    out.spl_na = out.spl_na || c.spl_na;
  }
  if (present.empty()) return out;
  const double count = static_cast<double>(present.size());
  std::vector<const MeanStd*> successful, all, completion, tokens;
  bool cost_known = true;
  double cost = 0;
  for (const GroupStats* c : present) {
    out.success_rate_pct += c->success_rate_pct / count;
    out.spl_pct += c->spl_pct / count;
    successful.push_back(&c->tool_calls_successful);
    all.push_back(&c->tool_calls_all);
    completion.push_back(&c->completion_pct);
    tokens.push_back(&c->total_tokens);
    cost_known = cost_known && c->cost_usd.has_value();
    cost += c->cost_usd.value_or(0) / count;
  }
  out.tool_calls_successful = AverageSummaries(successful);
  out.tool_calls_all = AverageSummaries(all);
  out.completion_pct = AverageSummaries(completion);
  out.total_tokens = AverageSummaries(tokens);
  if (cost_known) out.cost_usd = cost;
  return out;
}

const char* DimensionName(Dimension dimension) {
  for (const auto& [value, name] : kDimensionNames) {
    if (value == dimension) return name;
  }
  HORTI_UNREACHABLE("unknown Dimension");
}

std::optional<Dimension> ParseDimension(const std::string& name) {
  for (const auto& [value, text] : kDimensionNames) {
    if (name == text) return value;
  }
  return std::nullopt;
}

std::string DimensionValue(const store::EpisodeRow& e, Dimension dimension) {
  switch (dimension) {
    case Dimension::kCategory:
      return std::to_string(e.category);
    case Dimension::kEnv:
      return e.env;
    case Dimension::kAgent:
      return e.agent;
    case Dimension::kModel:
      return e.model;
    case Dimension::kPromptPack:
      return e.prompt_pack;
    case Dimension::kMode:
      return e.mode;
    case Dimension::kMap:
      return e.map;
    case Dimension::kFewShot:
      return e.few_shot ? "true" : "false";
    case Dimension::kLabel:
      return e.label;
  }
  HORTI_UNREACHABLE("unknown Dimension");
}

}  // namespace horti::metrics
