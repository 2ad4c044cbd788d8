#include "harness/cli/run_commands.h"

#include <unistd.h>

#include <cstdio>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>

#include "agent/human_agent.h"
#include "agent/vlm/vlm_agent.h"
#include "core/error.h"
#include "core/vocabulary.h"
#include "harness/cli/agent_factory.h"
#include "harness/cli/report_commands.h"
#include "harness/episode/run.h"
#include "metrics/prices.h"
#include "reports/report.h"

namespace horti::cli {
namespace {

struct RunArgs {
  episode::RunSpec spec;
  // Parsed into the spec by Run().
  std::string agent = ToString(AgentKind::kExpert);
  std::string mode = ToString(Mode::kRobotCentric);
  std::string supervisor = ToString(SupervisorKind::kJudge);
  std::string image_format = ToString(ImageFormat::kJpeg);
  std::string category;
  agent::vlm::VlmAgentOptions vlm;
  std::string llm_mode = "live";
  double temperature = -1, top_p = -1;
  int64_t vlm_seed = -1;
  int max_tokens = 0;
  double max_cost_usd = 0;
  std::string prices;  // price table for --max-cost-usd; empty: the built-in one
  std::string human_images = "human_images";
  bool no_report = false;
};

// Sampling flags that were given (the rest stay unset and out of the request).
void ApplySampling(RunArgs& a) {
  if (a.temperature >= 0) a.vlm.sampling.temperature = a.temperature;
  if (a.top_p >= 0) a.vlm.sampling.top_p = a.top_p;
  if (a.vlm_seed >= 0) a.vlm.sampling.seed = a.vlm_seed;
  if (a.max_tokens > 0) a.vlm.sampling.max_tokens = a.max_tokens;
}

episode::AgentFactoryMaker MakeAgentFactory(const RunArgs& a) {
  const episode::RunSpec& spec = a.spec;
  if (spec.agent == AgentKind::kExpert || spec.agent == AgentKind::kRandom) {
    return MakeBaselineFactoryMaker(spec.agent);
  }
  if (spec.agent == AgentKind::kHuman) {
    const std::string dir = a.human_images;
    return [dir](int64_t) {
      return episode::AgentFactory([dir](const episode::EpisodeView&) {
        agent::HumanAgentOptions o;
        o.image_dir = dir;
        return std::unique_ptr<agent::Agent>(new agent::HumanAgent(std::cin, std::cout, o));
      });
    };
  }
  const auto prices = std::make_shared<metrics::PriceTable>(
      a.prices.empty() ? metrics::DefaultPriceTable() : metrics::LoadPriceTable(a.prices));
  const std::string model = a.vlm.model;
  if (a.max_cost_usd > 0 && !prices->models.count(model)) {
    throw InputError("--max-cost-usd", "",
                     "the price table (" + (a.prices.empty() ? "built in" : a.prices) +
                         ") has no price for model '" + model +
                         "'; give --prices FILE with its prices");
  }
  SpendingCap cap;
  cap.max_usd = a.max_cost_usd;
  cap.what = "the run's spend on " + model;
  cap.flag = "--max-cost-usd";
  // The run's spend: its stored episodes and retried attempts.
  cap.spent = [prices, model](const store::Store& db, int64_t run_id) {
    const auto [prompt, completion] = db.RunTokens(run_id);
    store::EpisodeRow spend;
    spend.model = model;
    spend.prompt_tokens = prompt;
    spend.completion_tokens = completion;
    return metrics::EpisodeCostUsd(spend, *prices).value_or(0);
  };
  return MakeVlmFactoryMaker(a.vlm, spec.db, cap);
}

void PrintProgress(const episode::RunProgress& p) {
  static const bool tty = isatty(fileno(stderr));
  const double per = p.elapsed_s / std::max(1, p.done);
  const double eta = per * (p.total - p.done);
  if (tty) {
    const int width = 30, filled = p.total ? width * p.done / p.total : width;
    std::fprintf(stderr, "\r[%s%s] %d/%d  ETA %dm%02ds  %-28s %-20s",
                 std::string(filled, '#').c_str(), std::string(width - filled, '.').c_str(), p.done,
                 p.total, static_cast<int>(eta) / 60, static_cast<int>(eta) % 60, p.task_id.c_str(),
                 p.termination.c_str());
    if (p.done == p.total) std::fprintf(stderr, "\n");
  } else {
    std::fprintf(stderr, "episode %d/%d %s (repeat %d): %s, %d tool calls, ETA %.0f s\n", p.done,
                 p.total, p.task_id.c_str(), p.repeat, p.termination.c_str(), p.tool_calls, eta);
  }
}

void Run(RunArgs a) {
  a.spec.agent = ParseAgentKind(a.agent, "--agent");
  a.spec.runner.mode = ParseMode(a.mode, "--mode");
  a.spec.runner.supervisor = ParseSupervisorKind(a.supervisor, "--supervisor");
  a.vlm.image_format = ParseImageFormat(a.image_format, "--image-format");
  if (!a.category.empty()) {
    try {
      size_t used = 0;
      a.spec.category = std::stoi(a.category, &used);
      if (used != a.category.size()) throw std::invalid_argument("");
    } catch (const std::exception&) {
      throw InputError("--category", "", "must be 0..3, got '" + a.category + "'");
    }
  }
  if (a.spec.agent == AgentKind::kVlm) {
    ApplySampling(a);
    a.vlm.llm_mode = agent::vlm::ParseLlmMode(a.llm_mode, "--llm-mode");
    a.vlm.Validate();
    const agent::vlm::PromptPack pack = agent::vlm::LoadPromptPack(a.vlm.prompt);
    a.spec.model = a.vlm.model;
    a.spec.prompt_pack = pack.name;
    a.spec.prompt_pack_hash = pack.Hash();
    a.spec.few_shot = !pack.demonstrations.empty();
    const auto endpoint =
        agent::vlm::ResolveEndpoint(a.vlm, [](const char* n) { return std::getenv(n); });
    a.spec.agent_config_json = VlmConfigJson(a.vlm, endpoint.base_url);
    a.spec.runner.encode_images = true;
    a.spec.runner.image_format = a.vlm.image_format;
  } else if (a.spec.agent == AgentKind::kHuman) {
    if (a.spec.jobs != 1) throw InputError("--jobs", "", "a person drives one episode at a time");
    a.spec.runner.encode_images = true;
    a.spec.runner.image_format = ImageFormat::kPng;
  }
  const episode::RunSummary summary =
      episode::ExecuteRun(a.spec, MakeAgentFactory(a), PrintProgress);
  std::printf("run %lld in %s: %d episodes selected, %d already finished, %d run now in %.1f s",
              static_cast<long long>(summary.run_id), a.spec.db.c_str(), summary.selected,
              summary.already_done, summary.ran, summary.wall_s);
  if (summary.ran > 0) {
    std::printf(" (%.1f episodes/min, peak RSS %.0f MiB per worker)",
                60.0 * summary.ran / summary.wall_s, summary.peak_rss_mib);
  }
  std::printf("\n%s\n", episode::RunConfigLine(a.spec).c_str());
  if (summary.retried > 0) {
    std::printf(
        "%d of them had ended without a scored outcome (infra_error, sim_error or "
        "cost_cap) and were run again; those attempts are kept in retried_attempts\n",
        summary.retried);
  }
  if (summary.cost_capped > 0 || summary.not_begun > 0) {
    std::printf(
        "the run reached its spending cap (--max-cost-usd %g): %d episodes stopped as "
        "cost_cap (not scored), %d not begun; --resume with a higher cap runs them\n",
        a.max_cost_usd, summary.cost_capped, summary.not_begun);
  }
  if (summary.unfinished > 0 || summary.failed_workers > 0) {
    std::printf("%d episodes were not finished (%d workers failed); rerun with --resume\n",
                summary.unfinished, summary.failed_workers);
  }
  const store::Store db = store::Store::OpenReadOnly(a.spec.db);
  const size_t unscored = db.UnscoredEpisodeKeys(summary.run_id).size();
  if (unscored > 0) {
    std::printf(
        "%zu episodes of run %lld ended in infra_error, sim_error or cost_cap (not "
        "scored); rerun with --resume to run them again\n",
        unscored, static_cast<long long>(summary.run_id));
  }
  if (!a.no_report) {
    store::EpisodeFilter filter;
    filter.run_ids = {summary.run_id};
    const auto episodes = db.LoadEpisodes(filter);
    reports::ReportOptions options;
    options.shipped_references = LoadShippedReferences();
    const auto tables = reports::BuildReport(episodes, db.LoadEpisodes({}), options);
    std::printf("\n%s", reports::Render(tables, reports::Format::kMarkdown).c_str());
  }
  if (summary.unfinished > 0 || summary.failed_workers > 0) {
    throw InternalError("some episodes did not finish");
  }
}

}  // namespace

void RegisterRunCommands(CLI::App& app) {
  auto a = std::make_shared<RunArgs>();
  CLI::App* run = app.add_subcommand(
      "run",
      "run a benchmark: an agent on a task suite, every step stored in SQLite, then the report");
  episode::RunSpec& s = a->spec;
  run->add_option("--env", s.env, "greenhouse: complex_poly, mono, simple_poly")
      ->capture_default_str();
  run->add_option("--agent", a->agent, "expert | random | vlm | human")->capture_default_str();
  run->add_option("--label", s.label,
                  "a name for this variant (free text, e.g. gpt-4.1-terse): kept with the run, "
                  "shown by report and compare (`report --by label`, `compare A B`); the same "
                  "configuration under another label is another run");
  run->add_option("--suite", s.suite_file, "task suite file (default: tasks/suites/<env>.json)");
  run->add_option("--map", s.map, "gt | noisy (the env's shipped map) | a map file")
      ->capture_default_str();
  run->add_option("--mode", a->mode,
                  "robot_centric | polar (local navigation tools; the paper's main tables use "
                  "robot_centric)")
      ->capture_default_str();
  run->add_option("--supervisor", a->supervisor,
                  "who answers ask_or_notify_human: judge (the task's progress and why the last "
                  "photo did not count, as the paper's supervisors did) | acknowledge (\"Message "
                  "received. Continue...\")")
      ->capture_default_str();
  run->add_option("--category", a->category, "only tasks of this category (0..3)");
  run->add_option("--episodes", s.episodes, "only the first N tasks of the selection (0: all)")
      ->capture_default_str();
  run->add_option("--repeats", s.repeats, "episodes per task")->capture_default_str();
  run->add_option("--jobs", s.jobs, "episodes in parallel (worker processes)")
      ->capture_default_str();
  run->add_option("--seed", s.seed, "run seed (episode seeds derive from it)")
      ->capture_default_str();
  run->add_option("--db", s.db, "results database")->capture_default_str();
  run->add_flag("--resume", s.resume,
                "continue this configuration's run: skip its finished episodes, run again the "
                "ones a killed process left unfinished or that ended without a scored outcome "
                "(infra_error, sim_error, cost_cap). Without it, a run of the same configuration "
                "is extended by the selected episodes it has not finished (another --category or "
                "--episodes), and refused when it has finished them all");
  run->add_option("--early-stop", s.runner.early_stop_calls,
                  "tool calls without progress before a subgoal is skipped (0: never)")
      ->capture_default_str();
  run->add_flag("--navigate-to-image-point", s.runner.enable_navigate_to_image_point,
                "also serve navigate_to_image_point (in neither of the paper's modes)");
  run->add_flag("--no-report", a->no_report, "do not print the report table at the end");
  // The VLM agent.
  agent::vlm::VlmAgentOptions& v = a->vlm;
  run->add_option("--base-url", v.base_url,
                  "OpenAI-compatible endpoint (default: $OPENAI_BASE_URL or OpenAI)");
  run->add_option("--model", v.model, "model name")->capture_default_str();
  run->add_option("--api-key-env", v.api_key_env, "environment variable holding the API key")
      ->capture_default_str();
  run->add_option("--prompt", v.prompt, "prompt pack: zero_shot | few_shot | a YAML file")
      ->capture_default_str();
  run->add_option("--llm-mode", a->llm_mode, "live | record | replay | record-missing")
      ->capture_default_str();
  run->add_option("--max-concurrency", v.max_concurrency,
                  "in-flight requests per endpoint, all workers")
      ->capture_default_str();
  run->add_option("--temperature", a->temperature,
                  "sampling temperature (unset: the server's default)");
  run->add_option("--top-p", a->top_p, "nucleus sampling (unset: the server's default)");
  run->add_option("--vlm-seed", a->vlm_seed,
                  "the model's sampling seed, where the server honours it");
  run->add_option("--max-tokens", a->max_tokens, "completion token limit per call");
  run->add_option("--timeout-s", v.timeout_s, "per-attempt request timeout")->capture_default_str();
  run->add_option("--connect-timeout-s", v.connect_timeout_s, "connection timeout")
      ->capture_default_str();
  run->add_option("--max-attempts", v.retry.max_attempts, "attempts per model call (retries + 1)")
      ->capture_default_str();
  run->add_option("--image-format", a->image_format, "jpeg | png")->capture_default_str();
  run->add_option("--image-detail", v.image_detail, "auto | low | high")->capture_default_str();
  run->add_option("--episode-token-budget", v.episode_token_budget,
                  "tokens per episode (0: no limit)")
      ->capture_default_str();
  run->add_option("--max-cost-usd", a->max_cost_usd,
                  "stop the run when its model spend reaches this many US dollars (0: no cap); "
                  "the episode in flight ends as cost_cap, not scored");
  run->add_option("--prices", a->prices,
                  "price table YAML for --max-cost-usd (default: metrics/prices.yaml, built in)");
  run->add_option("--human-images", a->human_images, "where --agent human writes the images")
      ->capture_default_str();
  run->final_callback([a] { Run(*a); });
}

}  // namespace horti::cli
