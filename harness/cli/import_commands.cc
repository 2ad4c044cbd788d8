#include "harness/cli/import_commands.h"

#include <cstdio>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "core/error.h"
#include "harness/cli/parse.h"
#include "harness/store/authors_import.h"
#include "harness/store/store.h"

namespace horti::cli {
namespace {

struct ImportArgs {
  std::string human;
  std::string vlm;
  std::string db;
};

void ImportSeed(const ImportArgs& a) {
  if (a.human.empty() && a.vlm.empty()) {
    throw InputError("--human/--vlm", "", "give at least one of the authors' summary files");
  }
  CheckOutputPath("--db", a.db);
  // Read and check the files before creating or touching the database.
  std::vector<store::AuthorsEpisode> episodes = store::ReadAuthorsRelease(a.human, a.vlm);
  store::Store store = store::Store::Open(a.db);
  const store::AuthorsImportSummary s = store::ImportAuthorsEpisodes(store, std::move(episodes));
  std::printf("%s: read %d episodes, added %d (%d runs)%s\n", a.db.c_str(), s.episodes_read,
              s.episodes_added, s.runs,
              s.episodes_added < s.episodes_read ? "; the others were imported before" : "");
}

}  // namespace

void RegisterImportCommands(CLI::App& app) {
  auto a = std::make_shared<ImportArgs>();
  CLI::App* cmd = app.add_subcommand(
      "import-seed",
      "load the paper authors' released episode summaries (human_tasks_summary.yaml, "
      "vlm_tasks_summary.yaml) into a results database");
  cmd->add_option("--human", a->human, "the authors' human_tasks_summary.yaml");
  cmd->add_option("--vlm", a->vlm, "the authors' vlm_tasks_summary.yaml");
  cmd->add_option("--db", a->db, "results database to create or add to")->required();
  cmd->final_callback([a] { ImportSeed(*a); });
}

}  // namespace horti::cli
