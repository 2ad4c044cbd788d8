#include "harness/cli/report_commands.h"

#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "core/error.h"
#include "harness/cli/parse.h"
#include "harness/episode/run.h"
#include "harness/sim/image_io.h"
#include "harness/store/store.h"
#include "metrics/prices.h"
#include "reports/report.h"
#include "scenes/builtin_scenes.h"

namespace horti::cli {
namespace {

struct ReportArgs {
  std::string db;
  std::string format = "md";
  std::string by = "env";
  bool ci = false;
  int resamples = 2000;
  uint64_t seed = 1;
  std::string spl_reference = "expert";
  std::string reference_db;
  std::string preset;
  std::string prices;
  std::vector<int64_t> runs;
  std::string out;
};

void Report(const ReportArgs& a, const CLI::App& cmd) {
  CheckOutputPath("--out", a.out);
  if (!a.preset.empty()) {
    for (const char* flag : {"--by", "--ci", "--spl-reference", "--reference-db", "--prices"}) {
      if (cmd.count(flag) != 0) {
        throw InputError(
            flag, "",
            "cannot be combined with --preset " + a.preset + " (the preset fixes the tables)");
      }
    }
  }
  if (a.resamples < 100 || a.resamples > 1000000) {
    throw InputError("--resamples", "",
                     "must be in [100, 1000000], got " + std::to_string(a.resamples));
  }
  const store::Store store = store::Store::OpenReadOnly(a.db);
  store::EpisodeFilter filter;
  filter.run_ids = a.runs;
  const std::vector<store::EpisodeRow> episodes = store.LoadEpisodes(filter);
  if (episodes.empty()) {
    std::fprintf(stderr, "%s: no finished episodes%s\n", a.db.c_str(),
                 a.runs.empty() ? "" : " in the given runs");
  }

  reports::ReportOptions options;
  options.split = *metrics::ParseDimension(a.by);  // CLI11 checked the value
  options.spl_reference = *metrics::ParseSplReferenceRule(a.spl_reference);  // CLI11 checked it
  options.intervals = a.ci;
  options.bootstrap.resamples = a.resamples;
  options.bootstrap.seed = a.seed;
  const metrics::PriceTable prices =
      a.prices.empty() ? metrics::DefaultPriceTable() : metrics::LoadPriceTable(a.prices);
  options.prices = &prices;
  options.shipped_references = LoadShippedReferences();

  std::vector<reports::Table> tables;
  if (a.preset == "paper") {
    tables = reports::BuildPaperReport(episodes, options);
  } else {
    std::vector<store::EpisodeRow> reference_pool;
    if (!a.reference_db.empty()) {
      if (a.spl_reference != "expert") {
        throw InputError("--reference-db", "",
                         "holds expert references: use it with --spl-reference expert");
      }
      reference_pool = store::Store::OpenReadOnly(a.reference_db).LoadEpisodes();
    } else {
      reference_pool = store.LoadEpisodes();
    }
    tables = reports::BuildReport(episodes, reference_pool, options);
  }
  const std::string text = reports::Render(tables, *reports::ParseFormat(a.format));
  if (a.out.empty()) {
    std::fwrite(text.data(), 1, text.size(), stdout);
  } else {
    sim::WriteFileAtomically(a.out, text);
    std::fprintf(stderr, "wrote %s (%zu tables)\n", a.out.c_str(), tables.size());
  }
}

}  // namespace

std::vector<metrics::ShippedReferences> LoadShippedReferences() {
  std::vector<metrics::ShippedReferences> out;
  for (const std::string& env : scenes::BuiltinSceneNames()) {
    const std::filesystem::path path = tasks::ShippedSplReferencesPath(episode::DataDir(), env);
    if (std::filesystem::exists(path)) out.push_back(tasks::LoadSplReferences(path));
  }
  return out;
}

void RegisterReportCommands(CLI::App& app) {
  auto a = std::make_shared<ReportArgs>();
  CLI::App* cmd = app.add_subcommand(
      "report",
      "result tables (success rate, tool calls, task completion rate, SPL) from a results "
      "database");
  cmd->add_option("--db", a->db, "results database (SQLite), read only")->required();
  cmd->add_option("--format", a->format, "md | latex | csv")
      ->check(CLI::IsMember({"md", "latex", "csv"}))
      ->capture_default_str();
  cmd->add_option("--by", a->by,
                  "one table per value of: env | agent | model | prompt | map | mode | label, "
                  "plus one over all values")
      ->check(CLI::IsMember({"env", "agent", "model", "prompt", "map", "mode", "label"}))
      ->capture_default_str();
  cmd->add_flag("--ci", a->ci, "add bootstrap 95% intervals of SR, TCR and SPL");
  cmd->add_option("--resamples", a->resamples, "bootstrap resamples (with --ci)")
      ->capture_default_str();
  cmd->add_option("--seed", a->seed, "bootstrap seed (with --ci)")->capture_default_str();
  cmd->add_option("--spl-reference", a->spl_reference,
                  "SPL's reference path: expert (the expert agent's successful run of the task) | "
                  "paper (the first successful human run of the task in the table) | shortest "
                  "(each episode's shortest path achieving its navigation subgoals)")
      ->check(CLI::IsMember({"expert", "paper", "shortest"}))
      ->capture_default_str();
  cmd->add_option("--reference-db", a->reference_db,
                  "take the expert references from this database instead of --db");
  cmd->add_option("--preset", a->preset,
                  "paper: the paper's simulation tables (Tables II-VII), its order and captions")
      ->check(CLI::IsMember({"paper"}));
  cmd->add_option("--prices", a->prices,
                  "price table YAML for the cost column (default: metrics/prices.yaml, built in)");
  cmd->add_option("--run", a->runs, "only these run ids (repeatable)");
  cmd->add_option("--out", a->out, "write the report to this file instead of standard output");
  cmd->final_callback([a, cmd] { Report(*a, *cmd); });
}

}  // namespace horti::cli
