// `horti-bench sweep MATRIX.yaml`: a declarative experiment matrix run as one interleaved set of
// runs, resumable, with a dry run and a paired comparison at the end (docs/sweeps.md).

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "agent/vlm/vlm_agent.h"
#include "core/error.h"
#include "core/file_io.h"
#include "core/sha256.h"
#include "core/text_format.h"
#include "core/vocabulary.h"
#include "harness/cli/agent_factory.h"
#include "harness/cli/commands.h"
#include "harness/cli/report_commands.h"
#include "harness/episode/expert_flaws.h"
#include "harness/episode/expert_mock_process.h"
#include "harness/episode/run.h"
#include "harness/episode/sweep.h"
#include "harness/store/store.h"
#include "metrics/prices.h"
#include "reports/compare.h"

namespace horti::cli {
namespace {

using episode::SweepCell;
using episode::SweepMatrix;

struct SweepArgs {
  std::string matrix;
  std::string db = "results.sqlite";
  int jobs = 0;  // 0: the matrix's
  bool dry_run = false;
  bool allow_changed = false;
  bool no_report = false;
  std::string prices;  // empty: the built-in table
  std::string models;  // YAML list replacing the matrix's models
};

// Defaults of the dry run's estimate for a model without earlier episodes in the database: the
// means of the authors' 319 released VLM episodes (26.7 tool calls and 4,478 tokens per call;
// they record only totals, so the split between prompt and completion is assumed).
constexpr double kDefaultCallsPerEpisode = 27;
constexpr double kDefaultPromptTokensPerCall = 4300;
constexpr double kDefaultCompletionTokensPerCall = 200;

// Everything a sweep invocation works from.
struct Sweep {
  SweepMatrix matrix;
  std::vector<SweepCell> cells;
  metrics::PriceTable prices;
  std::string prices_source;  // "the built-in table" or the file
  std::string hash;           // of the canonical matrix
  std::string canonical;
};

Sweep LoadSweep(const SweepArgs& a) {
  Sweep s;
  s.prices = a.prices.empty() ? metrics::DefaultPriceTable() : metrics::LoadPriceTable(a.prices);
  s.prices_source = a.prices.empty() ? "the built-in price table" : a.prices;
  episode::SweepChecks checks;
  checks.priced = [&s](const std::string& model) { return s.prices.models.count(model) > 0; };
  checks.canonical_flaws = [](const std::string& flaws, uint64_t seed) {
    try {
      return episode::FlawsText(episode::ParseFlaws(flaws, seed));
    } catch (const InputError& e) {
      // ParseFlaws names the mock-vlm flag; the matrix names its own field.
      const std::string flag = "--flaw: ", message = e.what();
      throw InputError(message.rfind(flag, 0) == 0 ? message.substr(flag.size()) : message);
    }
  };
  checks.require_api_keys = !a.dry_run;
  std::optional<std::string> models;
  if (!a.models.empty()) models = a.models;
  s.matrix = episode::LoadSweepMatrix(a.matrix, checks, models);
  if (a.jobs != 0) {
    if (a.jobs < 1 || a.jobs > 64) {
      throw InputError("--jobs", "", "must be 1..64, got " + std::to_string(a.jobs));
    }
    s.matrix.jobs = a.jobs;
  }
  // A mock model costs nothing unless the table prices its name.
  for (const episode::SweepModel& m : s.matrix.models) {
    if (m.mock) s.prices.models.emplace(m.vlm.model, metrics::ModelPrice{});
  }
  s.cells = episode::ExpandSweep(s.matrix);
  s.canonical = episode::CanonicalSweepJson(s.matrix);
  s.hash = Sha256Hex(s.canonical);
  return s;
}

// ---- The database's record of the sweep.

// Throws InputError when `db` holds this sweep with another matrix (unless allowed).
void CheckMatrixUnchanged(const Sweep& s, const std::optional<store::SweepRecord>& stored,
                          const SweepArgs& a) {
  if (!stored || stored->matrix_hash == s.hash || a.allow_changed) return;
  const std::string changed = episode::DescribeSweepChange(stored->matrix_json, s.canonical);
  throw InputError(
      a.matrix, "",
      a.db + " holds sweep '" + s.matrix.name +
          "' run with another matrix (changed: " + (changed.empty() ? "its content" : changed) +
          "); give it another name or --db, or pass --allow-changed to go on with "
          "the changed matrix (cells whose configuration changed start new runs)");
}

void RecordSweep(const Sweep& s, const SweepArgs& a) {
  store::Store db = store::Store::Open(a.db);
  CheckMatrixUnchanged(s, db.FindSweep(s.matrix.name), a);
  store::SweepRecord record;
  record.name = s.matrix.name;
  record.matrix_hash = s.hash;
  record.matrix_json = s.canonical;
  db.PutSweep(record);
}

// ---- Mock models.

// The mock servers a sweep starts, one per mock model, env, suite, map and completion marker
// (what an ExpertPolicy is made of).
class MockFleet {
 public:
  // The base URL serving `cell`'s mock model, starting its server on first use.
  std::string BaseUrl(const SweepMatrix& m, const SweepCell& cell) {
    const episode::SweepModel& model = m.models[cell.model];
    const std::string key = model.label + "\n" + cell.env + "\n" + cell.suite_file + "\n" +
                            cell.map.spec + "\n" + cell.prompt.completion_marker;
    auto it = servers_.find(key);
    if (it == servers_.end()) {
      episode::RunSpec suite;
      suite.env = cell.env;
      suite.suite_file = cell.suite_file;
      episode::MockModelSpec spec{episode::LoadRunSuite(suite), cell.map.spec,
                                  cell.prompt.completion_marker, model.vlm.model,
                                  episode::ParseFlaws(model.mock->flaws, model.mock->seed)};
      const std::string flaws =
          model.mock->flaws.empty()
              ? ""
              : ", flaws " + model.mock->flaws + " seed " + std::to_string(model.mock->seed);
      Server server{model.label + " (" + model.vlm.model + " on " + cell.env + ", map " +
                        cell.map.label + flaws + ")",
                    std::make_unique<episode::MockModelProcess>(spec)};
      it = servers_.emplace(key, std::move(server)).first;
      order_.push_back(key);
    }
    return it->second.process->base_url();
  }

  // Stops every server; reports what each served on standard error.
  void StopAll() {
    for (const std::string& key : order_) {
      Server& s = servers_.at(key);
      const episode::MockModelStats stats = s.process->Stop();
      if (stats.requests == 0) continue;
      std::fprintf(stderr, "mock model %s: %lld requests, at most %d at once\n", s.what.c_str(),
                   static_cast<long long>(stats.requests), stats.max_in_flight);
    }
  }

 private:
  struct Server {
    std::string what;
    std::unique_ptr<episode::MockModelProcess> process;
  };
  std::map<std::string, Server> servers_;
  std::vector<std::string> order_;
};

// ---- Cells as runs.

// The sweep's spend: every run of its cells' labels, at the table's prices (a model it does not
// price, a mock's, costs 0).
SpendingCap SweepCap(const Sweep& s) {
  SpendingCap cap;
  cap.max_usd = s.matrix.max_cost_usd;
  cap.what = "the sweep's model spend";
  cap.flag = "max_cost_usd";
  std::set<std::string> labels;
  for (const SweepCell& c : s.cells) labels.insert(c.label);
  const auto prices = std::make_shared<metrics::PriceTable>(s.prices);
  cap.spent = [labels, prices](const store::Store& db, int64_t) {
    double total = 0;
    for (const store::RunRow& run : db.LoadRuns()) {
      if (!labels.count(run.record.label)) continue;
      const auto [prompt, completion] = db.RunTokens(run.id);
      store::EpisodeRow spend;
      spend.model = run.record.model;
      spend.prompt_tokens = prompt;
      spend.completion_tokens = completion;
      total += metrics::EpisodeCostUsd(spend, *prices).value_or(0);
    }
    return total;
  };
  return cap;
}

episode::RunSpec CellSpec(const SweepMatrix& m, const SweepCell& c, const std::string& db) {
  episode::RunSpec spec;
  spec.env = c.env;
  spec.suite_file = c.suite_file;
  spec.agent = c.agent;
  spec.label = c.label;
  spec.map = c.map.spec;
  spec.repeats = c.repeats;
  spec.seed = m.seed;
  spec.db = db;
  spec.resume = true;
  spec.runner.mode = c.mode;
  spec.runner.supervisor = m.supervisor;
  spec.runner.early_stop_calls = m.early_stop;
  return spec;
}

// A VLM cell's options, spec fields and agent configuration. `base_url` is its server's.
agent::vlm::VlmAgentOptions CellVlm(const SweepMatrix& m, const SweepCell& c,
                                    const std::string& base_url, episode::RunSpec& spec) {
  const episode::SweepModel& model = m.models[c.model];
  agent::vlm::VlmAgentOptions o = model.vlm;
  o.prompt = c.prompt.load;
  if (!base_url.empty()) o.base_url = base_url;
  o.Validate();
  spec.model = o.model;
  spec.prompt_pack = c.prompt.name;
  spec.prompt_pack_hash = c.prompt.hash;
  spec.few_shot = c.prompt.few_shot;
  spec.runner.encode_images = true;
  spec.runner.image_format = o.image_format;
  if (model.mock) {
    // A mock's port changes every time: its run is keyed by what it plays.
    const nlohmann::ordered_json mock = {{"mock",
                                          {{"policy", model.mock->policy},
                                           {"flaws", model.mock->flaws},
                                           {"seed", model.mock->seed}}}};
    spec.agent_config_json = VlmConfigJson(o, "mock", mock.dump());
  } else {
    const auto endpoint =
        agent::vlm::ResolveEndpoint(o, [](const char* n) { return std::getenv(n); });
    spec.agent_config_json = VlmConfigJson(o, endpoint.base_url);
  }
  return o;
}

std::vector<episode::RunPart> MakeParts(const Sweep& s, const std::string& db, MockFleet& mocks) {
  std::vector<episode::RunPart> parts;
  const SpendingCap cap = SweepCap(s);
  for (const SweepCell& c : s.cells) {
    episode::RunPart part;
    part.spec = CellSpec(s.matrix, c, db);
    part.task_ids = c.task_ids;
    if (c.agent == AgentKind::kVlm) {
      const bool mock = s.matrix.models[c.model].mock.has_value();
      const agent::vlm::VlmAgentOptions o =
          CellVlm(s.matrix, c, mock ? mocks.BaseUrl(s.matrix, c) : "", part.spec);
      part.make_factory = MakeVlmFactoryMaker(o, db, cap);
    } else {
      part.make_factory = MakeBaselineFactoryMaker(c.agent);
    }
    parts.push_back(std::move(part));
  }
  return parts;
}

// ---- Progress and the summary.

void PrintSweepProgress(const std::vector<SweepCell>& cells, const episode::RunProgress& p) {
  static const bool tty = isatty(fileno(stderr));
  const double per = p.elapsed_s / std::max(1, p.done);
  const double eta = per * (p.total - p.done);
  const SweepCell& cell = cells[p.run];
  if (tty) {
    const int width = 24, filled = p.total ? width * p.done / p.total : width;
    std::fprintf(stderr, "\r[%s%s] %d/%d  ETA %dm%02ds  %s %s %-16s\033[K",
                 std::string(filled, '#').c_str(), std::string(width - filled, '.').c_str(), p.done,
                 p.total, static_cast<int>(eta) / 60, static_cast<int>(eta) % 60,
                 cell.label.c_str(), p.task_id.c_str(), p.termination.c_str());
    if (p.done == p.total) std::fprintf(stderr, "\n");
  } else {
    std::fprintf(stderr, "episode %d/%d %s %s (repeat %d): %s, %d tool calls, ETA %.0f s\n", p.done,
                 p.total, cell.label.c_str(), p.task_id.c_str(), p.repeat, p.termination.c_str(),
                 p.tool_calls, eta);
  }
}

struct Totals {
  int selected = 0, already_done = 0, ran = 0, retried = 0, unfinished = 0, cost_capped = 0,
      not_begun = 0;
};

Totals Sum(const episode::RunsSummary& summary) {
  Totals t;
  for (const episode::RunSummary& r : summary.runs) {
    t.selected += r.selected;
    t.already_done += r.already_done;
    t.ran += r.ran;
    t.retried += r.retried;
    t.unfinished += r.unfinished;
    t.cost_capped += r.cost_capped;
    t.not_begun += r.not_begun;
  }
  return t;
}

void PrintSummary(const Sweep& s, const SweepArgs& a, const episode::RunsSummary& summary) {
  const Totals t = Sum(summary);
  std::printf(
      "sweep %s in %s: %zu cells, %d episodes selected, %d already finished, %d run now in "
      "%.1f s",
      s.matrix.name.c_str(), a.db.c_str(), s.cells.size(), t.selected, t.already_done, t.ran,
      summary.wall_s);
  if (t.ran > 0) {
    std::printf(" (%.1f episodes/min, %d at a time)", 60.0 * t.ran / summary.wall_s, s.matrix.jobs);
  }
  std::printf("\n");
  if (t.retried > 0) {
    std::printf(
        "%d of them had ended without a scored outcome (infra_error, sim_error or cost_cap) or "
        "were left unfinished, and were run again; those attempts are kept in retried_attempts\n",
        t.retried);
  }
  if (t.cost_capped > 0 || t.not_begun > 0) {
    std::printf(
        "the sweep reached its spending cap (max_cost_usd %g): %d episodes stopped as cost_cap "
        "(not scored), %d not begun; run it again with a higher cap to go on\n",
        s.matrix.max_cost_usd, t.cost_capped, t.not_begun);
  }
  if (t.unfinished > 0 || summary.failed_workers > 0) {
    std::printf("%d episodes were not finished (%d workers failed); run the sweep again\n",
                t.unfinished, summary.failed_workers);
  }
  const store::Store db = store::Store::OpenReadOnly(a.db);
  size_t unscored = 0;
  for (const episode::RunSummary& r : summary.runs) {
    unscored += db.UnscoredEpisodeKeys(r.run_id).size();
  }
  if (unscored > 0) {
    std::printf(
        "%zu episodes of the sweep ended in infra_error, sim_error or cost_cap (not scored); run "
        "the sweep again to run them again\n",
        unscored);
  }
}

// One variant per label: the episodes of its cells' runs of this invocation (every env), the
// labels in cell order. A label without finished episodes is left out and named in `empty`.
std::vector<reports::Variant> CellVariants(const Sweep& s, const episode::RunsSummary& summary,
                                           const store::Store& db,
                                           std::vector<std::string>& empty) {
  std::vector<std::string> labels;
  std::map<std::string, std::vector<int64_t>> run_ids;
  for (size_t i = 0; i < s.cells.size(); ++i) {
    if (!run_ids.count(s.cells[i].label)) labels.push_back(s.cells[i].label);
    run_ids[s.cells[i].label].push_back(summary.runs[i].run_id);
  }
  std::vector<reports::Variant> variants;
  for (const std::string& label : labels) {
    reports::Variant v;
    v.name = label;
    store::EpisodeFilter filter;
    filter.run_ids = run_ids[label];
    v.episodes = db.LoadEpisodes(filter);
    const SweepCell& first = *std::find_if(s.cells.begin(), s.cells.end(),
                                           [&](const SweepCell& c) { return c.label == label; });
    std::string where;
    for (size_t i = 0; i < s.cells.size(); ++i) {
      if (s.cells[i].label != label) continue;
      where += (where.empty() ? "" : ", ") + s.cells[i].env + " (run " +
               std::to_string(summary.runs[i].run_id) + ")";
    }
    v.description = std::to_string(v.episodes.size()) + " episodes; " +
                    (first.agent == AgentKind::kVlm ? s.matrix.models[first.model].vlm.model
                                                    : std::string(ToString(first.agent))) +
                    " on " + where;
    if (v.episodes.empty()) {
      empty.push_back(label);
    } else {
      variants.push_back(std::move(v));
    }
  }
  return variants;
}

// The comparison of the cells, the first model cell's label (the first with episodes) as the
// baseline.
void PrintComparison(const Sweep& s, const SweepArgs& a, const episode::RunsSummary& summary) {
  const store::Store db = store::Store::OpenReadOnly(a.db);
  std::vector<std::string> empty;
  const std::vector<reports::Variant> variants = CellVariants(s, summary, db, empty);
  std::printf("\n");
  for (const std::string& label : empty) {
    std::printf("%s has no finished episode yet\n", label.c_str());
  }
  if (variants.size() < 2) {
    std::printf("nothing to compare yet: fewer than two cells have finished episodes\n");
    return;
  }
  reports::CompareOptions options;
  options.shipped_references = LoadShippedReferences();
  options.prices = &s.prices;
  const reports::Comparison comparison = reports::Compare(variants, db.LoadEpisodes(), options);
  const std::string text = reports::RenderComparison(comparison, reports::CompareFormat::kMarkdown);
  std::fwrite(text.data(), 1, text.size(), stdout);
}

// ---- The dry run.

// Mean model calls per episode and tokens per call of a model.
struct ModelRate {
  double calls = kDefaultCallsPerEpisode;
  double prompt = kDefaultPromptTokensPerCall;
  double completion = kDefaultCompletionTokensPerCall;
  int episodes = 0;  // the earlier episodes they come from; 0: the defaults
};

ModelRate RateOf(const std::string& model, const std::vector<store::EpisodeRow>& history) {
  ModelRate rate;
  double calls = 0, prompt = 0, completion = 0;
  for (const store::EpisodeRow& e : history) {
    if (e.model != model || e.tool_calls <= 0 || e.prompt_tokens + e.completion_tokens <= 0) {
      continue;
    }
    ++rate.episodes;
    calls += e.tool_calls;
    prompt += e.prompt_tokens;
    completion += e.completion_tokens;
  }
  if (rate.episodes == 0) return rate;
  rate.calls = calls / rate.episodes;
  rate.prompt = prompt / calls;
  rate.completion = completion / calls;
  return rate;
}

std::string Thousands(double value) {
  std::string digits = std::to_string(static_cast<long long>(value + 0.5));
  for (int i = static_cast<int>(digits.size()) - 3; i > 0; i -= 3) digits.insert(i, ",");
  return digits;
}

// The episodes of `cell` a database already finished with a scored outcome (its runs found by
// label and env).
int FinishedOf(const SweepCell& cell, const std::vector<store::EpisodeRow>& history,
               const std::map<int64_t, store::RunRow>& runs) {
  std::set<std::pair<std::string, int>> keys;
  const std::set<std::string> tasks(cell.task_ids.begin(), cell.task_ids.end());
  for (const store::EpisodeRow& e : history) {
    if (e.label != cell.label || e.env != cell.env || !IsScored(e.termination)) continue;
    if (!tasks.count(e.task_id) || e.repeat >= cell.repeats) continue;
    if (runs.at(e.run_id).record.envs != std::vector<std::string>{cell.env}) continue;
    keys.insert({e.task_id, e.repeat});
  }
  return static_cast<int>(keys.size());
}

// What the database already holds, for the estimate.
struct History {
  std::vector<store::EpisodeRow> episodes;
  std::map<int64_t, store::RunRow> runs;
  std::optional<store::SweepRecord> sweep;
};

History LoadHistory(const std::string& path, const std::string& sweep) {
  History h;
  if (!std::filesystem::exists(path)) return h;
  const store::Store db = store::Store::OpenReadOnly(path);
  h.episodes = db.LoadEpisodes();
  for (store::RunRow& run : db.LoadRuns()) h.runs.emplace(run.id, std::move(run));
  h.sweep = db.FindSweep(sweep);
  return h;
}

// A cell's line of the dry run.
struct CellEstimate {
  int finished = 0, to_run = 0;
  double calls = 0, prompt_tokens = 0, completion_tokens = 0;
  std::optional<double> cost_usd = 0;  // nullopt: the model has no price
};

CellEstimate Estimate(const Sweep& s, const SweepCell& c, const History& h,
                      std::map<std::string, ModelRate>& rates) {
  CellEstimate e;
  e.finished = FinishedOf(c, h.episodes, h.runs);
  e.to_run = std::max(0, c.episodes() - e.finished);
  if (c.agent != AgentKind::kVlm) return e;
  const std::string& model = s.matrix.models[c.model].vlm.model;
  const ModelRate& rate = rates.emplace(model, RateOf(model, h.episodes)).first->second;
  e.calls = e.to_run * rate.calls;
  e.prompt_tokens = e.calls * rate.prompt;
  e.completion_tokens = e.calls * rate.completion;
  const auto price = s.prices.models.find(model);
  if (price == s.prices.models.end()) {
    e.cost_usd = std::nullopt;
  } else {
    e.cost_usd = (e.prompt_tokens * price->second.input_usd_per_mtok +
                  e.completion_tokens * price->second.output_usd_per_mtok) /
                 1e6;
  }
  return e;
}

std::string Usd(double usd) {
  char text[32];
  std::snprintf(text, sizeof(text), "%.2f", usd);
  return text;
}

void PrintDryRunHead(const Sweep& s, const SweepArgs& a, const History& h) {
  for (const std::string& w : s.matrix.warnings) std::printf("warning: %s\n", w.c_str());
  try {
    CheckMatrixUnchanged(s, h.sweep, a);
  } catch (const InputError& e) {
    std::printf("warning: a real run would be refused: %s\n", e.what());
  }
  std::set<std::string> envs;
  for (const SweepCell& c : s.cells) envs.insert(c.env);
  std::printf("sweep %s (%s, matrix %s): %zu cells over %zu env%s, %d at a time, into %s\n\n",
              s.matrix.name.c_str(), a.matrix.c_str(), s.hash.substr(0, 12).c_str(), s.cells.size(),
              envs.size(), envs.size() == 1 ? "" : "s", s.matrix.jobs, a.db.c_str());
}

void DryRun(const Sweep& s, const SweepArgs& a) {
  const History h = LoadHistory(a.db, s.matrix.name);
  PrintDryRunHead(s, a, h);
  std::printf(
      "| cell | env | agent | episodes | finished | to run | model calls | tokens | cost (USD) "
      "|\n|:--|:--|:--|--:|--:|--:|--:|--:|--:|\n");
  std::map<std::string, ModelRate> rates;
  CellEstimate total;
  int episodes = 0;
  double cost_usd = 0;
  bool cost_known = true;  // every model cell's model is priced
  for (const SweepCell& c : s.cells) {
    const CellEstimate e = Estimate(s, c, h, rates);
    episodes += c.episodes();
    total.finished += e.finished;
    total.to_run += e.to_run;
    total.calls += e.calls;
    total.prompt_tokens += e.prompt_tokens;
    total.completion_tokens += e.completion_tokens;
    cost_usd += e.cost_usd.value_or(0);
    cost_known = cost_known && e.cost_usd.has_value();
    const std::string agent =
        c.agent != AgentKind::kVlm
            ? ToString(c.agent)
            : s.matrix.models[c.model].vlm.model + (s.matrix.models[c.model].mock ? " (mock)" : "");
    std::printf("| %s | %s | %s | %d | %d | %d | %s | %s | %s |\n", c.label.c_str(), c.env.c_str(),
                agent.c_str(), c.episodes(), e.finished, e.to_run, Thousands(e.calls).c_str(),
                Thousands(e.prompt_tokens + e.completion_tokens).c_str(),
                e.cost_usd ? Usd(*e.cost_usd).c_str() : "n/a");
  }
  std::printf("| total | | | %d | %d | %d | %s | %s | %s |\n\n", episodes, total.finished,
              total.to_run, Thousands(total.calls).c_str(),
              Thousands(total.prompt_tokens + total.completion_tokens).c_str(),
              cost_known ? Usd(cost_usd).c_str() : "n/a");
  for (const auto& [model, rate] : rates) {
    const std::string from =
        rate.episodes > 0
            ? "the mean of its " + std::to_string(rate.episodes) + " episodes in " + a.db
            : "the default: no episode of it in the database";
    std::printf("%s: %.1f model calls per episode, %s + %s tokens per call (%s)%s\n", model.c_str(),
                rate.calls, Thousands(rate.prompt).c_str(), Thousands(rate.completion).c_str(),
                from.c_str(),
                s.prices.models.count(model) ? "" : "; the price table has no price for it");
  }
  const std::string as_of = s.prices.as_of.empty() ? "" : " as of " + s.prices.as_of;
  const std::string cap =
      s.matrix.max_cost_usd > 0 ? "max_cost_usd " + FormatNumber(s.matrix.max_cost_usd) : "none";
  std::printf("prices: %s%s; cap: %s\nnothing was run (--dry-run)\n", s.prices_source.c_str(),
              as_of.c_str(), cap.c_str());
}

void RunSweep(const SweepArgs& a) {
  const Sweep s = LoadSweep(a);
  if (a.dry_run) {
    DryRun(s, a);
    return;
  }
  RecordSweep(s, a);
  MockFleet mocks;
  const std::vector<episode::RunPart> parts = MakeParts(s, a.db, mocks);
  std::fprintf(stderr, "sweep %s: %zu cells, %d at a time, into %s\n", s.matrix.name.c_str(),
               s.cells.size(), s.matrix.jobs, a.db.c_str());
  episode::RunsSummary summary;
  try {
    summary = episode::ExecuteRuns(parts, s.matrix.jobs, [&](const episode::RunProgress& p) {
      PrintSweepProgress(s.cells, p);
    });
  } catch (...) {
    mocks.StopAll();
    throw;
  }
  mocks.StopAll();
  PrintSummary(s, a, summary);
  if (!a.no_report) PrintComparison(s, a, summary);
  if (Sum(summary).unfinished > 0 || summary.failed_workers > 0) {
    throw InternalError("some episodes did not finish");
  }
}

}  // namespace

void RegisterSweepCommands(CLI::App& app) {
  auto a = std::make_shared<SweepArgs>();
  CLI::App* cmd = app.add_subcommand(
      "sweep",
      "run an experiment matrix (models x prompt packs x modes x maps x envs, plus baseline "
      "agents) as labelled runs over the same tasks, interleaved and resumable, then compare them "
      "(docs/sweeps.md)");
  cmd->add_option("matrix", a->matrix, "the matrix file (YAML)")->required();
  cmd->add_option("--db", a->db, "results database")->capture_default_str();
  cmd->add_option("--jobs", a->jobs,
                  "episodes at a time, across cells, in worker processes (default: the matrix's "
                  "jobs, else 1)");
  cmd->add_flag("--dry-run", a->dry_run,
                "print the cells, their episodes and an estimate of model calls, tokens and cost; "
                "run nothing");
  cmd->add_flag("--allow-changed", a->allow_changed,
                "go on with a matrix that differs from the one this sweep's name was run with in "
                "--db (cells whose configuration changed start new runs)");
  cmd->add_flag("--no-report", a->no_report, "do not print the comparison at the end");
  cmd->add_option("--prices", a->prices,
                  "price table YAML for max_cost_usd and the estimate (default: "
                  "metrics/prices.yaml, built in)");
  cmd->add_option("--models", a->models,
                  "YAML list replacing the matrix's models, e.g. "
                  "'[{label: gpt-4.1, model: gpt-4.1, api_key_env: OPENAI_API_KEY}]'");
  cmd->final_callback([a] { RunSweep(*a); });
}

}  // namespace horti::cli
