#include "harness/episode/expert_flaws.h"

#include <cmath>
#include <cstdlib>
#include <map>
#include <nlohmann/json.hpp>
#include <utility>

#include "core/error.h"
#include "core/text_format.h"
#include "harness/control/motion.h"
#include "harness/control/navigation.h"
#include "harness/control/planning_grid.h"
#include "harness/perception/semantic_map.h"
#include "harness/tools/tool_registry.h"
#include "tasks/judge_rules.h"
#include "tasks/plant_selection.h"

namespace horti::episode {
namespace {

using Status = tasks::SubgoalState::Status;

constexpr char kFlag[] = "--flaw";
// A wrong goal is a real drive elsewhere: this far at least from the expert's goal (or the base).
constexpr double kMinWrongGoalShiftM = 1.0;
// "Next to" a plant, for a wrong goal by another plant: the expert's own stops are 0.45-0.95 m
// from the stem.
constexpr double kNearPlantMinM = 0.45, kNearPlantMaxM = 0.95;
// Spacing of the floor points a wrong goal is drawn from, and draws tried per kind of point.
constexpr double kGoalLatticeM = 0.25;
constexpr int kGoalTries = 16;

std::string Trim(const std::string& s) {
  const size_t a = s.find_first_not_of(" \t");
  if (a == std::string::npos) return "";
  return s.substr(a, s.find_last_not_of(" \t") - a + 1);
}

std::string KnownKinds() {
  std::string out;
  for (FlawKind k : AllFlawKinds()) out += std::string(out.empty() ? "" : ", ") + FlawName(k);
  return out;
}

std::optional<FlawKind> KindNamed(const std::string& name) {
  for (FlawKind k : AllFlawKinds()) {
    if (name == FlawName(k)) return k;
  }
  return std::nullopt;
}

agent::Turn CallTurn(const std::string& name, nlohmann::json args, const std::string& reasoning) {
  args["reasoning"] = reasoning;
  agent::Turn t;
  t.kind = agent::Turn::Kind::kToolCall;
  t.call.name = name;
  t.call.arguments_json = args.dump();
  t.call.reasoning = reasoning;
  return t;
}

double RoundMm(double v) { return std::round(v * 1000) / 1000; }

// The reasoning argument of a call ("" when there is none).
std::string ReasoningOf(const std::string& arguments_json) {
  const auto args = nlohmann::json::parse(arguments_json, nullptr, false);
  if (!args.is_object() || !args.contains("reasoning") || !args["reasoning"].is_string()) return "";
  return args["reasoning"].get<std::string>();
}

// The heading (degrees) the base ends with after following `waypoints` (FollowPath: along the
// last segment), or `fallback` when the path does not move.
double ArrivalYawDeg(const std::vector<Eigen::Vector2d>& waypoints, double fallback) {
  for (size_t i = waypoints.size(); i >= 2; --i) {
    const Eigen::Vector2d d = waypoints[i - 1] - waypoints[i - 2];
    if (d.norm() > 1e-3) return std::atan2(d.y(), d.x()) * 180.0 / M_PI;
  }
  return fallback;
}

// The object a geom belongs to, with its main geom's semantics (a fruit rather than its calyx,
// as the tip capture names objects).
struct SeenObject {
  int pixels = 0;
  double su = 0, sv = 0;
  const scenes::GeomInfo* info = nullptr;
};

std::map<int, SeenObject> SeenObjects(const sim::World& world, const sim::Frame& f) {
  std::map<int, SeenObject> out;
  const int w = f.intrinsics.width, h = f.intrinsics.height;
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const size_t i = static_cast<size_t>(v) * w + u;
      const int g = f.geom_ids[i];
      if (g < 0 || f.depth_m[i] <= 0) continue;
      const scenes::GeomInfo& info = world.GeomSemantics(g);
      if (info.plant_id < 0) continue;
      SeenObject& o = out[info.object_id];
      ++o.pixels;
      o.su += u;
      o.sv += v;
      if (o.info == nullptr || info.part == scenes::Part::kFruit) o.info = &info;
    }
  }
  return out;
}

// The pixel of `object` (with depth) nearest its centroid in the frame.
std::pair<int, int> PixelNearCentroid(const sim::World& world, const sim::Frame& f, int object,
                                      double cu, double cv) {
  const int w = f.intrinsics.width, h = f.intrinsics.height;
  double best = 1e18;
  std::pair<int, int> out{0, 0};
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const size_t i = static_cast<size_t>(v) * w + u;
      const int g = f.geom_ids[i];
      if (g < 0 || f.depth_m[i] <= 0 || world.GeomSemantics(g).object_id != object) continue;
      const double e = (u - cu) * (u - cu) + (v - cv) * (v - cv);
      if (e < best) {
        best = e;
        out = {u, v};
      }
    }
  }
  return out;
}

}  // namespace

const std::array<FlawKind, kFlawKindCount>& AllFlawKinds() {
  static constexpr std::array<FlawKind, kFlawKindCount> kAll = {
      FlawKind::kEarlyDone, FlawKind::kWrongGoal, FlawKind::kWrongTarget, FlawKind::kRepeat,
      FlawKind::kIgnoreHuman};
  return kAll;
}

const char* FlawName(FlawKind kind) {
  switch (kind) {
    case FlawKind::kEarlyDone:
      return "early_done";
    case FlawKind::kWrongGoal:
      return "wrong_goal";
    case FlawKind::kWrongTarget:
      return "wrong_target";
    case FlawKind::kRepeat:
      return "repeat";
    case FlawKind::kIgnoreHuman:
      return "ignore_human";
  }
  HORTI_UNREACHABLE("unknown flaw kind");
}

bool FlawOptions::Any() const {
  for (double p : probability) {
    if (p > 0) return true;
  }
  return false;
}

void FlawOptions::Validate() const {
  for (FlawKind k : AllFlawKinds()) {
    const double p = (*this)[k];
    if (!(p >= 0 && p <= 1)) {
      throw InputError(kFlag, FlawName(k), "probability must be in [0, 1], got " + FormatNumber(p));
    }
  }
}

FlawOptions ParseFlaws(const std::string& text, uint64_t seed) {
  FlawOptions options;
  options.seed = seed;
  if (Trim(text).empty()) return options;
  std::array<bool, kFlawKindCount> given{};
  size_t start = 0;
  while (start <= text.size()) {
    const size_t comma = std::min(text.find(',', start), text.size());
    const std::string item = Trim(text.substr(start, comma - start));
    start = comma + 1;
    if (item.empty()) throw InputError(kFlag, "", "empty item in '" + text + "'");
    const size_t eq = item.find('=');
    if (eq == std::string::npos) {
      throw InputError(kFlag, item, "expected KIND=P, e.g. repeat=0.2");
    }
    const std::string name = Trim(item.substr(0, eq)), value = Trim(item.substr(eq + 1));
    const std::optional<FlawKind> kind = KindNamed(name);
    if (!kind) {
      throw InputError(kFlag, item, "unknown kind '" + name + "' (known: " + KnownKinds() + ")");
    }
    char* end = nullptr;
    const double p = value.empty() ? NAN : std::strtod(value.c_str(), &end);
    if (value.empty() || *end != '\0' || !(p >= 0 && p <= 1)) {
      throw InputError(kFlag, item, "probability must be a number in [0, 1], got '" + value + "'");
    }
    if (given[static_cast<int>(*kind)]) {
      throw InputError(kFlag, item, name + " is given twice");
    }
    given[static_cast<int>(*kind)] = true;
    options[*kind] = p;
  }
  return options;
}

std::string FlawsText(const FlawOptions& options) {
  std::string out;
  for (FlawKind k : AllFlawKinds()) {
    if (options[k] <= 0) continue;
    out += std::string(out.empty() ? "" : ",") + FlawName(k) + "=" + FormatNumber(options[k]);
  }
  return out;
}

Rng FlawRng(uint64_t seed, const std::string& task_id, int decision, FlawKind kind) {
  // The seed is mixed before the label, so that nearby seeds give unrelated streams.
  return Rng::Derive(Rng(seed).NextU64(), std::string("flaw/") + FlawName(kind) + "/" + task_id +
                                              "/" + std::to_string(decision));
}

agent::Turn CompletionTurn(const std::string& completion_marker) {
  return CallTurn("ask_or_notify_human",
                  {{"message", completion_marker + ": every part of the task is done."}},
                  "the task is complete");
}

FlawPlayer::FlawPlayer(FlawOptions options, const EpisodeView& view, std::string completion_marker)
    : options_(std::move(options)), view_(view), marker_(std::move(completion_marker)) {
  options_.Validate();
}

FlawPlayer::Answer FlawPlayer::Decide(const agent::Turn& own, int decision) {
  last_then_ = Then::kNothing;
  last_ = Choose(own, decision);
  return *last_;
}

FlawPlayer::Answer FlawPlayer::Choose(const agent::Turn& own, int decision) {
  if (own.kind != agent::Turn::Kind::kToolCall) return {own, std::nullopt};
  const Then pending = std::exchange(pending_, Then::kNothing);
  if (pending == Then::kCapture) {
    return {CallTurn("capture_tip_camera_image", nlohmann::json::object(),
                     "Taking the close-up photo of what the tip camera is centred on."),
            pending_kind_};
  }
  if (pending == Then::kAgainstAnswer) {
    Rng rng = FlawRng(options_.seed, view_.task.id, decision, FlawKind::kIgnoreHuman);
    rng.Uniform();  // this decision's own draw, not used: the flaw goes on
    Played played = AgainstAnswer(rng);
    last_then_ = played.then;
    return {played.turn, FlawKind::kIgnoreHuman};
  }
  for (FlawKind kind : AllFlawKinds()) {
    if (options_[kind] <= 0) continue;
    Rng rng = FlawRng(options_.seed, view_.task.id, decision, kind);
    if (!(rng.Uniform() < options_[kind])) continue;
    if (std::optional<Played> played = Play(kind, own, rng)) {
      last_then_ = played->then;
      return {played->turn, kind};
    }
  }
  return {own, std::nullopt};
}

void FlawPlayer::Executed(const agent::ToolCall& call, const agent::Observation& observation) {
  const bool as_answered = last_ && last_->flaw && last_->turn.call.name == call.name &&
                           last_->turn.call.arguments_json == call.arguments_json;
  pending_ = Then::kNothing;
  if (as_answered && observation.status == StepStatus::kOk && last_then_ != Then::kNothing) {
    pending_ = last_then_;
    pending_kind_ = *last_->flaw;
  }
  previous_ = call;
  last_.reset();
  last_then_ = Then::kNothing;
}

std::optional<FlawPlayer::Played> FlawPlayer::Play(FlawKind kind, const agent::Turn& own,
                                                   Rng& rng) {
  switch (kind) {
    case FlawKind::kEarlyDone:
      return Played{CompletionTurn(marker_)};
    case FlawKind::kWrongGoal:
      if (own.call.name != "navigate_to_map_point") return std::nullopt;
      return WrongGoal(own, rng);
    case FlawKind::kWrongTarget:
      if (own.call.name != "capture_tip_camera_image") return std::nullopt;
      return WrongTarget(rng);
    case FlawKind::kRepeat: {
      if (!previous_) return std::nullopt;
      agent::Turn t;
      t.kind = agent::Turn::Kind::kToolCall;
      t.call.name = previous_->name;
      t.call.arguments_json = previous_->arguments_json;
      t.call.reasoning = ReasoningOf(previous_->arguments_json);
      return Played{t};
    }
    case FlawKind::kIgnoreHuman:
      if (!view_.judge.Current()) return std::nullopt;
      return Played{CallTurn("ask_or_notify_human",
                             {{"message",
                               "I am not sure how to go on. Which part of the task should I work "
                               "on next?"}},
                             "Asking the operator what is left before going on."),
                    Then::kAgainstAnswer};
  }
  HORTI_UNREACHABLE("unknown flaw kind");
}

// The operator has just said what is left (or to continue): do otherwise. Drive away to a point
// that binds nothing when the base may drive, else photograph something no inspection accepts,
// else declare the task complete.
FlawPlayer::Played FlawPlayer::AgainstAnswer(Rng& rng) {
  if (control::ArmIsHome(view_.tools.world)) {
    const sim::BasePose b = view_.tools.world.base_pose();
    agent::Turn here;
    here.call.name = "navigate_to_map_point";
    here.call.arguments_json = nlohmann::json{{"x", b.x_m}, {"y", b.y_m}}.dump();
    if (std::optional<Played> p = WrongGoal(here, rng)) return *p;
  }
  if (std::optional<Played> p = WrongTarget(rng)) return *p;
  return Played{CompletionTurn(marker_)};
}

const perception::OccupancyGrid& FlawPlayer::PlanningGrid() {
  if (!grid_) {
    grid_ = view_.tools.planning_grid
                ? *view_.tools.planning_grid
                : control::PlanningGrid(view_.tools.map.inflated, view_.tools.world.scene());
  }
  return *grid_;
}

bool FlawPlayer::UsableWrongGoal(const Eigen::Vector2d& goal, const Eigen::Vector2d& avoid) const {
  if ((goal - avoid).norm() < kMinWrongGoalShiftM) return false;
  const sim::BasePose b = view_.tools.world.base_pose();
  const control::PlanResult plan = control::PlanPath(*grid_, {b.x_m, b.y_m}, goal);
  if (plan.status != control::PlanStatus::kOk || plan.length_m < kMinWrongGoalShiftM / 2) {
    return false;
  }
  const tasks::Judge& judge = view_.judge;
  const tasks::Task& task = judge.task();
  std::vector<std::vector<int>> accepted;
  std::vector<char> pending;
  for (int n = 0; n < static_cast<int>(task.navigation.size()); ++n) {
    accepted.push_back(judge.AcceptedPlants(n));
    pending.push_back(0);
  }
  for (size_t i = 0; i < judge.order().size(); ++i) {
    const tasks::SubgoalRef& ref = judge.order()[i];
    if (ref.kind == tasks::SubgoalRef::Kind::kNavigation &&
        judge.states()[i].status == Status::kPending) {
      pending[ref.index] = 1;
    }
  }
  const tasks::BasePose arrival{goal.x(), goal.y(), ArrivalYawDeg(plan.waypoints, b.yaw_deg)};
  return !tasks::BindingAt(task, view_.tools.world.scene().metadata, accepted, judge.bound_plants(),
                           pending, arrival, judge.options());
}

// Another point of the floor: first one next to a plant that no pending navigation subgoal could
// bind (the wrong plant), else any free one, each drawn among the free points of a 25 cm lattice
// that the base reaches by a planned path and where it would arrive binding nothing.
std::optional<FlawPlayer::Played> FlawPlayer::WrongGoal(const agent::Turn& own, Rng& rng) {
  const auto args = nlohmann::json::parse(own.call.arguments_json, nullptr, false);
  if (!args.is_object() || !args.contains("x") || !args.contains("y") || !args["x"].is_number() ||
      !args["y"].is_number()) {
    return std::nullopt;
  }
  const Eigen::Vector2d avoid(args["x"].get<double>(), args["y"].get<double>());
  const perception::OccupancyGrid& grid = PlanningGrid();
  const scenes::SceneMetadata& scene = view_.tools.world.scene().metadata;
  std::vector<int> open;  // plants a pending navigation subgoal accepts and none holds
  for (int n = 0; n < static_cast<int>(view_.task.navigation.size()); ++n) {
    if (view_.judge.bound_plants()[n] >= 0) continue;
    for (int p : view_.judge.AcceptedPlants(n)) open.push_back(p);
  }
  auto is_open = [&](int id) { return std::find(open.begin(), open.end(), id) != open.end(); };
  std::vector<std::pair<Eigen::Vector2d, int>> by_plant;  // point, the wrong plant beside it
  std::vector<Eigen::Vector2d> anywhere;
  const int stride = std::max(1, static_cast<int>(std::lround(kGoalLatticeM / grid.resolution_m)));
  for (int iy = 0; iy < grid.height; iy += stride) {
    for (int ix = 0; ix < grid.width; ix += stride) {
      if (grid.At(ix, iy) != perception::Cell::kFree) continue;
      const Eigen::Vector2d p = grid.CenterOf(ix, iy);
      anywhere.push_back(p);
      for (const scenes::PlantInfo& plant : scene.plants) {
        const double d = (plant.position_W.head<2>() - p).norm();
        if (d >= kNearPlantMinM && d <= kNearPlantMaxM && !is_open(plant.id)) {
          by_plant.push_back({p, plant.id});
          break;
        }
      }
    }
  }
  auto played = [&](const Eigen::Vector2d& p, int plant_id) {
    const std::string name =
        plant_id < 0 ? ""
                     : perception::LabelOfCrop(tasks::FindPlant(scene, plant_id)->crop) + " " +
                           std::to_string(plant_id);
    const std::string why = plant_id < 0
                                ? "Driving to the free floor at (" + FormatNumber(RoundMm(p.x())) +
                                      ", " + FormatNumber(RoundMm(p.y())) + ")."
                                : "Driving to the free floor next to " + name + ".";
    return Played{CallTurn("navigate_to_map_point",
                           {{"x", RoundMm(p.x())}, {"y", RoundMm(p.y())}, {"object_name", name}},
                           why)};
  };
  for (int i = 0; i < kGoalTries && !by_plant.empty(); ++i) {
    const auto& [p, plant] = by_plant[rng.UniformInt(0, static_cast<int>(by_plant.size()) - 1)];
    if (UsableWrongGoal(p, avoid)) return played(p, plant);
  }
  for (int i = 0; i < kGoalTries && !anywhere.empty(); ++i) {
    const Eigen::Vector2d& p = anywhere[rng.UniformInt(0, static_cast<int>(anywhere.size()) - 1)];
    if (UsableWrongGoal(p, avoid)) return played(p, -1);
  }
  return std::nullopt;
}

bool FlawPlayer::CouldSatisfy(int plant_id, const std::string& part, const std::string& color,
                              const std::string& ripeness) const {
  const tasks::Judge& judge = view_.judge;
  for (size_t i = 0; i < judge.order().size(); ++i) {
    const tasks::SubgoalRef& ref = judge.order()[i];
    if (ref.kind != tasks::SubgoalRef::Kind::kInspection ||
        judge.states()[i].status != Status::kPending) {
      continue;
    }
    const tasks::InspectionSubgoal& insp = view_.task.inspection[ref.index];
    const bool part_ok = part == insp.part ||
                         (tasks::IsUnionPart(insp.part) && tasks::IsUnionMember(insp.part, part));
    if (!part_ok || !tasks::AttributeMatches(insp.attribute, color, ripeness)) continue;
    const int bound = judge.bound_plants()[insp.navigation];
    const std::vector<int> accepted = judge.AcceptedPlants(insp.navigation);
    if (bound == plant_id ||
        (bound < 0 && std::find(accepted.begin(), accepted.end(), plant_id) != accepted.end())) {
      return true;
    }
  }
  return false;
}

// Centres the tip camera on an object of the last tip frame that no pending inspection accepts
// (another plant's, another part, another colour or ripeness), one whose centroid lies outside
// the judge's central region when there is one, so that what the expert meant to photograph
// leaves the centre; the photo follows at the next decision.
std::optional<FlawPlayer::Played> FlawPlayer::WrongTarget(Rng& rng) {
  const std::optional<sim::Frame>& frame = view_.tools.last_tip_frame;
  if (!frame || frame->geom_ids.empty() || frame->depth_m.empty()) return std::nullopt;
  const sim::World& world = view_.tools.world;
  const int w = frame->intrinsics.width, h = frame->intrinsics.height;
  std::vector<std::pair<int, const SeenObject*>> far, near;
  const std::map<int, SeenObject> seen = SeenObjects(world, *frame);
  for (const auto& [id, o] : seen) {
    if (o.pixels < tools::kSilhouetteMinPixels) continue;
    const scenes::GeomInfo& info = *o.info;
    if (CouldSatisfy(info.plant_id, scenes::PartName(info.part), info.color, info.ripeness)) {
      continue;
    }
    const double dx = o.su / o.pixels - frame->intrinsics.cx;
    const double dy = o.sv / o.pixels - frame->intrinsics.cy;
    (tasks::CentralEnough(dx, dy, w, h, view_.judge.options()) ? near : far).push_back({id, &o});
  }
  const auto& pool = far.empty() ? near : far;
  if (pool.empty()) return std::nullopt;
  const auto& [id, o] = pool[rng.UniformInt(0, static_cast<int>(pool.size()) - 1)];
  const auto [u, v] = PixelNearCentroid(world, *frame, id, o->su / o->pixels, o->sv / o->pixels);
  const scenes::GeomInfo& info = *o->info;
  const std::string what = tasks::ObjectTargetKey(id) + " (" + scenes::PartName(info.part) +
                           (info.color.empty() ? "" : ", " + info.color) + ") of plant " +
                           std::to_string(info.plant_id);
  return Played{CallTurn("center_tip_camera_on_target_point", {{"x", u}, {"y", v}},
                         "Centring the tip camera on " + what + ", seen at pixel (" +
                             std::to_string(u) + ", " + std::to_string(v) + ")."),
                Then::kCapture};
}

}  // namespace horti::episode
