#include "reports/compare.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <map>
#include <set>
#include <tuple>

#include "core/error.h"
#include "core/vocabulary.h"

namespace horti::reports {
namespace {

using store::EpisodeRow;

// Which fields of an episode its pairing key holds beyond (env, task, repeat).
struct KeyShape {
  bool map = true;
  bool mode = true;
};

std::string PairKey(const EpisodeRow& e, const KeyShape& shape) {
  std::string key = e.env + "/" + e.task_id + "#" + std::to_string(e.repeat);
  if (shape.map) key += "/" + e.map;
  if (shape.mode) key += "/" + e.mode;
  return key;
}

std::set<std::string> Values(const std::vector<EpisodeRow>& episodes,
                             std::string EpisodeRow::*field) {
  std::set<std::string> out;
  for (const EpisodeRow& e : episodes) out.insert(e.*field);
  return out;
}

// Map and mode stay in the key unless each side has one value and they differ: then the
// comparison is about that dimension (gt against noisy, polar against robot_centric).
KeyShape ShapeFor(const Variant& baseline, const Variant& candidate) {
  KeyShape shape;
  for (auto [field, keep] :
       {std::pair{&EpisodeRow::map, &shape.map}, std::pair{&EpisodeRow::mode, &shape.mode}}) {
    const std::set<std::string> a = Values(baseline.episodes, field);
    const std::set<std::string> b = Values(candidate.episodes, field);
    *keep = !(a.size() == 1 && b.size() == 1 && a != b);
  }
  return shape;
}

// The variant's episodes by pairing key; two with one key are an InputError.
std::map<std::string, const EpisodeRow*> ByKey(const Variant& v, const KeyShape& shape) {
  std::map<std::string, const EpisodeRow*> out;
  for (const EpisodeRow& e : v.episodes) {
    const auto [it, added] = out.emplace(PairKey(e, shape), &e);
    if (!added) {
      throw InputError(
          "variant " + v.name, "",
          "holds two episodes of " + it->first + " (runs " + std::to_string(it->second->run_id) +
              " and " + std::to_string(e.run_id) +
              "): each side of a comparison may run a task once per repeat; name the runs by id "
              "or give them different labels");
    }
  }
  return out;
}

struct Pair {
  const EpisodeRow* a = nullptr;  // baseline
  const EpisodeRow* b = nullptr;  // candidate
  int cluster = 0;                // the task (env, task_id)
};

struct Pairing {
  std::vector<Pair> pairs;
  Unpaired unpaired;
};

Pairing PairUp(const Variant& baseline, const Variant& candidate, size_t index) {
  const KeyShape shape = ShapeFor(baseline, candidate);
  const auto a = ByKey(baseline, shape);
  const auto b = ByKey(candidate, shape);
  Pairing out;
  out.unpaired.candidate = index;
  std::map<std::pair<std::string, std::string>, int> clusters;
  for (const auto& [key, ea] : a) {
    const auto it = b.find(key);
    if (it == b.end()) {
      out.unpaired.only_baseline.push_back(key);
      continue;
    }
    if (!IsScored(ea->termination) || !IsScored(it->second->termination)) {
      out.unpaired.unscored.push_back(key);
      continue;
    }
    const auto [c, added] =
        clusters.emplace(std::make_pair(ea->env, ea->task_id), static_cast<int>(clusters.size()));
    out.pairs.push_back({ea, it->second, c->second});
  }
  for (const auto& [key, eb] : b) {
    if (!a.count(key)) out.unpaired.only_candidate.push_back(key);
  }
  return out;
}

// The value of `metric` for one episode, nullopt when it has none.
std::optional<double> Value(const EpisodeRow& e, CompareMetric metric,
                            const metrics::SplReference& reference,
                            const metrics::PriceTable* prices) {
  switch (metric) {
    case CompareMetric::kSuccess:
      return e.success ? 100.0 : 0.0;
    case CompareMetric::kCompletion:
      return 100.0 * e.completion;
    case CompareMetric::kSpl: {
      const std::optional<double> term = metrics::SplTerm(e, reference);
      if (!term) return std::nullopt;
      return 100.0 * *term;
    }
    case CompareMetric::kToolCalls:
      return e.tool_calls;
    case CompareMetric::kTokens:
      return static_cast<double>(e.total_tokens);
    case CompareMetric::kCost:
      if (prices == nullptr) return std::nullopt;
      return metrics::EpisodeCostUsd(e, *prices);
    case CompareMetric::kWallTime:
      // Imported episodes record no wall time.
      if (e.source != "horti-bench") return std::nullopt;
      return e.wall_s;
  }
  HORTI_UNREACHABLE("unknown CompareMetric");
}

// One slice's comparison of a candidate: every metric over the same pairs, one set of resamples.
SliceComparison CompareSlice(const std::string& name, size_t candidate,
                             const std::vector<const Pair*>& pairs,
                             const metrics::SplReference& reference,
                             const CompareOptions& options) {
  SliceComparison out;
  out.slice = name;
  out.candidate = candidate;
  out.pairs = static_cast<int>(pairs.size());
  std::vector<std::vector<metrics::PairedValue>> series;
  std::vector<size_t> series_of;  // metric index -> series index (npos: unavailable)
  int sr_discordant = 0;
  for (CompareMetric metric : kCompareMetrics) {
    MetricDifference d;
    d.metric = metric;
    std::vector<metrics::PairedValue> values;
    bool any_tokens = false, any_model = false;
    for (const Pair* p : pairs) {
      const auto a = Value(*p->a, metric, reference, options.prices);
      const auto b = Value(*p->b, metric, reference, options.prices);
      if (!a || !b) {
        ++d.left_out;
        continue;
      }
      any_tokens = any_tokens || p->a->total_tokens > 0 || p->b->total_tokens > 0;
      any_model = any_model || !p->a->model.empty() || !p->b->model.empty();
      values.push_back({p->cluster, *a, *b});
    }
    if (values.empty()) {
      d.unavailable_reason =
          pairs.empty()                   ? "no pairs"
          : metric == CompareMetric::kSpl ? "no successful pair has a reference path"
          : metric == CompareMetric::kCost
              ? "a model has no price, or only total tokens are recorded"
          : metric == CompareMetric::kWallTime ? "imported episodes record no wall time"
                                               : "no values";
    } else if (metric == CompareMetric::kTokens && !any_tokens) {
      d.unavailable_reason = "neither side spends model tokens";
    } else if (metric == CompareMetric::kCost && !any_model) {
      d.unavailable_reason = "neither side calls a model";
    } else if (metric == CompareMetric::kCost && d.left_out > 0) {
      d.unavailable_reason = "a model has no price, or only total tokens are recorded";
    } else {
      d.available = true;
    }
    if (d.available) {
      series_of.push_back(series.size());
      series.push_back(std::move(values));
    } else {
      series_of.push_back(static_cast<size_t>(-1));
    }
    if (metric == CompareMetric::kSuccess && d.available) {
      int only_a = 0, only_b = 0;
      for (const Pair* p : pairs) {
        only_a += p->a->success && !p->b->success;
        only_b += !p->a->success && p->b->success;
      }
      d.mcnemar = metrics::ExactMcNemar(only_a, only_b);
      sr_discordant = only_a + only_b;
    }
    out.metrics.push_back(std::move(d));
  }
  const std::vector<metrics::PairedResult> results =
      series.empty() ? std::vector<metrics::PairedResult>{}
                     : metrics::ComparePaired(series, options.paired);
  for (size_t m = 0; m < out.metrics.size(); ++m) {
    MetricDifference& d = out.metrics[m];
    if (!d.available) continue;
    d.paired = results[series_of[m]];
    d.p_value = d.mcnemar ? d.mcnemar->p_value : d.paired.p_value;
    if (d.mcnemar) {
      // Success is binary: McNemar's detectable difference goes with McNemar's test.
      d.paired.min_detectable =
          100.0 * metrics::McNemarMinDetectable(d.paired.pairs, sr_discordant, options.paired.alpha,
                                                options.paired.power);
    }
  }
  return out;
}

// Holm over the candidates of each (slice, metric): the family is one table's comparisons.
void ApplyHolm(std::vector<SliceComparison>& slices, double alpha) {
  std::map<std::pair<std::string, size_t>, std::vector<MetricDifference*>> families;
  for (SliceComparison& s : slices) {
    for (size_t m = 0; m < s.metrics.size(); ++m) {
      if (s.metrics[m].available) families[{s.slice, m}].push_back(&s.metrics[m]);
    }
  }
  for (auto& [key, family] : families) {
    std::vector<double> p;
    for (const MetricDifference* d : family) p.push_back(d->p_value);
    const std::vector<double> adjusted = metrics::HolmAdjust(p);
    for (size_t i = 0; i < family.size(); ++i) {
      family[i]->p_holm = adjusted[i];
      family[i]->significant = adjusted[i] < alpha;
    }
  }
}

std::vector<EpisodeRow> Scored(const std::vector<EpisodeRow>& episodes) {
  std::vector<EpisodeRow> out;
  for (const EpisodeRow& e : episodes) {
    if (IsScored(e.termination)) out.push_back(e);
  }
  return out;
}

std::vector<LeaderboardRow> Leaderboard(const std::vector<Variant>& variants,
                                        const metrics::SplReference& reference,
                                        const CompareOptions& options) {
  metrics::StatsOptions stats;
  stats.prices = options.prices;
  stats.bootstrap = true;
  stats.bootstrap_options.resamples = options.paired.resamples;
  stats.bootstrap_options.level = options.paired.level;
  stats.bootstrap_options.seed = options.paired.seed;
  std::vector<LeaderboardRow> rows;
  for (size_t v = 0; v < variants.size(); ++v) {
    LeaderboardRow row;
    row.variant = v;
    row.stats = metrics::ComputeGroupStats(variants[v].episodes, reference, stats);
    std::vector<double> wall;
    for (const EpisodeRow& e : Scored(variants[v].episodes)) wall.push_back(e.wall_s);
    row.wall_s = metrics::ComputeMeanStd(wall);
    rows.push_back(std::move(row));
  }
  std::stable_sort(rows.begin(), rows.end(), [](const LeaderboardRow& a, const LeaderboardRow& b) {
    return std::tie(a.stats.success_rate_pct, a.stats.completion_pct.mean) >
           std::tie(b.stats.success_rate_pct, b.stats.completion_pct.mean);
  });
  return rows;
}

std::string ReferenceNote(const CompareOptions& options) {
  switch (options.spl_reference) {
    case metrics::SplReferenceRule::kExpert:
      return "SPL reference (expert): the expert's first successful run of the task in the "
             "database, else its suite's shipped references (tasks/suites/<env>.references.json); "
             "a pair with a success that has neither is left out of SPL.";
    case metrics::SplReferenceRule::kPaper:
      return "SPL reference (paper): the first successful human run of the task among the "
             "compared episodes.";
    case metrics::SplReferenceRule::kShortest:
      return "SPL reference (shortest): each episode's own shortest path achieving its "
             "navigation subgoals.";
  }
  return "";
}

std::vector<std::string> Notes(const Comparison& c) {
  const CompareOptions& o = c.options;
  std::vector<std::string> notes;
  char text[600];
  std::snprintf(text, sizeof(text),
                "Pairs: episodes of the same env, task and repeat (and map and mode, unless each "
                "side has one and they differ), both scored. Differences are candidate minus "
                "baseline (%s). Intervals: %.0f%% paired bootstrap over tasks (a task's repeats "
                "stay together), expanded percentile, %d resamples, seed %llu.",
                c.variants[0].name.c_str(), 100 * o.paired.level, o.paired.resamples,
                static_cast<unsigned long long>(o.paired.seed));
  notes.push_back(text);
  std::snprintf(text, sizeof(text),
                "p: exact McNemar test for SR (discordant pairs), the paired bootstrap test "
                "inverted from the interval for the other metrics. "
                "p (Holm): adjusted over the %zu candidate(s) compared with the baseline in the "
                "same slice and metric; * marks p (Holm) < %.2f.",
                c.variants.size() - 1, o.paired.alpha);
  notes.push_back(text);
  std::snprintf(text, sizeof(text),
                "Detectable: the smallest true difference these pairs would detect with power "
                "%.0f%% at two-sided alpha %.2f (SR: McNemar's, from the share of discordant "
                "pairs; the others: from the spread of the tasks' differences); a difference "
                "below it may be real but needs more episodes. NA: the pairs cannot tell.",
                100 * o.paired.power, o.paired.alpha);
  notes.push_back(text);
  notes.push_back(ReferenceNote(o));
  for (const Unpaired& u : c.unpaired) {
    const size_t n = u.only_baseline.size() + u.only_candidate.size() + u.unscored.size();
    if (n == 0) continue;
    std::string line = "Not paired, left out (" + c.variants[u.candidate].name + " vs " +
                       c.variants[0].name + "): ";
    auto list = [&](const char* what, const std::vector<std::string>& keys) {
      if (keys.empty()) return;
      line += std::to_string(keys.size()) + " " + what + " (";
      for (size_t i = 0; i < keys.size() && i < 8; ++i) line += (i ? ", " : "") + keys[i];
      line += keys.size() > 8 ? ", ...); " : "); ";
    };
    list(("only in " + c.variants[0].name).c_str(), u.only_baseline);
    list(("only in " + c.variants[u.candidate].name).c_str(), u.only_candidate);
    list("unscored on a side (infra_error, sim_error or cost_cap)", u.unscored);
    line.resize(line.size() - 2);
    notes.push_back(line + ".");
  }
  for (const Variant& v : c.variants) {
    if (v.other_simulator) {
      notes.push_back(v.name +
                      ": the authors' released episodes, measured in their simulator (Gazebo), "
                      "not in horti-bench's; paired by the authors' task ids.");
    }
  }
  return notes;
}

}  // namespace

const char* CompareMetricTitle(CompareMetric metric) {
  switch (metric) {
    case CompareMetric::kSuccess:
      return "SR (%)";
    case CompareMetric::kCompletion:
      return "TCR (%)";
    case CompareMetric::kSpl:
      return "SPL (%)";
    case CompareMetric::kToolCalls:
      return "Tool calls";
    case CompareMetric::kTokens:
      return "Tokens";
    case CompareMetric::kCost:
      return "Cost (USD)";
    case CompareMetric::kWallTime:
      return "Wall time (s)";
  }
  HORTI_UNREACHABLE("unknown CompareMetric");
}

const char* CompareMetricKey(CompareMetric metric) {
  switch (metric) {
    case CompareMetric::kSuccess:
      return "sr";
    case CompareMetric::kCompletion:
      return "tcr";
    case CompareMetric::kSpl:
      return "spl";
    case CompareMetric::kToolCalls:
      return "tool_calls";
    case CompareMetric::kTokens:
      return "tokens";
    case CompareMetric::kCost:
      return "cost_usd";
    case CompareMetric::kWallTime:
      return "wall_s";
  }
  HORTI_UNREACHABLE("unknown CompareMetric");
}

bool HigherIsBetter(CompareMetric metric) {
  return metric == CompareMetric::kSuccess || metric == CompareMetric::kCompletion ||
         metric == CompareMetric::kSpl;
}

Comparison Compare(const std::vector<Variant>& variants,
                   const std::vector<EpisodeRow>& reference_pool, const CompareOptions& options) {
  if (variants.size() < 2) {
    throw InputError("compare", "",
                     "needs at least two variants, got " + std::to_string(variants.size()));
  }
  for (const Variant& v : variants) {
    if (v.episodes.empty()) throw InputError("variant " + v.name, "", "has no finished episodes");
  }
  Comparison c;
  c.variants = variants;
  c.options = options;
  std::vector<EpisodeRow> all;
  for (const Variant& v : variants) all.insert(all.end(), v.episodes.begin(), v.episodes.end());
  const metrics::SplReference reference =
      options.spl_reference == metrics::SplReferenceRule::kExpert
          ? metrics::SplReference::Build(reference_pool, options.spl_reference,
                                         options.shipped_references)
          : metrics::SplReference::Build(all, options.spl_reference);
  c.leaderboard = Leaderboard(variants, reference, options);

  std::vector<Pairing> pairings;
  for (size_t v = 1; v < variants.size(); ++v) {
    pairings.push_back(PairUp(variants[0], variants[v], v));
    c.unpaired.push_back(pairings.back().unpaired);
  }
  // Slices: all pairs, then each env and each category that the pairs hold.
  std::vector<std::pair<std::string, std::function<bool(const Pair&)>>> slices = {
      {"all", [](const Pair&) { return true; }}};
  std::set<std::string> envs;
  std::set<int> categories;
  for (const Pairing& p : pairings) {
    for (const Pair& pair : p.pairs) {
      envs.insert(pair.a->env);
      categories.insert(pair.a->category);
    }
  }
  if (options.per_env && envs.size() > 1) {
    for (const std::string& env : envs) {
      slices.push_back({"env " + env, [env](const Pair& p) { return p.a->env == env; }});
    }
  }
  if (options.per_category && categories.size() > 1) {
    for (int category : categories) {
      slices.push_back({"category " + std::to_string(category),
                        [category](const Pair& p) { return p.a->category == category; }});
    }
  }
  for (const auto& [name, admits] : slices) {
    for (const Pairing& p : pairings) {
      std::vector<const Pair*> chosen;
      for (const Pair& pair : p.pairs) {
        if (admits(pair)) chosen.push_back(&pair);
      }
      c.slices.push_back(CompareSlice(name, p.unpaired.candidate, chosen, reference, options));
    }
  }
  ApplyHolm(c.slices, options.paired.alpha);
  c.notes = Notes(c);
  return c;
}

std::optional<CompareFormat> ParseCompareFormat(const std::string& name) {
  if (name == "md") return CompareFormat::kMarkdown;
  if (name == "latex") return CompareFormat::kLatex;
  if (name == "csv") return CompareFormat::kCsv;
  if (name == "json") return CompareFormat::kJson;
  return std::nullopt;
}

}  // namespace horti::reports
