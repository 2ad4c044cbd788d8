// `horti-bench judge`: the labelled set of captures that calibrates and proves the judge's framing
// rule (docs/tasks.md). A set is a JSON file of poses and inspections, so every capture
// regenerates with the code: `sample` draws one from an expert run's database, `sheet` renders its
// captures for labelling by eye, `check` regenerates every capture, judges it and compares the
// verdict with the label.
#include <algorithm>
#include <array>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <random>
#include <set>

#include "core/error.h"
#include "core/file_io.h"
#include "core/text_format.h"
#include "harness/cli/commands.h"
#include "harness/episode/episode_runner.h"
#include "harness/episode/run.h"
#include "harness/perception/views.h"
#include "harness/sim/image_io.h"
#include "harness/sim/renderer.h"
#include "harness/store/store.h"
#include "harness/tools/tool_registry.h"
#include "scenes/builtin_scenes.h"
#include "tasks/judge_rules.h"
#include "tasks/plant_selection.h"
#include "tasks/suite.h"

namespace horti::cli {
namespace {

// Why a person rejects a capture; the judge's faults in the set's words.
const std::vector<std::string>& RejectReasons() {
  static const std::vector<std::string> reasons = {"absent", "attribute", "cropped",   "hidden",
                                                   "small",  "close",     "off_centre"};
  return reasons;
}

struct Entry {
  std::string id, env, source;
  sim::BasePose base;
  std::array<double, 6> arm{};
  std::string part, attribute;
  std::string label;  // "accept", "reject" or "" (not labelled yet)
  std::string why;    // for a reject: one of RejectReasons()
};

std::vector<Entry> LoadSet(const std::string& path) {
  const nlohmann::json j =
      nlohmann::json::parse(ReadFileOrThrow(path, "capture set"), nullptr, false);
  if (j.is_discarded() || !j.is_object() || !j.contains("captures") || !j["captures"].is_array()) {
    throw InputError(path, "captures", "must be a JSON object with a `captures` array");
  }
  std::vector<Entry> out;
  for (size_t i = 0; i < j["captures"].size(); ++i) {
    const nlohmann::json& c = j["captures"][i];
    const std::string field = "captures[" + std::to_string(i) + "]";
    try {
      Entry e;
      e.id = c.at("id").get<std::string>();
      e.env = c.at("env").get<std::string>();
      e.source = c.at("source").get<std::string>();
      const auto base = c.at("base").get<std::vector<double>>();
      const auto arm = c.at("arm").get<std::vector<double>>();
      if (base.size() != 3 || arm.size() != 6) throw std::invalid_argument("base/arm size");
      e.base = {base[0], base[1], base[2]};
      std::copy(arm.begin(), arm.end(), e.arm.begin());
      e.part = c.at("part").get<std::string>();
      e.attribute = c.value("attribute", "");
      e.label = c.value("label", "");
      e.why = c.value("why", "");
      if (!e.label.empty() && e.label != "accept" && e.label != "reject") {
        throw InputError(path, field + ".label", "must be accept or reject, got '" + e.label + "'");
      }
      if (e.label == "reject" && std::find(RejectReasons().begin(), RejectReasons().end(), e.why) ==
                                     RejectReasons().end()) {
        throw InputError(path, field + ".why", "unknown reason '" + e.why + "'");
      }
      out.push_back(std::move(e));
    } catch (const InputError&) {
      throw;
    } catch (const std::exception& ex) {
      throw InputError(path, field, std::string("malformed entry: ") + ex.what());
    }
  }
  return out;
}

nlohmann::ordered_json EntryJson(const Entry& e) {
  auto r = [](double v, int d) { return std::stod(FormatNumber(v, d)); };
  nlohmann::ordered_json j;
  j["id"] = e.id;
  j["env"] = e.env;
  j["source"] = e.source;
  j["base"] = {r(e.base.x_m, 4), r(e.base.y_m, 4), r(e.base.yaw_deg, 3)};
  j["arm"] = nlohmann::ordered_json::array();
  for (double q : e.arm) j["arm"].push_back(r(q, 5));
  j["part"] = e.part;
  j["attribute"] = e.attribute;
  j["label"] = e.label;
  j["why"] = e.why;
  return j;
}

void SaveSet(const std::vector<Entry>& entries, const std::string& path) {
  nlohmann::ordered_json j;
  j["captures"] = nlohmann::ordered_json::array();
  for (const Entry& e : entries) j["captures"].push_back(EntryJson(e));
  sim::WriteFileAtomically(path, j.dump(1) + "\n");
}

// One env's world and renderer, built on first use.
class Stage {
 public:
  struct Shot {
    tools::TipCapture capture;
    sim::Frame frame;
  };
  Shot Take(const Entry& e) {
    Env& env = EnvOf(e.env);
    env.world->SetBasePose(e.base);
    env.world->SetArmJoints(e.arm);
    tools::ToolContext context{*env.world, *env.renderer, map_, supervisor_};
    const tools::ToolResult r =
        registry_.Execute(context, "capture_tip_camera_image", R"({"reasoning": "labelled set"})");
    if (!r.ok() || context.captures.empty()) {
      throw InternalError("capture failed for " + e.id + ": " + r.text);
    }
    Shot s{context.captures.back(), std::move(*context.last_tip_frame)};
    return s;
  }

 private:
  struct Env {
    std::unique_ptr<sim::World> world;
    std::unique_ptr<sim::Renderer> renderer;
  };
  Env& EnvOf(const std::string& name) {
    auto it = envs_.find(name);
    if (it != envs_.end()) return it->second;
    Env env;
    env.world = std::make_unique<sim::World>(scenes::BuildScene(scenes::LoadBuiltinScene(name)));
    env.renderer = std::make_unique<sim::Renderer>(*env.world);
    return envs_.emplace(name, std::move(env)).first->second;
  }
  std::map<std::string, Env> envs_;
  perception::SemanticMap map_;
  tools::ScriptedSupervisor supervisor_;
  tools::ToolRegistry registry_ = [] {
    tools::ToolRegistry r;
    tools::RegisterObservationTools(r);
    return r;
  }();
};

// The judge's verdict on a capture for an inspection of `part`/`attribute` on any plant: the best
// target's fault (kNone when one passes), and that target.
struct Verdict {
  tasks::TargetFault fault = tasks::TargetFault::kTooSmall;
  bool any_target = false;
  tasks::CaptureTarget target;
};
Verdict Judge(const tasks::CaptureTruth& truth, const Entry& e,
              const tasks::JudgeOptions& options) {
  std::set<int> plants;
  for (const auto& o : truth.objects) plants.insert(o.plant_id);
  Verdict best;
  for (int plant : plants) {
    for (const tasks::CaptureTarget& t : tasks::CaptureTargets(truth, e.part, plant)) {
      const tasks::TargetFault f =
          tasks::AssessTarget(t, e.attribute, truth.width, truth.height, options);
      if (f == tasks::TargetFault::kNone) return {f, true, t};
      // The most telling fault: one of a target of the asked attribute, drawn alone if any is.
      const bool asked = f != tasks::TargetFault::kAttribute;
      if (!best.any_target || (best.fault == tasks::TargetFault::kAttribute && asked) ||
          (asked && !best.target.outline.known() && t.outline.known())) {
        best = {f, true, t};
      }
    }
  }
  return best;
}

std::string ReasonOf(const Verdict& v) {
  if (!v.any_target) return "absent";
  switch (v.fault) {
    case tasks::TargetFault::kNone:
      return "";
    case tasks::TargetFault::kAttribute:
      return "attribute";
    case tasks::TargetFault::kCropped:
      return "cropped";
    case tasks::TargetFault::kHidden:
      return "hidden";
    case tasks::TargetFault::kTooSmall:
      return "small";
    case tasks::TargetFault::kTooClose:
      return "close";
    case tasks::TargetFault::kOffCentre:
      return "off_centre";
    case tasks::TargetFault::kNotSubject:
      return "not_subject";
  }
  return "?";
}

// --- sample ---------------------------------------------------------------------------------

struct SampleArgs {
  std::string db;
  std::string out;
  int misframed = 2;
  int per_env = 40;
  uint64_t seed = 1;
};

// The inspection an expert capture aimed at: the one it achieved (`achieved` set), else the
// first still pending.
std::optional<tasks::InspectionSubgoal> AimOf(const tasks::Task& task,
                                              const std::vector<store::SubgoalRow>& rows, int step,
                                              bool& achieved) {
  achieved = false;
  const std::vector<tasks::SubgoalRef> order = tasks::SubgoalOrder(task);
  std::optional<tasks::InspectionSubgoal> pending;
  for (size_t i = 0; i < order.size() && i < rows.size(); ++i) {
    if (order[i].kind != tasks::SubgoalRef::Kind::kInspection) continue;
    const auto& row = rows[i];
    const tasks::InspectionSubgoal& insp = task.inspection[order[i].index];
    if (row.state == SubgoalStatus::kAchieved && row.step == step) {
      achieved = true;
      return insp;
    }
    const bool open = row.state == SubgoalStatus::kPending || !row.step || *row.step > step;
    if (open && !pending) pending = insp;
  }
  return pending;
}

void Sample(const SampleArgs& a) {
  const store::Store db = store::Store::OpenReadOnly(a.db);
  std::mt19937_64 rng(a.seed);
  std::map<std::string, std::map<std::string, tasks::Task>> suites;  // env -> id -> task
  std::map<std::string, int> taken;
  std::vector<Entry> out;
  for (const store::EpisodeRow& ep : db.LoadEpisodes({})) {
    if (!suites.count(ep.env)) {
      for (const tasks::Task& t :
           tasks::LoadSuite(episode::DataDir() + "/tasks/suites/" + ep.env + ".json").tasks) {
        suites[ep.env][t.id] = t;
      }
    }
    auto task = suites[ep.env].find(ep.task_id);
    if (task == suites[ep.env].end()) continue;
    const auto rows = db.LoadSubgoals(ep.episode_id);
    for (const store::CaptureRow& c : db.LoadCaptures(ep.episode_id)) {
      if (taken[ep.env] >= a.per_env) break;
      const nlohmann::json truth = nlohmann::json::parse(c.ground_truth_json);
      if (!truth.contains("arm_joints_rad")) continue;
      bool achieved = false;
      const auto aim = AimOf(task->second, rows, c.step, achieved);
      if (!aim) continue;
      Entry e;
      e.env = ep.env;
      e.source = "expert";
      const auto base = truth["base"].get<std::vector<double>>();
      e.base = {base[0], base[1], base[2]};
      const auto arm = truth["arm_joints_rad"].get<std::vector<double>>();
      std::copy(arm.begin(), arm.end(), e.arm.begin());
      e.part = aim->part;
      e.attribute = aim->attribute;
      e.id = ep.env + "-" + std::to_string(out.size());
      out.push_back(e);
      ++taken[ep.env];
      // Misframed copies of the close-ups that satisfied the judge (near misses): the wrist and
      // elbow turned, the base shifted, by random amounts.
      std::uniform_real_distribution<double> joint(-0.35, 0.35), shift(-0.15, 0.15);
      for (int k = 0; achieved && k < a.misframed; ++k) {
        Entry m = e;
        m.source = "misframed";
        for (int j = 1; j < 6; ++j) m.arm[j] += joint(rng) * (j >= 3 ? 1.0 : 0.3);
        m.base.x_m += shift(rng);
        m.base.y_m += shift(rng);
        m.id = ep.env + "-" + std::to_string(out.size());
        out.push_back(m);
      }
    }
  }
  SaveSet(out, a.out);
  std::printf("%zu captures written to %s (unlabelled)\n", out.size(), a.out.c_str());
}

// --- sheet ----------------------------------------------------------------------------------

struct SheetArgs {
  std::string set;
  std::string out_dir;
  int per_sheet = 12;
  int columns = 4;
  int tile_width = 320;
  bool verdicts = false;
};

void Sheet(const SheetArgs& a) {
  const std::vector<Entry> entries = LoadSet(a.set);
  std::filesystem::create_directories(a.out_dir);
  Stage stage;
  const tasks::JudgeOptions options;
  int sheets = 0;
  for (size_t first = 0; first < entries.size(); first += a.per_sheet) {
    std::vector<perception::ViewImage> tiles;
    std::vector<std::string> captions;
    for (size_t i = first; i < std::min(entries.size(), first + a.per_sheet); ++i) {
      const Entry& e = entries[i];
      Stage::Shot s = stage.Take(e);
      perception::ViewImage v;
      v.width = s.frame.intrinsics.width;
      v.height = s.frame.intrinsics.height;
      v.rgb = s.frame.rgb;
      tiles.push_back(std::move(v));
      std::string caption = e.id + ": " + (e.attribute.empty() ? "" : e.attribute + " ") + e.part;
      if (a.verdicts) {
        const Verdict verdict = Judge(episode::ToCaptureTruth(s.capture), e, options);
        caption += verdict.fault == tasks::TargetFault::kNone && verdict.any_target
                       ? " [judge: accept]"
                       : " [judge: " + ReasonOf(verdict) + "]";
      }
      captions.push_back(caption);
    }
    const perception::ViewImage sheet =
        perception::ContactSheet(tiles, captions, a.columns, a.tile_width);
    char name[64];
    std::snprintf(name, sizeof(name), "sheet_%03d.png", sheets++);
    sim::WriteFileAtomically((std::filesystem::path(a.out_dir) / name).string(),
                             perception::EncodeView(sheet, ImageFormat::kPng));
  }
  std::printf("%d sheets of %zu captures written to %s\n", sheets, entries.size(),
              a.out_dir.c_str());
}

// --- check ----------------------------------------------------------------------------------

struct CheckArgs {
  std::string set;
  std::string dump;  // JSON lines: every candidate target's framing measures, for calibration
  double min_agreement = 0.95;
  bool verbose = false;
};

// One JSON line per candidate target of an entry: its label and framing measures.
std::string DumpTargets(const tasks::CaptureTruth& truth, const Entry& e) {
  std::set<int> plants;
  for (const auto& o : truth.objects) plants.insert(o.plant_id);
  std::string out;
  for (int plant : plants) {
    for (const tasks::CaptureTarget& t : tasks::CaptureTargets(truth, e.part, plant)) {
      const tasks::Framing f = tasks::FramingOf(t, truth.width, truth.height);
      nlohmann::ordered_json j = {
          {"id", e.id},
          {"label", e.label},
          {"part", e.part},
          {"attribute_ok", tasks::AttributeMatches(e.attribute, t.color, t.ripeness)},
          {"known", t.outline.known()},
          {"clipped", t.outline.clipped},
          {"in_frame", f.in_frame},
          {"unoccluded", f.unoccluded},
          {"extent", f.extent},
          {"area", f.area},
          {"visible", f.visible},
          {"rival_pixels", t.rival_pixels},
          {"dx", t.dx},
          {"dy", t.dy}};
      out += j.dump() + "\n";
    }
  }
  if (out.empty()) out = nlohmann::ordered_json({{"id", e.id}, {"label", e.label}}).dump() + "\n";
  return out;
}

int Check(const CheckArgs& a) {
  const std::vector<Entry> entries = LoadSet(a.set);
  Stage stage;
  const tasks::JudgeOptions options;
  int labelled = 0, agree = 0, bad_accepts = 0;
  std::map<std::string, std::array<int, 2>> by_source;  // source -> agree, labelled
  std::map<std::string, int> confusion;                 // "label/judge" -> count
  std::string dump;
  for (const Entry& e : entries) {
    if (e.label.empty()) continue;
    const Stage::Shot s = stage.Take(e);
    if (!a.dump.empty()) dump += DumpTargets(episode::ToCaptureTruth(s.capture), e);
    const Verdict v = Judge(episode::ToCaptureTruth(s.capture), e, options);
    const bool judge_accepts = v.any_target && v.fault == tasks::TargetFault::kNone;
    const bool person_accepts = e.label == "accept";
    ++labelled;
    ++by_source[e.source][1];
    ++confusion[std::string(person_accepts ? "accept" : "reject") + "/" +
                (judge_accepts ? "accept" : "reject")];
    if (judge_accepts == person_accepts) {
      ++agree;
      ++by_source[e.source][0];
    } else {
      const tasks::Framing f = tasks::FramingOf(v.target, s.capture.width, s.capture.height);
      std::printf(
          "disagree %s (%s %s): person %s%s, judge %s%s [in frame %.2f, unhidden %.2f, "
          "extent %.2f, area %.3f, centre %.0f,%.0f]\n",
          e.id.c_str(), e.attribute.c_str(), e.part.c_str(), e.label.c_str(),
          e.why.empty() ? "" : (" (" + e.why + ")").c_str(), judge_accepts ? "accept" : "reject",
          judge_accepts ? "" : (" (" + ReasonOf(v) + ")").c_str(), f.in_frame, f.unoccluded,
          f.extent, f.area, v.target.dx, v.target.dy);
      if (judge_accepts && (e.why == "cropped" || e.why == "hidden")) ++bad_accepts;
    }
  }
  if (!a.dump.empty()) sim::WriteFileAtomically(a.dump, dump);
  if (labelled == 0) throw InputError(a.set, "captures", "no labelled capture");
  const double agreement = static_cast<double>(agree) / labelled;
  std::printf("\n| source | labelled | agreement |\n|---|---|---|\n");
  for (const auto& [source, n] : by_source) {
    std::printf("| %s | %d | %.1f%% |\n", source.c_str(), n[1], 100.0 * n[0] / n[1]);
  }
  std::printf("| all | %d | %.1f%% |\n\n", labelled, 100 * agreement);
  for (const auto& [k, n] : confusion) std::printf("person/judge %s: %d\n", k.c_str(), n);
  std::printf("accepted although cut off or mostly hidden: %d\n", bad_accepts);
  if (agreement < a.min_agreement || bad_accepts > 0) {
    std::printf("FAIL: agreement %.1f%% (needs %.1f%%), %d bad accepts\n", 100 * agreement,
                100 * a.min_agreement, bad_accepts);
    return 1;
  }
  return 0;
}

}  // namespace

void RegisterJudgeCommands(CLI::App& app) {
  CLI::App* judge = app.add_subcommand(
      "judge", "The labelled captures that calibrate the judge's framing rule (docs/tasks.md)");
  judge->require_subcommand(1);

  auto sample = std::make_shared<SampleArgs>();
  CLI::App* s = judge->add_subcommand(
      "sample", "Draw an unlabelled set of captures from an expert run's database");
  s->add_option("--db", sample->db, "results database of an expert run")->required();
  s->add_option("--out", sample->out, "the set to write (JSON)")->required();
  s->add_option("--per-env", sample->per_env, "expert captures per env")
      ->check(CLI::PositiveNumber);
  s->add_option("--misframed", sample->misframed, "misframed copies of each expert capture")
      ->check(CLI::NonNegativeNumber);
  s->add_option("--seed", sample->seed, "seed of the misframing");
  s->callback([sample] { Sample(*sample); });

  auto sheet = std::make_shared<SheetArgs>();
  CLI::App* sh = judge->add_subcommand("sheet", "Render a set's captures as contact sheets (PNG)");
  sh->add_option("--set", sheet->set, "the set (JSON)")->required()->check(CLI::ExistingFile);
  sh->add_option("--out", sheet->out_dir, "folder for sheet_NNN.png")->required();
  sh->add_option("--per-sheet", sheet->per_sheet, "captures per sheet")->check(CLI::Range(1, 48));
  sh->add_option("--columns", sheet->columns, "tiles per row")->check(CLI::Range(1, 12));
  sh->add_option("--tile-width", sheet->tile_width, "width of a tile in pixels (a capture is 640)")
      ->check(CLI::Range(64, 1280));
  sh->add_flag("--verdicts", sheet->verdicts, "print the judge's verdict in each caption");
  sh->callback([sheet] { Sheet(*sheet); });

  auto check = std::make_shared<CheckArgs>();
  CLI::App* c = judge->add_subcommand(
      "check", "Regenerate every labelled capture, judge it and compare with its label");
  c->add_option("--set", check->set, "the set (JSON)")->required()->check(CLI::ExistingFile);
  c->add_option("--dump", check->dump, "write every candidate target's measures (JSON lines)");
  c->add_option("--min-agreement", check->min_agreement, "fail below this share (0..1)")
      ->check(CLI::Range(0.0, 1.0));
  c->callback([check] {
    const int rc = Check(*check);
    if (rc != 0) throw CLI::RuntimeError(rc);
  });
}

}  // namespace horti::cli
