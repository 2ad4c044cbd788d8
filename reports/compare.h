#pragma once

// Paired comparisons of variants (models, prompt packs, modes, maps, labelled runs) on the same
// tasks: episodes pair by (env, task, repeat, map, mode), and every metric's difference gets a
// paired bootstrap interval (tasks resampled as clusters when there are repeats), a p-value
// (exact McNemar for success), a Holm correction over the comparisons of one table and the
// smallest difference the sample could have detected. A pure function of the episodes and
// options: the same database gives the same bytes.

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "harness/store/store.h"
#include "metrics/aggregate.h"
#include "metrics/paired.h"
#include "metrics/prices.h"
#include "metrics/spl.h"

namespace horti::reports {

// One side of a comparison: a named set of finished episodes (of one run, one label, or one value
// of a dimension).
struct Variant {
  std::string name;         // "gpt-4.1", "run 3", "noisy"
  std::string description;  // its identity: agent, model, prompt pack, mode, map, envs, commit
  // Imported from the authors' release: measured in another simulator, which the tables say.
  bool other_simulator = false;
  std::vector<store::EpisodeRow> episodes;
};

enum class CompareMetric { kSuccess, kCompletion, kSpl, kToolCalls, kTokens, kCost, kWallTime };
inline constexpr CompareMetric kCompareMetrics[] = {
    CompareMetric::kSuccess,   CompareMetric::kCompletion, CompareMetric::kSpl,
    CompareMetric::kToolCalls, CompareMetric::kTokens,     CompareMetric::kCost,
    CompareMetric::kWallTime};
// "SR (%)", "TCR (%)", "SPL (%)", "Tool calls", "Tokens", "Cost (USD)", "Wall time (s)".
const char* CompareMetricTitle(CompareMetric metric);
// "sr", "tcr", "spl", "tool_calls", "tokens", "cost_usd", "wall_s" (CSV and JSON keys).
const char* CompareMetricKey(CompareMetric metric);
// Whether a larger value is better (SR, TCR, SPL) or worse (the others).
bool HigherIsBetter(CompareMetric metric);

// One metric of one comparison in one slice.
struct MetricDifference {
  CompareMetric metric = CompareMetric::kSuccess;
  // False when the metric cannot be told on these pairs (no SPL reference, no price, no tokens):
  // printed "n/a" with the reason.
  bool available = false;
  std::string unavailable_reason;
  metrics::PairedResult paired;                   // difference = candidate - baseline
  std::optional<metrics::McNemarResult> mcnemar;  // success only
  double p_value = 1;        // McNemar's for success, the paired test's otherwise
  double p_holm = 1;         // Holm-adjusted over the candidates compared with the baseline
  bool significant = false;  // p_holm < alpha
  int left_out = 0;          // pairs without this metric (SPL: a success without a reference)
};

// The candidate against the baseline over the pairs of one slice.
struct SliceComparison {
  std::string slice;  // "all", "env mono", "category 0"
  size_t candidate = 0;
  int pairs = 0;
  std::vector<MetricDifference> metrics;  // in kCompareMetrics order
};

// What a comparison could not pair, listed and left out (never silently).
struct Unpaired {
  size_t candidate = 0;
  std::vector<std::string> only_baseline;  // "env/task_id#repeat[/map/mode]"
  std::vector<std::string> only_candidate;
  std::vector<std::string> unscored;  // a side ended in infra_error, sim_error, cost_cap
};

// A variant's own figures over all its scored episodes (paired or not), with bootstrap intervals.
struct LeaderboardRow {
  size_t variant = 0;
  metrics::GroupStats stats;
  metrics::MeanStd wall_s;
};

struct CompareOptions {
  metrics::PairedOptions paired;  // resamples, level, seed, alpha, power
  metrics::SplReferenceRule spl_reference = metrics::SplReferenceRule::kExpert;
  std::vector<metrics::ShippedReferences> shipped_references;
  const metrics::PriceTable* prices = nullptr;  // none: no cost
  bool per_env = true;
  bool per_category = true;
};

struct Comparison {
  std::vector<Variant> variants;            // [0] is the baseline
  std::vector<LeaderboardRow> leaderboard;  // best success rate first
  std::vector<SliceComparison> slices;      // by slice ("all" first), then candidate
  std::vector<Unpaired> unpaired;           // one per candidate
  std::vector<std::string> notes;
  CompareOptions options;
};

// Compares variants[1..] with variants[0] (the baseline). `reference_pool` holds the episodes SPL
// references come from under SplReferenceRule::kExpert (the database). Throws InputError when
// fewer than two variants are given, a variant is empty, or a variant holds two episodes with
// the same pairing key (two runs of the same tasks under one name: name the runs instead).
Comparison Compare(const std::vector<Variant>& variants,
                   const std::vector<store::EpisodeRow>& reference_pool,
                   const CompareOptions& options);

enum class CompareFormat { kMarkdown, kLatex, kCsv, kJson };
std::optional<CompareFormat> ParseCompareFormat(const std::string& name);  // md latex csv json
std::string RenderComparison(const Comparison& comparison, CompareFormat format);

}  // namespace horti::reports
