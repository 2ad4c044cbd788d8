#include "harness/tools/tool_registry.h"

#include <algorithm>
#include <cmath>
#include <exception>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/text_format.h"
#include "harness/control/motion.h"
#include "harness/control/planning_grid.h"
#include "harness/perception/camera_geometry.h"
#include "harness/tools/tool_schema.h"

namespace horti::tools {

std::string ScriptedSupervisor::Reply(const std::string& message) {
  messages_.push_back(message);
  return "Message received. Continue with the task; if it is complete, no further action is "
         "needed.";
}

void ToolRegistry::Register(const std::string& name, ToolHandler handler) {
  HORTI_CHECK(FindToolSchema(name) != nullptr, "no schema for tool " + name);
  HORTI_CHECK(!handlers_.count(name), "tool registered twice: " + name);
  handlers_.emplace(name, std::move(handler));
}

std::vector<std::string> ToolRegistry::Names() const {
  std::vector<std::string> names;
  for (const auto& [name, handler] : handlers_) names.push_back(name);
  return names;
}

ToolResult ToolRegistry::Execute(ToolContext& context, const std::string& name,
                                 const std::string& arguments_json) const {
  ++context.call_index;
  auto it = handlers_.find(name);
  if (it == handlers_.end()) {
    std::string known;
    for (const auto& [n, h] : handlers_) known += (known.empty() ? "" : ", ") + n;
    return {ToolResult::Status::kUnknownTool,
            "Unknown tool '" + name + "'. Available tools: " + known + ".",
            "",
            {}};
  }
  const Validation v = ValidateArguments(*FindToolSchema(name), arguments_json);
  if (!v.ok) {
    return {ToolResult::Status::kInvalidArguments,
            "Invalid arguments for " + name + ": " + v.field + ": " + v.message,
            v.field,
            {}};
  }
  try {
    return it->second(context, arguments_json.empty() ? "{}" : arguments_json);
  } catch (const std::exception& e) {
    return {ToolResult::Status::kInternalError,
            std::string("Internal error in ") + name + ": " + e.what(),
            "",
            {}};
  } catch (...) {
    return {ToolResult::Status::kInternalError, "Internal error in " + name, "", {}};
  }
}

namespace {

using Status = ToolResult::Status;

sim::Frame RenderCamera(ToolContext& c, const char* camera, bool segmentation) {
  return c.renderer.Render(
      c.world, {camera, c.options.camera_width, c.options.camera_height, true, true, segmentation});
}

perception::ViewImage PlainImage(const sim::Frame& f) {
  perception::ViewImage v;
  v.width = f.intrinsics.width;
  v.height = f.intrinsics.height;
  v.rgb = f.rgb;
  return v;
}

std::vector<VisibleObject> VisibleObjects(const sim::World& world, const sim::Frame& f) {
  struct Accumulator {
    int pixels = 0;
    double su = 0, sv = 0;
    std::vector<float> depths;
    int geom = -1;
  };
  std::map<int, Accumulator> by_object;
  const int w = f.intrinsics.width, h = f.intrinsics.height;
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const size_t i = static_cast<size_t>(v) * w + u;
      const int g = f.geom_ids[i];
      if (g < 0) continue;
      const scenes::GeomInfo& info = world.GeomSemantics(g);
      if (info.plant_id < 0) continue;
      Accumulator& a = by_object[info.object_id];
      ++a.pixels;
      a.su += u;
      a.sv += v;
      if (f.depth_m[i] > 0) a.depths.push_back(f.depth_m[i]);
      // The object's main geom (a fruit rather than its calyx) names its part.
      if (a.geom < 0 || info.part == scenes::Part::kFruit) a.geom = g;
    }
  }
  std::vector<VisibleObject> out;
  for (auto& [object, a] : by_object) {
    const scenes::GeomInfo& info = world.GeomSemantics(a.geom);
    VisibleObject o;
    o.object_id = object;
    o.plant_id = info.plant_id;
    o.plant_type = info.plant_type;
    o.part = scenes::PartName(info.part);
    o.color = info.color;
    o.ripeness = info.ripeness;
    o.cluster_id = info.cluster_id;
    o.pixels = a.pixels;
    o.centroid_dx_px = a.su / a.pixels - f.intrinsics.cx;
    o.centroid_dy_px = a.sv / a.pixels - f.intrinsics.cy;
    if (!a.depths.empty()) {
      std::nth_element(a.depths.begin(), a.depths.begin() + a.depths.size() / 2, a.depths.end());
      o.distance_m = a.depths[a.depths.size() / 2];
    }
    out.push_back(o);
  }
  std::stable_sort(out.begin(), out.end(), [](const VisibleObject& a, const VisibleObject& b) {
    return a.pixels != b.pixels ? a.pixels > b.pixels : a.object_id < b.object_id;
  });
  return out;
}

// Whether inspections photograph objects of this part (scenes::PartName; the others need no
// silhouette).
bool Photographed(const std::string& part) {
  for (scenes::Part p : {scenes::Part::kFruit, scenes::Part::kLeaf, scenes::Part::kStem,
                         scenes::Part::kLettuceHead}) {
    if (part == scenes::PartName(p)) return true;
  }
  return false;
}

// Draws every photographable object seen with at least kSilhouetteMinPixels, and every cluster one
// of them belongs to, alone from the camera's pose.
void AddSilhouettes(ToolContext& c, const sim::Frame& f, TipCapture& capture) {
  std::map<int, std::vector<int>> object_geoms, cluster_geoms;  // id -> geoms
  std::map<int, int> cluster_plant;
  for (const VisibleObject& o : capture.objects) {
    if (o.pixels < kSilhouetteMinPixels || !Photographed(o.part)) continue;
    object_geoms[o.object_id];
    if (o.cluster_id >= 0) {
      cluster_geoms[o.cluster_id];
      cluster_plant[o.cluster_id] = o.plant_id;
    }
  }
  if (object_geoms.empty()) return;
  for (int g = 0; g < c.world.geom_count(); ++g) {
    const scenes::GeomInfo& info = c.world.GeomSemantics(g);
    if (info.plant_id < 0) continue;
    if (auto it = object_geoms.find(info.object_id); it != object_geoms.end()) {
      it->second.push_back(g);
    }
    if (info.cluster_id < 0) continue;
    if (auto it = cluster_geoms.find(info.cluster_id); it != cluster_geoms.end()) {
      it->second.push_back(g);
    }
  }
  std::vector<std::vector<int>> groups;
  for (const auto& [id, geoms] : object_geoms) groups.push_back(geoms);
  for (const auto& [id, geoms] : cluster_geoms) groups.push_back(geoms);
  const std::vector<sim::Silhouette> drawn =
      c.renderer.Silhouettes(c.world, {f.camera, f.intrinsics.width, f.intrinsics.height}, groups);
  size_t i = 0;
  std::map<int, sim::Silhouette> by_object;
  for (const auto& [id, geoms] : object_geoms) by_object[id] = drawn[i++];
  for (VisibleObject& o : capture.objects) {
    if (auto it = by_object.find(o.object_id); it != by_object.end()) o.silhouette = it->second;
  }
  for (const auto& [id, geoms] : cluster_geoms) {
    capture.clusters.push_back({id, cluster_plant[id], drawn[i++]});
  }
}

ToolResult GlobalMap(ToolContext& c, const std::string&) {
  perception::ViewImage view =
      perception::RenderGlobalMap(c.map, c.world.base_pose(), c.options.global_map);
  return {Status::kOk, view.text, "", std::move(view)};
}

ToolResult RobotCentricMap(ToolContext& c, const std::string&) {
  perception::ViewImage view =
      perception::RenderRobotCentricMap(c.map, c.world.base_pose(), c.options.robot_centric);
  return {Status::kOk, view.text, "", std::move(view)};
}

// The front camera's image as capture_front_camera_image returns it. Its frame becomes the one
// navigate_to_image_point's pixels refer to.
perception::ViewImage FrontView(ToolContext& c) {
  sim::Frame f = RenderCamera(c, "front", false);
  perception::ViewImage view = PlainImage(f);
  const auto& k = f.intrinsics;
  view.text = "Front camera image (" + std::to_string(k.width) + " x " + std::to_string(k.height) +
              ", looking forward from 0.5 m above the floor, tilted down). Pixel (0, 0) is the "
              "top-left corner.";
  c.last_front_frame = std::move(f);
  return view;
}

// The front camera's image with numbered candidate moves from the robot's pose now. Its numbers
// become the ones execute_action_id runs.
perception::ViewImage FrontActionsView(ToolContext& c) {
  sim::Frame f = RenderCamera(c, "front", false);
  auto actions = perception::CandidatePolarActions(c.map, c.world.base_pose(), c.options.polar);
  perception::ViewImage view = perception::RenderPolarActions(f, actions);
  c.last_polar_actions = std::move(actions);
  c.last_front_frame = std::move(f);
  return view;
}

// The tip camera's image with its pixel grid. Its frame (with depth and segmentation) becomes the
// one center_tip_camera_on_target_point's pixels refer to. It records no photograph.
perception::ViewImage TipView(ToolContext& c) {
  sim::Frame f = RenderCamera(c, "tip", true);
  perception::ViewImage view = perception::RenderTipGrid(f, c.options.tip_grid);
  c.last_tip_frame = std::move(f);
  return view;
}

// A motion's result with the image of the camera it moved, as the authors' tools return it.
ToolResult WithImage(ToolResult r, perception::ViewImage view, const std::string& what) {
  r.text += "\n" + what + " " + view.text;
  r.image = std::move(view);
  return r;
}

ToolResult WithTipView(ToolContext& c, ToolResult r) {
  return WithImage(std::move(r), TipView(c),
                   "The tip camera's new view (a view only: the photos for the task are the "
                   "ones taken with capture_tip_camera_image).");
}

ToolResult FrontImage(ToolContext& c, const std::string&) {
  perception::ViewImage view = FrontView(c);
  return {Status::kOk, view.text, "", std::move(view)};
}

ToolResult FrontWithActions(ToolContext& c, const std::string&) {
  perception::ViewImage view = FrontActionsView(c);
  return {Status::kOk, view.text, "", std::move(view)};
}

ToolResult TipImage(ToolContext& c, const std::string&) {
  perception::ViewImage view = TipView(c);
  const sim::Frame& f = *c.last_tip_frame;
  TipCapture capture;
  capture.call_index = c.call_index;
  capture.base = c.world.base_pose();
  capture.arm_joints = c.world.arm_joints();
  capture.width = f.intrinsics.width;
  capture.height = f.intrinsics.height;
  capture.objects = VisibleObjects(c.world, f);
  AddSilhouettes(c, f, capture);
  c.captures.push_back(std::move(capture));
  const std::string text =
      "Photo " + std::to_string(c.captures.size()) + " taken with the tip camera. " + view.text;
  return {Status::kOk, text, "", std::move(view)};
}

ToolResult AskHuman(ToolContext& c, const std::string& arguments_json) {
  const auto args = nlohmann::json::parse(arguments_json);
  const std::string reply = c.supervisor.Reply(args.at("message").get<std::string>());
  return {Status::kOk, "The operator replied: " + reply, "", {}};
}

control::ArmController& Arm(ToolContext& c) {
  HORTI_CHECK(c.arm != nullptr, "arm tools need ToolContext::arm");
  return *c.arm;
}

ToolResult FromArm(const control::ArmResult& r) {
  return {r.ok() ? Status::kOk : Status::kFailed, r.message, "", {}};
}

ToolResult SetJointConfiguration(ToolContext& c, const std::string& arguments_json) {
  const std::string mode = nlohmann::json::parse(arguments_json).at("configuration_mode");
  const std::array<double, 6> before = c.world.arm_joints();
  ToolResult r = FromArm(Arm(c).GoToConfiguration(mode == "home_position" ? "home" : "scanning"));
  // The tip camera moved: pixels of the last tip image no longer name what they showed.
  if (c.world.arm_joints() != before) c.last_tip_frame.reset();
  return r;
}

ToolResult MoveTipCamera(ToolContext& c, const std::string& arguments_json) {
  const std::string direction = nlohmann::json::parse(arguments_json).at("direction");
  const auto dir = control::ParseTipDirection(direction);
  HORTI_CHECK(dir.has_value(), "schema admitted direction " + direction);
  return WithTipView(c, FromArm(Arm(c).MoveTip(*dir, kTipStepM)));
}

ToolResult CenterTipCamera(ToolContext& c, const std::string& arguments_json) {
  if (!c.last_tip_frame) {
    return {Status::kFailed,
            "false: there is no tip image of the camera's current pose to point at (set_joint_"
            "configuration and base motions return none); call capture_tip_camera_image first.",
            "",
            {}};
  }
  const auto args = nlohmann::json::parse(arguments_json);
  control::ArmResult r;
  try {
    r = Arm(c).CenterOn(*c.last_tip_frame, args.at("x").get<double>(), args.at("y").get<double>());
  } catch (const InputError& e) {
    // A pixel outside the image or without depth is the agent's mistake, reported to it; the arm
    // has not moved, so the image stays the one to point at.
    return {Status::kFailed, std::string("false: ") + e.what(), "", {}};
  }
  return WithTipView(c, FromArm(r));
}

// The map's inflated grid with the building's walls and tables kept a turning radius away.
const perception::OccupancyGrid& PlanningGridOf(ToolContext& c) {
  if (!c.planning_grid) c.planning_grid = control::PlanningGrid(c.map.inflated, c.world.scene());
  return *c.planning_grid;
}

ToolResult FromMotion(ToolContext& c, const control::MotionResult& r) {
  c.traveled_m += r.traveled_m;
  return {r.ok() ? Status::kOk : Status::kFailed, r.message, "", {}};
}

// Runs a base motion. When the base moved, the numbered actions (relative to the old pose) and the
// last tip image (taken from the old pose) expire.
ToolResult MoveBase(ToolContext& c, const std::function<control::MotionResult()>& motion) {
  const sim::BasePose before = c.world.base_pose();
  ToolResult r = FromMotion(c, motion());
  const sim::BasePose after = c.world.base_pose();
  if (after.x_m != before.x_m || after.y_m != before.y_m || after.yaw_deg != before.yaw_deg) {
    c.last_polar_actions.reset();
    c.last_tip_frame.reset();
  }
  return r;
}

// Turn then drive, as one motion: stops (and reports) at the first part that does not complete.
ToolResult TurnAndDrive(ToolContext& c, double angle_deg, double distance_m) {
  return MoveBase(c, [&] {
    control::MotionResult turn = control::RotateInPlace(c.world, angle_deg);
    if (!turn.ok() || distance_m == 0) return turn;
    control::MotionResult drive = control::DriveForward(c.world, distance_m);
    drive.rotated_deg += turn.rotated_deg;
    drive.message = turn.message + " " + drive.message;
    return drive;
  });
}

ToolResult NavigateToMapPoint(ToolContext& c, const std::string& arguments_json) {
  const auto args = nlohmann::json::parse(arguments_json);
  const Eigen::Vector2d goal(args.at("x").get<double>(), args.at("y").get<double>());
  return MoveBase(c, [&] { return control::Navigate(c.world, PlanningGridOf(c), goal); });
}

ToolResult RotateRobot(ToolContext& c, const std::string& arguments_json) {
  const auto args = nlohmann::json::parse(arguments_json);
  const double angle = args.at("angle").get<double>();
  ToolResult r = TurnAndDrive(c, args.at("direction") == "left" ? angle : -angle, 0);
  return WithImage(std::move(r), FrontView(c), "The front camera's new view.");
}

ToolResult RotateAndMove(ToolContext& c, const std::string& arguments_json) {
  const auto args = nlohmann::json::parse(arguments_json);
  const double angle = args.at("angle").get<double>();
  return TurnAndDrive(c, args.at("direction") == "counterclockwise" ? angle : -angle,
                      args.at("distance").get<double>());
}

ToolResult ExecuteActionId(ToolContext& c, const std::string& arguments_json) {
  if (!c.last_polar_actions) {
    return {Status::kFailed,
            "false: there are no numbered actions yet; call "
            "capture_front_camera_with_potential_actions first.",
            "",
            {}};
  }
  const int id =
      static_cast<int>(nlohmann::json::parse(arguments_json).at("action_id").get<double>());
  for (const perception::PolarAction& a : *c.last_polar_actions) {
    if (a.id != id) continue;
    const perception::PolarAction chosen = a;  // copied: the list is dropped next
    c.last_polar_actions.reset();              // the numbers belong to the image they were drawn on
    ToolResult r = TurnAndDrive(c, chosen.angle_deg, chosen.distance_m);
    return WithImage(std::move(r), FrontActionsView(c),
                     "The front camera's new view with the moves possible from here (their "
                     "numbers replace the old ones).");
  }
  return {Status::kFailed,
          "false: there is no action " + std::to_string(id) + " in the last image (ids 1 to " +
              std::to_string(c.last_polar_actions->size()) + ").",
          "",
          {}};
}

ToolResult NavigateToImagePoint(ToolContext& c, const std::string& arguments_json) {
  if (!c.last_front_frame) {
    return {Status::kFailed, "false: there is no front image yet; capture one first.", "", {}};
  }
  const auto args = nlohmann::json::parse(arguments_json);
  Eigen::Vector3d p;
  try {
    p = perception::FramePixelToWorld(*c.last_front_frame,
                                      static_cast<int>(std::lround(args.at("x").get<double>())),
                                      static_cast<int>(std::lround(args.at("y").get<double>())));
  } catch (const InputError& e) {
    return {Status::kFailed, std::string("false: ") + e.what(), "", {}};
  }
  c.last_front_frame.reset();
  return MoveBase(c, [&] { return control::Navigate(c.world, PlanningGridOf(c), p.head<2>()); });
}

}  // namespace

void RegisterBaseTools(ToolRegistry& registry) {
  registry.Register("navigate_to_map_point", NavigateToMapPoint);
  registry.Register("navigate_to_image_point", NavigateToImagePoint);
  registry.Register("rotate_robot", RotateRobot);
  registry.Register("rotate_robot_and_move_forward", RotateAndMove);
  registry.Register("execute_action_id", ExecuteActionId);
}

void RegisterArmTools(ToolRegistry& registry) {
  registry.Register("set_joint_configuration", SetJointConfiguration);
  registry.Register("move_tip_camera", MoveTipCamera);
  registry.Register("center_tip_camera_on_target_point", CenterTipCamera);
}

void RegisterObservationTools(ToolRegistry& registry) {
  registry.Register("get_occupancy_map_with_objects", GlobalMap);
  registry.Register("get_robot_centric_map_with_objects", RobotCentricMap);
  registry.Register("capture_front_camera_image", FrontImage);
  registry.Register("capture_front_camera_with_potential_actions", FrontWithActions);
  registry.Register("capture_tip_camera_image", TipImage);
  registry.Register("ask_or_notify_human", AskHuman);
}

}  // namespace horti::tools
