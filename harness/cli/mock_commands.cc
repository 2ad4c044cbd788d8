#include "harness/cli/mock_commands.h"

#include <signal.h>

#include <cstdio>
#include <memory>
#include <string>

#include "agent/vlm/mock_server.h"
#include "agent/vlm/prompt_pack.h"
#include "core/error.h"
#include "core/vocabulary.h"
#include "harness/episode/expert_policy.h"
#include "harness/episode/run.h"

namespace horti::cli {
namespace {

struct MockArgs {
  std::string script;
  std::string policy;
  episode::RunSpec suite;  // --env, --suite, --map for --policy expert
  std::string prompt = "zero_shot";
  std::string host = "127.0.0.1";
  int port = 0;
  std::string model = "mock-vlm";
  std::vector<std::string> flaws;  // --flaw, each KIND=P[,KIND=P...]
  uint64_t seed = 1;
};

// Every --flaw given, as one list.
std::string JoinedFlaws(const std::vector<std::string>& flaws) {
  std::string out;
  for (const std::string& f : flaws) out += (out.empty() ? "" : ",") + f;
  return out;
}

void RunMock(const MockArgs& a) {
  if (a.port < 0 || a.port > 65535) {
    throw InputError("--port", "", "must be in [0, 65535], got " + std::to_string(a.port));
  }
  if (a.script.empty() == a.policy.empty()) {
    throw InputError("--script", "", "give either --script FILE or --policy expert");
  }
  if (!a.flaws.empty() && a.policy.empty()) {
    throw InputError("--flaw", "", "needs --policy expert (a script plays no flaws)");
  }
  const episode::FlawOptions flaws = episode::ParseFlaws(JoinedFlaws(a.flaws), a.seed);
  std::unique_ptr<episode::ExpertPolicy> expert;
  std::vector<agent::vlm::MockReply> script;
  if (!a.policy.empty()) {
    const agent::vlm::PromptPack pack = agent::vlm::LoadPromptPack(a.prompt);
    expert = std::make_unique<episode::ExpertPolicy>(episode::LoadRunSuite(a.suite), a.suite.map,
                                                     pack.completion_marker, a.model, flaws);
  } else {
    script = agent::vlm::LoadMockScript(a.script);
  }
  // Block the stop signals before the server's threads start (they inherit the mask), so that
  // only sigwait below receives them.
  sigset_t stop;
  sigemptyset(&stop);
  sigaddset(&stop, SIGINT);
  sigaddset(&stop, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &stop, nullptr);
  std::unique_ptr<agent::vlm::MockServer> server_ptr =
      expert ? std::make_unique<agent::vlm::MockServer>(
                   [&](const std::string& body) { return expert->Respond(body); },
                   agent::vlm::MockServerOptions{a.host, a.port, a.model})
             : std::make_unique<agent::vlm::MockServer>(
                   std::move(script), agent::vlm::MockServerOptions{a.host, a.port, a.model});
  agent::vlm::MockServer& server = *server_ptr;
  std::printf("%d\n", server.port());
  std::fflush(stdout);
  const std::string what = !expert       ? a.script
                           : flaws.Any() ? "the expert on " + a.suite.env + " with flaws " +
                                               episode::FlawsText(flaws) + ", seed " +
                                               std::to_string(flaws.seed)
                                         : "the expert on " + a.suite.env;
  std::fprintf(stderr, "mock-vlm: serving %s (%s) until SIGINT or SIGTERM\n",
               server.base_url().c_str(), what.c_str());
  int signal_number = 0;
  sigwait(&stop, &signal_number);
  server.Stop();
  std::fprintf(stderr, "mock-vlm: stopped after %zu requests\n", server.requests().size());
}

struct PromptArgs {
  std::string prompt = "zero_shot";
  std::string mode = ToString(Mode::kRobotCentric);
  std::string map = ToString(MapKind::kGroundTruth);
  std::string task = "{task}";
};

void ShowPrompt(const PromptArgs& a) {
  const Mode mode = ParseMode(a.mode, "--mode");
  const MapKind map = ParseMapKind(a.map, "--map");
  const agent::vlm::PromptPack pack = agent::vlm::LoadPromptPack(a.prompt);
  std::printf(
      "name: %s\nversion: %d\nsource: %s\nsha256: %s\n\n--- system ---\n%s\n\n--- user ---\n%s\n",
      pack.name.c_str(), pack.version, pack.source.c_str(), pack.Hash().c_str(),
      pack.SystemMessage(ToString(mode), ToString(map)).c_str(), pack.TaskMessage(a.task).c_str());
}

}  // namespace

void RegisterMockCommands(CLI::App& app) {
  auto a = std::make_shared<MockArgs>();
  CLI::App* cmd = app.add_subcommand(
      "mock-vlm",
      "serve an OpenAI-compatible mock model on the loopback interface (prints the port)");
  cmd->add_option("--script", a->script,
                  "YAML or JSON list of replies and faults, answered in order "
                  "(format: agent/vlm/README.md)");
  cmd->add_option("--policy", a->policy,
                  "expert: play the scripted expert on the task named in the prompt")
      ->check(CLI::IsMember({"expert"}));
  cmd->add_option("--env", a->suite.env, "the expert's greenhouse")->capture_default_str();
  cmd->add_option("--suite", a->suite.suite_file, "the expert's task suite (default: the env's)");
  cmd->add_option("--map", a->suite.map, "the expert's map: gt | noisy | FILE")
      ->capture_default_str();
  cmd->add_option("--prompt", a->prompt, "prompt pack whose completion marker the expert uses")
      ->capture_default_str();
  cmd->add_option("--port", a->port, "port to listen on; 0 picks a free one")
      ->capture_default_str();
  cmd->add_option("--host", a->host, "address to listen on")->capture_default_str();
  cmd->add_option("--model", a->model, "model id listed by GET /v1/models")->capture_default_str();
  cmd->add_option("--flaw", a->flaws,
                  "KIND=P[,KIND=P...]: with --policy expert, a model of known skill: at each "
                  "decision where it can apply, flaw KIND replaces the expert's call with "
                  "probability P. Kinds: early_done (declare the task complete now), wrong_goal "
                  "(navigate to a point that reaches no target plant), wrong_target (centre the "
                  "tip camera on an object no inspection accepts, then photograph it), repeat "
                  "(the previous call again), ignore_human (ask the operator, then act against "
                  "the answer). Repeatable; docs/vlm.md")
      ->type_name("KIND=P,...");
  cmd->add_option("--seed", a->seed,
                  "seed of the flaws' draws: each draw depends only on the seed, the task, the "
                  "decision's index in the conversation and the kind")
      ->capture_default_str();
  cmd->final_callback([a] { RunMock(*a); });
}

void RegisterPromptCommands(CLI::App& app) {
  auto a = std::make_shared<PromptArgs>();
  CLI::App* cmd = app.add_subcommand(
      "prompt", "print a prompt pack's system and first user message, with its name and hash");
  cmd->add_option("--prompt", a->prompt, "zero_shot | few_shot | PATH to a pack file")
      ->capture_default_str();
  cmd->add_option("--mode", a->mode, "polar | robot_centric")->capture_default_str();
  cmd->add_option("--map", a->map,
                  "gt | noisy: the map kind the episode runs on (`run --map`; a map file is noisy)")
      ->capture_default_str();
  cmd->add_option("--task", a->task, "task prompt to show in the first user message");
  cmd->final_callback([a] { ShowPrompt(*a); });
}

}  // namespace horti::cli
