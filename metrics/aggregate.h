#pragma once

// The paper's metrics over a group of episodes: number of trials, success rate (SR), task
// completion rate (TCR), tool calls, SPL, tokens and cost, with optional bootstrap intervals; and
// the paper's "Average Over All Categories" row.

#include <optional>
#include <string>
#include <vector>

#include "harness/store/store.h"
#include "metrics/prices.h"
#include "metrics/spl.h"
#include "metrics/statistics.h"

namespace horti::metrics {

// The paper's names of the four task categories (0..3), e.g. "Single Plant - Single Target".
const char* CategoryName(int category);

struct GroupIntervals {
  Interval success_rate_pct;
  Interval completion_pct;
  Interval spl_pct;
};

// Metrics of one group of episodes. Percentages are 0..100. Episodes that ended in infra_error or
// sim_error are not trials: they are counted in `excluded` and take part in nothing else.
struct GroupStats {
  int trials = 0;    // scored episodes, N
  int excluded = 0;  // infra_error, sim_error, cost_cap: not scored
  int successes = 0;
  double success_rate_pct = 0;  // SR = 100 * (1/N) sum S_i
  // Tool calls over the successful episodes (the paper's column: "averaged across the successful
  // episodes only") and over all trials.
  MeanStd tool_calls_successful;
  MeanStd tool_calls_all;
  MeanStd completion_pct;    // TCR = 100 * (1/N) sum C_i, with its spread over episodes
  double spl_pct = 0;        // 100 * (1/N) sum S_i l_i / max(l_i, p_i)
  int spl_unreferenced = 0;  // successes without a usable reference path: their term counts 0
  // SPL cannot be told: the group has successes and none of them has a usable reference path
  // (reports print "n/a", never 0). The category average is n/a when a category is.
  bool spl_na = false;
  MeanStd total_tokens;  // per trial
  // Mean model cost per trial (USD); nullopt when some trial's cost is unknown (see
  // EpisodeCostUsd) or no price table was given.
  std::optional<double> cost_usd;
  std::optional<GroupIntervals> intervals;  // with StatsOptions::bootstrap
};

struct StatsOptions {
  const PriceTable* prices = nullptr;  // for cost_usd; none: no cost
  bool bootstrap = false;
  BootstrapOptions bootstrap_options;
};

// The metrics of `episodes` (any grouping: the caller selects them). The SPL references come from
// `reference`.
GroupStats ComputeGroupStats(const std::vector<store::EpisodeRow>& episodes,
                             const SplReference& reference, const StatsOptions& options);

// The paper's "Average Over All Categories" row from the category rows: each value is the
// unweighted mean of the categories' values and each ± the mean of their standard deviations
// (Table II: 51.64 = mean of 86.67, 68.42, 42.11, 9.38); tool calls over the categories that have
// a successful episode (a category printed "NA" is left out); trials, exclusions, successes and
// unreferenced counts are summed. Categories without trials are skipped. No intervals.
GroupStats AverageOverCategories(const std::vector<GroupStats>& categories);

// Grouping dimensions for reports.
enum class Dimension {
  kCategory,
  kEnv,
  kAgent,
  kModel,
  kPromptPack,
  kMode,
  kMap,
  kFewShot,
  kLabel
};
// "category", "env", "agent", "model", "prompt", "mode", "map", "few_shot", "label".
const char* DimensionName(Dimension dimension);
std::optional<Dimension> ParseDimension(const std::string& name);
// The episode's value along `dimension` as text ("0".."3" for categories, "true"/"false").
std::string DimensionValue(const store::EpisodeRow& episode, Dimension dimension);

}  // namespace horti::metrics
