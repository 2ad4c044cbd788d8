// `horti-bench compare`: paired comparisons of runs, labels or the values of a dimension.

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/rng.h"
#include "core/vocabulary.h"
#include "harness/cli/commands.h"
#include "harness/cli/parse.h"
#include "harness/cli/report_commands.h"
#include "harness/sim/image_io.h"
#include "harness/store/store.h"
#include "metrics/aggregate.h"
#include "metrics/prices.h"
#include "reports/chart.h"
#include "reports/compare.h"

namespace horti::cli {
namespace {

struct CompareArgs {
  std::string db;
  std::vector<std::string> variants;
  std::string by;
  std::string baseline;
  std::vector<int64_t> runs;
  std::vector<std::string> envs;
  std::string format = "md";
  std::string out;
  std::string chart;
  int resamples = 10000;
  uint64_t seed = 1;
  double level = 0.95;
  double alpha = 0.05;
  double power = 0.8;
  std::string spl_reference = "expert";
  std::string prices;
};

bool IsRunId(const std::string& text) {
  return !text.empty() && text.find_first_not_of("0123456789") == std::string::npos;
}

std::string Short(const std::string& hash) { return hash.substr(0, 8); }

// A run's identity in one line.
std::string Describe(const store::RunRow& run) {
  const store::RunRecord& r = run.record;
  std::string text = "run " + std::to_string(run.id) + ": " + r.agent;
  if (!r.model.empty()) text += " " + r.model;
  if (!r.prompt_pack.empty()) text += ", prompt " + r.prompt_pack + " " + Short(r.prompt_pack_hash);
  text += ", " + r.mode + ", map " + r.map + ", envs";
  for (const std::string& env : r.envs) text += " " + env;
  if (r.source != "horti-bench") text += ", source " + r.source;
  if (!r.git_commit.empty()) text += ", commit " + Short(r.git_commit);
  return text;
}

std::string DescribeRuns(const std::set<int64_t>& ids,
                         const std::map<int64_t, store::RunRow>& runs) {
  std::string text;
  for (int64_t id : ids) text += (text.empty() ? "" : "; ") + Describe(runs.at(id));
  return text;
}

reports::Variant MakeVariant(const std::string& name, std::vector<store::EpisodeRow> episodes,
                             const std::map<int64_t, store::RunRow>& runs) {
  reports::Variant v;
  v.name = name;
  std::set<int64_t> ids;
  for (const store::EpisodeRow& e : episodes) {
    ids.insert(e.run_id);
    v.other_simulator = v.other_simulator || e.source != "horti-bench";
  }
  v.description = std::to_string(episodes.size()) + " episodes; " + DescribeRuns(ids, runs);
  v.episodes = std::move(episodes);
  return v;
}

// The variants the arguments name: run ids or labels, in the order given (the first is the
// baseline); or, with --by, one per value of the dimension.
std::vector<reports::Variant> Variants(const CompareArgs& a,
                                       const std::vector<store::EpisodeRow>& episodes,
                                       const std::map<int64_t, store::RunRow>& runs) {
  std::vector<reports::Variant> out;
  if (!a.by.empty()) {
    if (!a.variants.empty()) {
      throw InputError("--by", "", "names the variants itself: give no run ids or labels with it");
    }
    const metrics::Dimension dimension = *metrics::ParseDimension(a.by);  // CLI11 checked it
    std::map<std::string, std::vector<store::EpisodeRow>> by_value;
    for (const store::EpisodeRow& e : episodes) {
      by_value[metrics::DimensionValue(e, dimension)].push_back(e);
    }
    if (!a.baseline.empty() && !by_value.count(a.baseline)) {
      std::string values;
      for (const auto& [value, rows] : by_value) values += (values.empty() ? "" : ", ") + value;
      throw InputError("--baseline", "",
                       "'" + a.baseline + "' is no value of " + a.by + " (values: " + values + ")");
    }
    if (!a.baseline.empty()) out.push_back(MakeVariant(a.baseline, by_value[a.baseline], runs));
    for (auto& [value, rows] : by_value) {
      if (value == a.baseline) continue;
      out.push_back(MakeVariant(value.empty() ? "(none)" : value, std::move(rows), runs));
    }
    if (out.size() < 2) {
      throw InputError("--by", "",
                       a.by + " has " + std::to_string(out.size()) +
                           " value among the selected episodes: nothing to compare");
    }
    return out;
  }
  if (!a.baseline.empty()) {
    throw InputError("--baseline", "",
                     "goes with --by; otherwise the first variant is the baseline");
  }
  if (a.variants.size() < 2) {
    throw InputError("compare", "",
                     "give two or more run ids or labels (the first is the "
                     "baseline), or --by DIMENSION");
  }
  std::set<std::string> labels;
  for (const auto& [id, run] : runs) labels.insert(run.record.label);
  for (const std::string& name : a.variants) {
    std::vector<store::EpisodeRow> chosen;
    if (IsRunId(name)) {
      const int64_t id = std::stoll(name);
      if (!runs.count(id)) throw InputError(a.db, "", "has no run " + name);
      for (const store::EpisodeRow& e : episodes) {
        if (e.run_id == id) chosen.push_back(e);
      }
      out.push_back(MakeVariant("run " + name, std::move(chosen), runs));
    } else {
      if (!labels.count(name)) {
        throw InputError(
            a.db, "",
            "has no run labelled '" + name + "' (give a run id, or a label from `run --label`)");
      }
      for (const store::EpisodeRow& e : episodes) {
        if (e.label == name) chosen.push_back(e);
      }
      out.push_back(MakeVariant(name, std::move(chosen), runs));
    }
  }
  return out;
}

void RunCompare(const CompareArgs& a) {
  CheckOutputPath("--out", a.out);
  CheckOutputPath("--chart", a.chart);
  if (a.resamples < 1000 || a.resamples > 1000000) {
    throw InputError("--resamples", "",
                     "must be in [1000, 1000000], got " + std::to_string(a.resamples));
  }
  if (!(a.level > 0.5 && a.level < 1)) {
    throw InputError("--level", "", "must be in (0.5, 1), got " + std::to_string(a.level));
  }
  if (!(a.alpha > 0 && a.alpha < 0.5)) {
    throw InputError("--alpha", "", "must be in (0, 0.5), got " + std::to_string(a.alpha));
  }
  if (!(a.power > 0.5 && a.power < 1)) {
    throw InputError("--power", "", "must be in (0.5, 1), got " + std::to_string(a.power));
  }
  std::optional<reports::ChartFormat> chart_format;
  if (!a.chart.empty()) chart_format = reports::ChartFormatForPath(a.chart, "--chart");
  const store::Store store = store::Store::OpenReadOnly(a.db);
  std::map<int64_t, store::RunRow> runs;
  for (store::RunRow& run : store.LoadRuns()) runs.emplace(run.id, std::move(run));
  store::EpisodeFilter filter;
  filter.run_ids = a.runs;
  filter.envs = a.envs;
  const std::vector<store::EpisodeRow> episodes = store.LoadEpisodes(filter);
  const std::vector<reports::Variant> variants = Variants(a, episodes, runs);

  reports::CompareOptions options;
  options.paired.resamples = a.resamples;
  options.paired.seed = a.seed;
  options.paired.level = a.level;
  options.paired.alpha = a.alpha;
  options.paired.power = a.power;
  options.spl_reference = *metrics::ParseSplReferenceRule(a.spl_reference);  // CLI11 checked
  options.shipped_references = LoadShippedReferences();
  const metrics::PriceTable prices =
      a.prices.empty() ? metrics::DefaultPriceTable() : metrics::LoadPriceTable(a.prices);
  options.prices = &prices;
  const reports::Comparison comparison = reports::Compare(variants, store.LoadEpisodes(), options);
  const std::string text =
      reports::RenderComparison(comparison, *reports::ParseCompareFormat(a.format));
  if (a.out.empty()) {
    std::fwrite(text.data(), 1, text.size(), stdout);
  } else {
    sim::WriteFileAtomically(a.out, text);
    std::fprintf(stderr, "wrote %s\n", a.out.c_str());
  }
  if (chart_format) {
    sim::WriteFileAtomically(a.chart, reports::ComparisonChart(comparison, *chart_format));
    std::fprintf(stderr, "wrote %s\n", a.chart.c_str());
  }
}

// A database of `episodes` finished episodes, half run by variant "a" and half by "b", over three
// envs and four categories, each task once; b succeeds a little less often.
void WriteBenchDatabase(const std::string& path, int episodes) {
  store::Store db = store::Store::Open(path);
  Rng rng(7);
  const char* envs[] = {"complex_poly", "mono", "simple_poly"};
  for (const char* label : {"a", "b"}) {
    store::RunRecord run;
    run.agent = "vlm";
    run.model = "bench-model";
    run.mode = "robot_centric";
    run.map = "gt";
    run.envs = {envs[0], envs[1], envs[2]};
    run.label = label;
    const int64_t run_id = db.FindOrCreateRun(run).run.id;
    const double p = label[0] == 'a' ? 0.7 : 0.65;
    for (int i = 0; i < episodes / 2; ++i) {
      store::EpisodeRecord e;
      e.run_id = run_id;
      e.env = envs[i % 3];
      e.task_id = "t" + std::to_string(i);
      e.category = (i / 3) % 4;
      store::OutcomeRecord o;
      o.success = rng.Bernoulli(p);
      o.termination = o.success ? Termination::kSuccess : Termination::kStepCap;
      o.completion = o.success ? 1.0 : rng.Uniform(0, 0.9);
      o.tool_calls = rng.UniformInt(6, 30);
      o.traveled_m = rng.Uniform(1, 8);
      o.prompt_tokens = rng.UniformInt(20000, 90000);
      o.completion_tokens = rng.UniformInt(500, 3000);
      o.wall_s = rng.Uniform(20, 200);
      db.FinishEpisode(db.BeginEpisode(e), o);
    }
  }
}

}  // namespace

void BenchCompare(int episodes, int resamples) {
  if (episodes < 100 || episodes % 2 != 0) {
    throw InputError("--episodes", "",
                     "must be an even number >= 100, got " + std::to_string(episodes));
  }
  const std::filesystem::path path =
      std::filesystem::temp_directory_path() /
      ("horti-bench-compare-" + std::to_string(::getpid()) + ".sqlite");
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  WriteBenchDatabase(path.string(), episodes);
  const auto t1 = Clock::now();
  CompareArgs a;
  a.db = path.string();
  a.variants = {"a", "b"};
  a.resamples = resamples;
  a.out = (path.string() + ".md");
  RunCompare(a);
  const auto t2 = Clock::now();
  for (const char* suffix : {"", "-wal", "-shm", ".md"}) {
    std::filesystem::remove(path.string() + suffix);
  }
  const auto s = [](Clock::duration d) { return std::chrono::duration<double>(d).count(); };
  std::printf(
      "compare of %d episodes (2 variants of %d tasks, 3 envs, 4 categories; 7 metrics, %d "
      "resamples, 8 slices): %.2f s (open, load, pair, bootstrap, render); writing the database "
      "took %.1f s\n",
      episodes, episodes / 2, resamples, s(t2 - t1), s(t1 - t0));
}

void RegisterCompareCommands(CLI::App& app) {
  auto a = std::make_shared<CompareArgs>();
  CLI::App* cmd = app.add_subcommand(
      "compare",
      "paired comparison of variants on the same tasks: differences with bootstrap intervals, "
      "McNemar and Holm, the detectable difference, a leaderboard and a chart");
  cmd->add_option("variants", a->variants, "run ids or labels (`run --label`), the baseline first");
  cmd->add_option("--db", a->db, "results database (SQLite), read only")->required();
  cmd->add_option("--by", a->by,
                  "one variant per value of: model | prompt | label | agent | mode | map | "
                  "few_shot (instead of naming them)")
      ->check(CLI::IsMember({"model", "prompt", "label", "agent", "mode", "map", "few_shot"}));
  cmd->add_option("--baseline", a->baseline,
                  "with --by: the value compared against (default: the first in sorted order)");
  cmd->add_option("--run", a->runs, "only episodes of these run ids (repeatable)");
  cmd->add_option("--env", a->envs, "only episodes of these envs (repeatable)");
  cmd->add_option("--format", a->format, "md | latex | csv | json")
      ->check(CLI::IsMember({"md", "latex", "csv", "json"}))
      ->capture_default_str();
  cmd->add_option("--out", a->out, "write the comparison to this file instead of standard output");
  cmd->add_option("--chart", a->chart,
                  "also draw the differences with their intervals per category (FILE.png or "
                  "FILE.svg)");
  cmd->add_option("--resamples", a->resamples, "bootstrap resamples")->capture_default_str();
  cmd->add_option("--seed", a->seed, "bootstrap seed")->capture_default_str();
  cmd->add_option("--level", a->level, "interval level")->capture_default_str();
  cmd->add_option("--alpha", a->alpha, "significance level of the tests")->capture_default_str();
  cmd->add_option("--power", a->power, "power for the detectable difference")
      ->capture_default_str();
  cmd->add_option("--spl-reference", a->spl_reference, "expert | paper | shortest (as `report`)")
      ->check(CLI::IsMember({"expert", "paper", "shortest"}))
      ->capture_default_str();
  cmd->add_option("--prices", a->prices,
                  "price table YAML for the cost metric (default: metrics/prices.yaml, built in)");
  cmd->final_callback([a] { RunCompare(*a); });
}

}  // namespace horti::cli
