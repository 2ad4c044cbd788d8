#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "agent/agent.h"
#include "core/rng.h"
#include "harness/episode/episode_runner.h"
#include "harness/perception/occupancy_grid.h"

namespace horti::episode {

// The paper's failure kinds, as a flawed mock model plays them (`mock-vlm --flaw`). In the order
// they are tried when several are drawn at one decision (the first that can apply is taken).
enum class FlawKind {
  kEarlyDone,  // "early_done": declares the task complete now
  kWrongGoal,  // "wrong_goal": replaces a navigate_to_map_point goal by a point that binds nothing
  kWrongTarget,  // "wrong_target": before a photo, centres the tip camera on an object no pending
                 // inspection accepts, then photographs it
  kRepeat,       // "repeat": repeats the previous call, tool and arguments
  kIgnoreHuman,  // "ignore_human": asks the operator what to do, then acts against the answer
};
inline constexpr int kFlawKindCount = 5;
// Every kind, in FlawKind order.
const std::array<FlawKind, kFlawKindCount>& AllFlawKinds();
// "early_done", "wrong_goal", ...
const char* FlawName(FlawKind kind);

// The flaws a mock model plays, each taken with its probability at every decision where it can
// apply, and the seed of the draws.
struct FlawOptions {
  std::array<double, kFlawKindCount> probability{};  // by FlawKind, each in [0, 1]
  uint64_t seed = 1;
  double& operator[](FlawKind kind) { return probability[static_cast<int>(kind)]; }
  double operator[](FlawKind kind) const { return probability[static_cast<int>(kind)]; }
  // Whether any probability is above 0.
  bool Any() const;
  // Throws InputError naming --flaw, the kind and the value for a probability outside [0, 1].
  void Validate() const;
};

// Parses `--flaw` text, "KIND=P[,KIND=P...]" (spaces around items are ignored; "" is no flaw).
// Throws InputError naming --flaw, the item and the value: an empty item, an item without '=', an
// unknown kind, a probability that is not a number in [0, 1], a kind given twice.
FlawOptions ParseFlaws(const std::string& text, uint64_t seed = 1);
// The options' flaws as ParseFlaws reads them, in FlawKind order, those above 0 only
// ("wrong_goal=0.2,repeat=0.2"; "" for none).
std::string FlawsText(const FlawOptions& options);

// The generator of flaw `kind`'s draw at decision `decision` of task `task_id`: its first
// Uniform() is the draw (the flaw is taken when it is below the probability and the flaw can
// apply), the next ones choose how the flaw is played. A pure function of its arguments: no
// request order, concurrency or other conversation changes it, and other seeds give independent
// draws. `decision` is 0-based: the number of tool calls the conversation executed before it.
Rng FlawRng(uint64_t seed, const std::string& task_id, int decision, FlawKind kind);

// The completion notice as ExpertPolicy answers it when the expert is done: ask_or_notify_human
// with a message starting with `completion_marker`.
agent::Turn CompletionTurn(const std::string& completion_marker);

// Plays the flaws of one conversation of a mock model (ExpertPolicy's building block): at each
// decision it answers the expert's own turn, or a flaw in its place, from the episode's state as
// the mock replays it (read only). Its state (a flaw played over two decisions) follows from the
// calls executed, so replaying a conversation from its start gives the same answers. Not
// thread-safe.
class FlawPlayer {
 public:
  // What `view` refers to (the replayed episode) must outlive the player.
  FlawPlayer(FlawOptions options, const EpisodeView& view, std::string completion_marker);

  struct Answer {
    agent::Turn turn;
    std::optional<FlawKind> flaw;  // the flaw `turn` plays, nullopt for the expert's own turn
  };
  // The answer at decision `decision` to the expert's own turn: a turn that is not a tool call
  // (the expert is done) as it is; the second step of a flaw begun at the decision before (a
  // photo after a wrong centring, the act against the operator's answer); else the first kind in
  // FlawKind order that is drawn and can apply; else the expert's own turn.
  Answer Decide(const agent::Turn& own, int decision);
  // The call executed after the last Decide (it may differ from the answer) and its result.
  void Executed(const agent::ToolCall& call, const agent::Observation& observation);

 private:
  enum class Then { kNothing, kCapture, kAgainstAnswer };
  struct Played {
    agent::Turn turn;
    Then then = Then::kNothing;  // what the next decision does when `turn` ran as answered
  };
  Answer Choose(const agent::Turn& own, int decision);
  std::optional<Played> Play(FlawKind kind, const agent::Turn& own, Rng& rng);
  Played AgainstAnswer(Rng& rng);
  std::optional<Played> WrongGoal(const agent::Turn& own, Rng& rng);
  std::optional<Played> WrongTarget(Rng& rng);
  // Whether an object (its main geom's semantics) could achieve a pending inspection.
  bool CouldSatisfy(int plant_id, const std::string& part, const std::string& color,
                    const std::string& ripeness) const;
  // Whether arriving at `goal` along the planned path would bind a plant to a navigation subgoal,
  // or the path is no real drive elsewhere: then the point is no wrong goal.
  bool UsableWrongGoal(const Eigen::Vector2d& goal, const Eigen::Vector2d& avoid) const;
  const perception::OccupancyGrid& PlanningGrid();

  FlawOptions options_;
  const EpisodeView view_;  // references into the episode (the view itself may be a temporary)
  std::string marker_;
  std::optional<perception::OccupancyGrid> grid_;  // the navigation tool's grid, on first use
  std::optional<Answer> last_;                     // the last Decide's answer
  Then last_then_ = Then::kNothing;
  std::optional<agent::ToolCall> previous_;  // the last call executed
  Then pending_ = Then::kNothing;            // the second step the next decision plays
  FlawKind pending_kind_ = FlawKind::kWrongTarget;
};

}  // namespace horti::episode
