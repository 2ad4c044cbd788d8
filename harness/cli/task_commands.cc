#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <set>

#include "core/error.h"
#include "core/file_io.h"
#include "core/vocabulary.h"
#include "harness/cli/commands.h"
#include "harness/cli/parse.h"
#include "harness/episode/expert_factory.h"
#include "harness/episode/run.h"
#include "harness/sim/image_io.h"
#include "harness/store/store.h"
#include "scenes/builtin_scenes.h"
#include "tasks/generator.h"
#include "tasks/prompt_parser.h"
#include "tasks/seed_import.h"
#include "tasks/spl_references.h"
#include "tasks/suite.h"

namespace horti::cli {
namespace {

struct GenerateArgs {
  SceneSource source;
  uint64_t seed = 1;
  std::string counts = "20,20,10,10";
  std::string out;
};

void PrintTask(const tasks::Task& t) {
  std::printf("%s  [category %d: %s]\n  \"%s\"\n", t.id.c_str(), static_cast<int>(t.category),
              tasks::CategoryName(t.category), t.prompt.c_str());
  std::printf("  start (%g, %g) heading %g deg\n", t.start.x_m, t.start.y_m, t.start.yaw_deg);
  if (t.ordered) std::printf("  the plants in this order\n");
  const auto order = tasks::SubgoalOrder(t);
  for (size_t i = 0; i < order.size(); ++i) {
    std::printf("  %2zu. %s\n", i + 1, tasks::Describe(t, order[i]).c_str());
  }
  for (const auto& n : t.notes) std::printf("  note: %s\n", n.c_str());
}

void Generate(const GenerateArgs& a) {
  CheckOutputPath("--out", a.out);
  tasks::GeneratorOptions options;
  options.seed = a.seed;
  const std::vector<double> counts = ParseNumbers("--counts", a.counts, 4, "n0,n1,n2,n3");
  for (int c = 0; c < 4; ++c) {
    if (counts[c] != static_cast<int>(counts[c])) {
      throw InputError("--counts", "", "counts must be whole numbers, got " + a.counts);
    }
    options.counts[c] = static_cast<int>(counts[c]);
  }
  options.Validate();
  const scenes::Scene scene = scenes::BuildScene(LoadSceneSpec(a.source));
  const tasks::Suite suite = tasks::GenerateSuite(scene, options);
  sim::WriteFileAtomically(a.out, tasks::SuiteToJson(suite));
  std::printf("wrote %s: %zu tasks for %s (seed %llu, counts %d,%d,%d,%d), content hash %s\n",
              a.out.c_str(), suite.tasks.size(), suite.env.c_str(),
              static_cast<unsigned long long>(a.seed), options.counts[0], options.counts[1],
              options.counts[2], options.counts[3], tasks::SuiteHash(suite).c_str());
}

void Parse(const std::string& prompt, bool json) {
  const tasks::ParsedPrompt p = tasks::ParsePrompt(prompt);
  if (!p.annotated) {
    throw InputError("prompt", "", "cannot annotate \"" + prompt + "\" confidently: " + p.problem);
  }
  tasks::Task t;
  t.id = "parsed";
  t.env = "";
  t.category = p.category;
  t.prompt = prompt;
  t.navigation = p.navigation;
  t.inspection = p.inspection;
  t.ordered = p.ordered;
  if (json) {
    std::printf("%s\n", tasks::TaskToJson(t).c_str());
    return;
  }
  std::printf("category %d (%s): %zu navigation + %zu inspection subgoals\n",
              static_cast<int>(p.category), tasks::CategoryName(p.category), p.navigation.size(),
              p.inspection.size());
  if (p.ordered) std::printf("the plants in this order\n");
  const auto order = tasks::SubgoalOrder(t);
  for (size_t i = 0; i < order.size(); ++i) {
    std::printf("  %2zu. %s\n", i + 1, tasks::Describe(t, order[i]).c_str());
  }
}

void ImportSeed(const std::string& prompts, const std::string& summaries, const std::string& out) {
  if (!std::filesystem::is_directory(out)) {
    throw InputError("--out", "", "directory '" + out + "' does not exist");
  }
  const std::vector<tasks::Suite> suites = tasks::ImportAuthorsSuites(prompts, summaries);
  int total = 0, unannotated = 0;
  for (const auto& s : suites) {
    const std::filesystem::path path = std::filesystem::path(out) / (s.name + ".json");
    sim::WriteFileAtomically(path, tasks::SuiteToJson(s));
    std::printf("wrote %s: %zu tasks, %zu unannotated\n", path.string().c_str(), s.tasks.size(),
                s.unannotated.size());
    total += static_cast<int>(s.tasks.size() + s.unannotated.size());
    unannotated += static_cast<int>(s.unannotated.size());
    for (const auto& u : s.unannotated) {
      std::printf("  unannotated %s (category %d): \"%s\" - %s\n", u.id.c_str(), u.category,
                  u.prompt.c_str(), u.reason.c_str());
    }
  }
  std::printf("annotated %d of %d prompts (%.1f%%)\n", total - unannotated, total,
              total ? 100.0 * (total - unannotated) / total : 0.0);
}

void Show(const std::string& file) {
  const tasks::Suite s = tasks::LoadSuite(file);
  std::printf("suite %s (%s, env %s), %zu tasks, content hash %s\n", s.name.c_str(),
              s.origin.c_str(), s.env.c_str(), s.tasks.size(), tasks::SuiteHash(s).c_str());
  for (const auto& t : s.tasks) PrintTask(t);
  for (const auto& u : s.unannotated) {
    std::printf("unannotated %s: \"%s\" - %s\n", u.id.c_str(), u.prompt.c_str(), u.reason.c_str());
  }
}

void Rehash(const std::string& file) {
  const tasks::Suite s = tasks::LoadSuite(file, /*check_hash=*/false);
  sim::WriteFileAtomically(file, tasks::SuiteToJson(s));
  std::printf("%s: content hash %s\n", file.c_str(), tasks::SuiteHash(s).c_str());
}

struct ReferenceArgs {
  std::string env = "complex_poly";
  int jobs = 1;
  std::string db;
  std::string out;
  bool check = false;
};

// The distance of each successful episode of the expert's run of `suite` among `episodes` (the
// ground-truth map, robot-centric mode, unlabelled); throws InputError naming `source` unless
// every task of the suite has a scored episode.
std::map<std::string, double> ExpertDistances(const std::vector<store::EpisodeRow>& episodes,
                                              const tasks::Suite& suite,
                                              const std::string& source) {
  const std::string hash = tasks::StoredSuiteHash(suite);
  std::map<std::string, double> completed;
  std::set<std::string> scored;
  for (const store::EpisodeRow& e : episodes) {
    if (e.agent != ToString(AgentKind::kExpert) || e.env != suite.env || e.suite_hash != hash ||
        e.map != ToString(MapKind::kGroundTruth) || e.mode != ToString(Mode::kRobotCentric) ||
        e.repeat != 0 || !e.label.empty() || !IsScored(e.termination) || scored.count(e.task_id)) {
      continue;
    }
    scored.insert(e.task_id);
    if (e.success) completed[e.task_id] = e.traveled_m;
  }
  std::string missing;
  int count = 0;
  for (const tasks::Task& t : suite.tasks) {
    if (scored.count(t.id)) continue;
    if (++count <= 5) missing += (missing.empty() ? "" : ", ") + t.id;
  }
  if (count > 0) {
    throw InputError(source, "",
                     "has no scored expert episode (ground-truth map, robot_centric, no label) "
                     "of " +
                         std::to_string(count) + " tasks of suite " + suite.name + " (" + missing +
                         (count > 5 ? ", ..." : "") + ")");
  }
  return completed;
}

// Runs the expert on every task of the suite (ground-truth map, robot-centric mode, seed 1) in a
// scratch database and returns the distance of each successful episode.
std::map<std::string, double> RunExpert(episode::RunSpec spec, const tasks::Suite& suite) {
  const std::filesystem::path scratch =
      std::filesystem::temp_directory_path() / ("horti-references-" + std::to_string(::getpid()));
  std::filesystem::create_directories(scratch);
  spec.db = (scratch / "references.sqlite").string();
  try {
    const episode::RunSummary summary = episode::ExecuteRun(
        spec, [](int64_t) { return episode::MakeExpertFactory(); },
        [](const episode::RunProgress& p) {
          // On a terminal, one line that counts up; otherwise a line every ten episodes.
          if (isatty(fileno(stderr))) {
            std::fprintf(stderr, "\rexpert %d/%d %-24s%s", p.done, p.total, p.task_id.c_str(),
                         p.done == p.total ? "\n" : "");
          } else if (p.done % 10 == 0 || p.done == p.total) {
            std::fprintf(stderr, "expert %d/%d episodes\n", p.done, p.total);
          }
        });
    if (summary.unfinished > 0 || summary.failed_workers > 0) {
      throw InternalError("the expert's run did not finish every episode");
    }
    auto completed = ExpertDistances(store::Store::OpenReadOnly(spec.db).LoadEpisodes(), suite,
                                     "the expert's run");
    std::filesystem::remove_all(scratch);
    return completed;
  } catch (...) {
    std::filesystem::remove_all(scratch);
    throw;
  }
}

void References(const ReferenceArgs& a) {
  CheckOutputPath("--out", a.out);
  episode::RunSpec spec;
  spec.env = a.env;
  spec.jobs = a.jobs;
  spec.map = ToString(MapKind::kGroundTruth);
  spec.runner.mode = Mode::kRobotCentric;
  spec.Validate();
  const tasks::Suite suite = episode::LoadRunSuite(spec);
  const std::map<std::string, double> completed =
      a.db.empty() ? RunExpert(spec, suite)
                   : ExpertDistances(store::Store::OpenReadOnly(a.db).LoadEpisodes(), suite, a.db);
  const std::string text = tasks::SplReferencesToJson(tasks::MakeSplReferences(suite, completed));
  const std::string out =
      a.out.empty() ? tasks::ShippedSplReferencesPath(episode::DataDir(), a.env).string() : a.out;
  if (a.check) {
    const std::string shipped = ReadFileOrThrow(out, "SPL reference file");
    if (shipped != text) {
      throw InputError(out, "",
                       "differs from the references regenerated now; run `horti-bench tasks "
                       "references --env " +
                           a.env + "` and review the diff");
    }
    std::printf("%s: regenerated byte for byte (%zu of %zu tasks referenced)\n", out.c_str(),
                completed.size(), suite.tasks.size());
    return;
  }
  sim::WriteFileAtomically(out, text);
  std::printf("wrote %s: %zu of %zu tasks referenced (the expert failed %zu)\n", out.c_str(),
              completed.size(), suite.tasks.size(), suite.tasks.size() - completed.size());
}

}  // namespace

void RegisterTaskCommands(CLI::App& app) {
  CLI::App* tasks_cmd =
      app.add_subcommand("tasks", "generate, parse, import and inspect task suites");
  tasks_cmd->require_subcommand(1);

  auto g = std::make_shared<GenerateArgs>();
  CLI::App* gen = tasks_cmd->add_subcommand(
      "generate", "random feasible tasks with paraphrased prompts (a suite file)");
  AddSceneSourceOptions(*gen, g->source, "");
  gen->add_option("--seed", g->seed, "generator seed")->capture_default_str();
  gen->add_option("--counts", g->counts, "tasks per category 0,1,2,3")->capture_default_str();
  gen->add_option("--out", g->out, "suite file to write")->required();
  gen->final_callback([g] { Generate(*g); });

  auto prompt = std::make_shared<std::string>();
  auto json = std::make_shared<bool>(false);
  CLI::App* parse = tasks_cmd->add_subcommand(
      "parse", "print the navigation and inspection subgoals of a prompt");
  parse->add_option("prompt", *prompt, "the task prompt")->required();
  parse->add_flag("--json", *json, "print the task JSON of a suite file");
  parse->final_callback([prompt, json] { Parse(*prompt, *json); });

  auto prompts = std::make_shared<std::string>();
  auto summaries = std::make_shared<std::string>();
  auto out_dir = std::make_shared<std::string>();
  CLI::App* import = tasks_cmd->add_subcommand(
      "import-seed", "turn the authors' released prompts into one suite per env");
  import->add_option("--prompts", *prompts, "unique_tasks_prompts.json")->required();
  import->add_option("--summaries", *summaries, "human_tasks_summary.yaml (start poses)")
      ->required();
  import->add_option("--out", *out_dir, "directory for authors_<env>.json")->required();
  import->final_callback([prompts, summaries, out_dir] { ImportSeed(*prompts, *summaries, *out_dir);
});

auto show_file = std::make_shared<std::string>();
CLI::App* show = tasks_cmd->add_subcommand("show", "check a suite file and list its tasks");
show->add_option("file", *show_file, "suite file")->required();
show->final_callback([show_file] { Show(*show_file); });

auto rehash_file = std::make_shared<std::string>();
CLI::App* rehash = tasks_cmd->add_subcommand(
    "rehash", "accept a hand-edited suite: validate it and write its new content hash");
rehash->add_option("file", *rehash_file, "suite file")->required();
rehash->final_callback([rehash_file] { Rehash(*rehash_file); });

auto ref = std::make_shared<ReferenceArgs>();
CLI::App* references = tasks_cmd->add_subcommand(
    "references",
    "regenerate an env's shipped SPL references: the expert's path length on every task of the "
    "default suite (tasks/suites/<env>.references.json)");
references->add_option("--env", ref->env, "complex_poly | mono | simple_poly")
    ->capture_default_str();
references->add_option("--jobs", ref->jobs, "episodes in parallel")->capture_default_str();
references->add_option("--db", ref->db,
                       "take the expert's episodes from this results database (a `run --env ENV` "
                       "of the expert with the defaults) instead of running them");
references->add_option("--out", ref->out, "file to write (default: the shipped file)");
references->add_flag("--check", ref->check,
                     "write nothing; fail unless the file equals the regenerated references");
references->final_callback([ref] { References(*ref); });
}  // namespace horti::cli

}  // namespace horti::cli
