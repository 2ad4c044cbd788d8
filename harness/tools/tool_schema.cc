#include "harness/tools/tool_schema.h"

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/text_format.h"

namespace horti::tools {
namespace {

using Type = ParamSpec::Type;

ParamSpec Reasoning(const std::string& example) {
  return {"reasoning", Type::kString,
          "Why you are calling this tool now, in one sentence (e.g. '" + example + "')."};
}

std::vector<ToolSchema> MakeSchemas() {
  const std::string kStep = FormatNumber(kTipStepM * 100) + " cm";
  std::vector<ToolSchema> s;
  s.push_back(
      {"get_occupancy_map_with_objects",
       "Returns a top-down image of the whole greenhouse: free, occupied and unknown floor, the "
       "known plants as numbered coloured discs with a legend, metric axes in metres (x to the "
       "east/right, y to the north/up) and the robot's position and heading. Use it to find "
       "plants and plan where to go.",
       {Reasoning("I need to find where the tomato plants are")},
       {"reasoning"}});
  s.push_back(
      {"navigate_to_map_point",
       "Drives the robot base to a point of the occupancy map, planning a collision-free path. "
       "Give a free floor point next to a plant, not the plant's centre: if the point is occupied "
       "the robot goes to the nearest free point and says where. The arm must be in "
       "home_position. Returns whether the goal was reached and the distance driven.",
       {{"x", Type::kNumber, "Goal x in metres, in the map's frame."},
        {"y", Type::kNumber, "Goal y in metres, in the map's frame."},
        {"object_name", Type::kString,
         "The map object you are heading for, as labelled in the legend (e.g. 'tomato plant 3'); "
         "use an empty string when going to a plain floor point."},
        Reasoning("plant 3 is a tomato plant and the free floor south of it is at (1.2, -1.8)")},
       {"x", "y", "object_name", "reasoning"}});
  s.push_back(
      {"navigate_to_image_point",
       "Drives the robot base to the floor point seen at a pixel of the last front-camera image. "
       "The arm must be in home_position. Returns whether it got there and the distance driven "
       "(no image).",
       {{"x",
         Type::kNumber,
         "Pixel column in the last front-camera image (0 = left edge).",
         {},
         0.0},
        {"y", Type::kNumber, "Pixel row in the last front-camera image (0 = top edge).", {}, 0.0},
        Reasoning("the gap between the rows starts at pixel (320, 400)")},
       {"x", "y", "reasoning"}});
  s.push_back(
      {"rotate_robot",
       "Turns the robot base in place by an angle between 20 and 180 degrees, to the left "
       "(counter-clockwise seen from above) or to the right. The arm must be in home_position. "
       "Returns whether the turn completed, and the front camera's image from the new heading "
       "(without numbered moves: capture_front_camera_with_potential_actions draws those).",
       {{"angle", Type::kNumber, "Degrees to turn, 20 to 180.", {}, 20.0, 180.0},
        {"direction", Type::kString, "Which way to turn.", {"left", "right"}},
        Reasoning("the plant is behind me on my left")},
       {"angle", "direction", "reasoning"}});
  s.push_back(
      {"rotate_robot_and_move_forward",
       "Turns the robot base in place, then drives straight forward. Use the robot-centric map to "
       "choose the angle and distance; a move that would hit something stops at the last safe "
       "position and says so. The arm must be in home_position. Returns whether the move "
       "completed and where the robot is now (no image).",
       {{"angle", Type::kNumber, "Degrees to turn first, 0 to 180.", {}, 0.0, 180.0},
        {"direction",
         Type::kString,
         "Which way to turn, seen from above.",
         {"clockwise", "counterclockwise"}},
        {"distance", Type::kNumber, "Metres to drive forward after turning, 0 to 5.", {}, 0.0, 5.0},
        Reasoning("the plant is 1 m ahead, 30 degrees to my left")},
       {"angle", "direction", "distance", "reasoning"}});
  s.push_back({"capture_front_camera_image",
               "Returns the current image of the camera fixed on the front of the robot base.",
               {Reasoning("I want to check what is in front of me")},
               {"reasoning"}});
  s.push_back(
      {"capture_front_camera_with_potential_actions",
       "Returns the front-camera image with numbered markers on the floor where the robot can "
       "move (turn, then drive straight), and the list of what each number does. Run one with "
       "execute_action_id.",
       {Reasoning("I need to get closer to the plant ahead")},
       {"reasoning"}});
  s.push_back({"execute_action_id",
               "Performs the move with this number from the last image with numbered moves. The "
               "arm must be in home_position. Returns whether the move completed, and the front "
               "camera's image from where the robot now stands with the moves possible from there "
               "(their numbers replace the old ones).",
               {{"action_id",
                 Type::kNumber,
                 "A number shown in the last potential-actions image.",
                 {},
                 1.0,
                 {},
                 true},
                Reasoning("marker 4 is right next to the eggplant")},
               {"action_id", "reasoning"}});
  s.push_back(
      {"get_robot_centric_map_with_objects",
       "Returns a 4 m x 4 m map around the robot, turned so that straight ahead is up: range rings "
       "every 0.5 m, bearings (0 ahead, positive to the left) and the nearby plants with their "
       "numbers. Use it for short moves with rotate_robot_and_move_forward.",
       {Reasoning("I need the bearing and distance of the nearest pepper plant")},
       {"reasoning"}});
  s.push_back(
      {"set_joint_configuration",
       "Moves the arm to a stored pose: home_position (folded, tip camera down; required for "
       "driving) or scanning_position (tip camera looking forward, ready for close-ups). Returns "
       "whether the arm got there (no image).",
       {{"configuration_mode",
         Type::kString,
         "The stored arm pose.",
         {"home_position", "scanning_position"}},
        Reasoning("I am next to the plant and need the tip camera")},
       {"configuration_mode", "reasoning"}});
  s.push_back(
      {"capture_tip_camera_image",
       "Takes a photograph with the camera on the arm's tip and returns it with a labelled pixel "
       "grid. These photographs are what the task's inspections are judged on: every call is "
       "kept as one.",
       {Reasoning("the ripe tomato is centred in view")},
       {"reasoning"}});
  s.push_back(
      {"move_tip_camera",
       "Moves the tip camera a fixed step of " + kStep +
           " in its own frame: up, down, left, "
           "right, forward (closer to what it sees) or backward. Returns false with the reason "
           "when "
           "the arm cannot (reach, collision); it then stays as close as it can. Returns the tip "
           "camera's new image with its pixel grid, for the next centring; it is a view, not a "
           "photograph for the task (capture_tip_camera_image takes those).",
       {{"direction",
         Type::kString,
         "Direction in the tip camera's view; each call moves " + kStep + ".",
         {"up", "down", "left", "right", "forward", "backward"}},
        Reasoning("the fruit is near the top edge of the tip image")},
       {"direction", "reasoning"}});
  s.push_back(
      {"center_tip_camera_on_target_point",
       "Moves the tip camera so that the point at this pixel of the last tip image comes to the "
       "image centre, keeping its distance. Reports how far from the centre the point ended up "
       "and returns the tip camera's new image with its pixel grid (a view, not a photograph for "
       "the task).",
       {{"x", Type::kNumber, "Pixel column in the last tip image (0 = left edge).", {}, 0.0},
        {"y", Type::kNumber, "Pixel row in the last tip image (0 = top edge).", {}, 0.0},
        Reasoning("the green tomato is at pixel (420, 180)")},
       {"x", "y", "reasoning"}});
  s.push_back(
      {"ask_or_notify_human",
       "Sends a message to the human operator: a question, a request for help, or the notice "
       "that the task is finished. Returns the operator's answer.",
       {Reasoning("all requested photos are taken"),
        {"message", Type::kString, "What to tell or ask the operator."}},
       {"reasoning", "message"}});
  return s;
}

}  // namespace

const std::vector<ToolSchema>& AllToolSchemas() {
  static const auto* schemas = new std::vector<ToolSchema>(MakeSchemas());
  return *schemas;
}

const ToolSchema* FindToolSchema(const std::string& name) {
  for (const ToolSchema& s : AllToolSchemas())
    if (s.name == name) return &s;
  return nullptr;
}

std::vector<std::string> ModeToolNames(Mode mode) {
  switch (mode) {
    case Mode::kPolar:
      return {"get_occupancy_map_with_objects",
              "navigate_to_map_point",
              "capture_front_camera_with_potential_actions",
              "execute_action_id",
              "rotate_robot",
              "set_joint_configuration",
              "capture_tip_camera_image",
              "move_tip_camera",
              "center_tip_camera_on_target_point",
              "ask_or_notify_human"};
    case Mode::kRobotCentric:
      return {"get_occupancy_map_with_objects",     "navigate_to_map_point",
              "get_robot_centric_map_with_objects", "rotate_robot_and_move_forward",
              "capture_front_camera_image",         "set_joint_configuration",
              "capture_tip_camera_image",           "move_tip_camera",
              "center_tip_camera_on_target_point",  "ask_or_notify_human"};
  }
  HORTI_UNREACHABLE("unknown Mode");
}

namespace {

nlohmann::ordered_json ToJson(const ToolSchema& s) {
  using nlohmann::ordered_json;
  ordered_json props = ordered_json::object();
  for (const ParamSpec& p : s.params) {
    ordered_json prop;
    prop["type"] = p.type == Type::kString    ? "string"
                   : p.type == Type::kInteger ? "integer"
                                              : "number";
    prop["description"] = p.description;
    if (!p.enum_values.empty()) prop["enum"] = p.enum_values;
    props[p.name] = prop;
  }
  ordered_json fn;
  fn["name"] = s.name;
  fn["description"] = s.description;
  fn["parameters"] = {{"type", "object"},
                      {"properties", props},
                      {"required", s.required},
                      {"additionalProperties", false}};
  return ordered_json{{"type", "function"}, {"function", fn}};
}

}  // namespace

std::string ToOpenAiToolJson(const ToolSchema& schema) { return ToJson(schema).dump(); }

std::string ModeToolsJson(Mode mode) {
  nlohmann::ordered_json out = nlohmann::ordered_json::array();
  for (const std::string& name : ModeToolNames(mode)) out.push_back(ToJson(*FindToolSchema(name)));
  return out.dump(2) + "\n";
}

}  // namespace horti::tools
