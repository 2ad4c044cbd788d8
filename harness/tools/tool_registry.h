#pragma once

#include <array>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/vocabulary.h"
#include "harness/control/arm_controller.h"
#include "harness/perception/semantic_map.h"
#include "harness/perception/views.h"
#include "harness/sim/renderer.h"
#include "harness/sim/world.h"
#include "harness/tools/argument_validation.h"

namespace horti::tools {

// What a tool call returns to the agent: a status, text for the tool message, and optionally an
// image (which the agent loop sends in a user message after the tool message).
struct ToolResult {
  // kOk: the tool did what was asked; kFailed: it ran but could not (a blocked move, no previous
  // image), the text says why; kInvalidArguments: the call did not match the schema, `field`
  // names the argument; kUnknownTool; kInternalError: a fault of the harness, never the agent's
  // (recorded, not scored). A tool never returns kNoToolCall.
  using Status = StepStatus;
  Status status = Status::kOk;
  std::string text;
  std::string field;  // for kInvalidArguments
  std::optional<perception::ViewImage> image;
  bool ok() const { return status == Status::kOk; }
};

// The operator on the other end of ask_or_notify_human. The episode runner decides the reply.
class Supervisor {
 public:
  virtual ~Supervisor() = default;
  virtual std::string Reply(const std::string& message) = 0;
};

// Acknowledges every message and tells the agent to go on.
class ScriptedSupervisor : public Supervisor {
 public:
  std::string Reply(const std::string& message) override;
  const std::vector<std::string>& messages() const { return messages_; }

 private:
  std::vector<std::string> messages_;
};

// One object visible in a tip-camera capture, from the segmentation (ground truth for the judge).
struct VisibleObject {
  int object_id = -1;
  int plant_id = -1;
  std::string plant_type, part, color, ripeness;
  int cluster_id = -1;
  int pixels = 0;
  double centroid_dx_px = 0, centroid_dy_px = 0;  // mask centroid minus image centre
  double distance_m = 0;                          // median depth of its pixels
  // The object drawn alone from the same pose (sim::Renderer::Silhouettes): how much of it the
  // frame holds and how much is hidden. Empty for specks (under kSilhouetteMinPixels seen) and for
  // parts no inspection photographs.
  sim::Silhouette silhouette;
};

// A fruit cluster or lettuce head seen in a capture: all geoms that carry its cluster id, drawn
// alone from the same pose.
struct VisibleCluster {
  int cluster_id = -1;
  int plant_id = -1;
  sim::Silhouette silhouette;
};

// Objects seen with fewer pixels than this get no silhouette (a speck satisfies no inspection).
inline constexpr int kSilhouetteMinPixels = 200;

// A photograph taken with capture_tip_camera_image.
struct TipCapture {
  int call_index = 0;
  sim::BasePose base;
  std::array<double, 6> arm_joints{};
  int width = 0, height = 0;
  std::vector<VisibleObject> objects;    // by pixel count, largest first
  std::vector<VisibleCluster> clusters;  // by cluster id
};

// Image sizes and view options of the observation tools.
struct ToolOptions {
  int camera_width = 640, camera_height = 480;
  perception::GlobalMapOptions global_map;
  perception::RobotCentricOptions robot_centric;
  perception::PolarOptions polar;
  perception::TipGridOptions tip_grid;
};

// Everything a tool may read or change during an episode. The world, renderer, map and supervisor
// are owned by the caller and outlive the context.
struct ToolContext {
  sim::World& world;
  sim::Renderer& renderer;
  const perception::SemanticMap& map;
  Supervisor& supervisor;
  ToolOptions options;
  control::ArmController* arm = nullptr;  // required by the arm tools
  double traveled_m = 0;                  // base translation driven by the tools so far (for SPL)
  std::optional<perception::OccupancyGrid> planning_grid;  // computed on first use
  int call_index = 0;                                      // incremented by ToolRegistry::Execute
  // State carried between calls: the images that the pixel- and number-based tools refer to,
  // each the last one of its kind that a tool returned. The numbered actions and the tip frame
  // expire when the base moves (and the tip frame when set_joint_configuration moves the arm):
  // they describe moves and pixels from the old pose.
  std::optional<std::vector<perception::PolarAction>> last_polar_actions;  // execute_action_id
  std::optional<sim::Frame> last_front_frame;  // navigate_to_image_point
  std::optional<sim::Frame> last_tip_frame;    // center_tip_camera_on_target_point
  // The photographs the judge scores: one per capture_tip_camera_image call, never the views that
  // move_tip_camera and center_tip_camera_on_target_point return.
  std::vector<TipCapture> captures;
};

// A handler receives validated arguments (a JSON object's text) and returns a result. Handlers may
// throw: the registry turns any exception into a kInternalError result.
using ToolHandler = std::function<ToolResult(ToolContext&, const std::string& arguments_json)>;

class ToolRegistry {
 public:
  // Registers a handler for a tool of AllToolSchemas(). Programmer error if the name is unknown or
  // already registered.
  void Register(const std::string& name, ToolHandler handler);
  bool Has(const std::string& name) const { return handlers_.count(name) > 0; }
  std::vector<std::string> Names() const;

  // Validates the arguments against the tool's schema and runs the handler. Never throws: unknown
  // tools, invalid arguments and handler exceptions all come back as results. Deterministic.
  ToolResult Execute(ToolContext& context, const std::string& name,
                     const std::string& arguments_json) const;

 private:
  std::map<std::string, ToolHandler> handlers_;
};

// Registers the perception tools: get_occupancy_map_with_objects,
// get_robot_centric_map_with_objects, capture_front_camera_image,
// capture_front_camera_with_potential_actions, capture_tip_camera_image, and ask_or_notify_human.
// Each capture_tip_camera_image call appends a TipCapture to ToolContext::captures: the photographs
// the judge scores.
void RegisterObservationTools(ToolRegistry& registry);

// Registers the base tools: navigate_to_map_point (on the map's inflated grid), rotate_robot,
// rotate_robot_and_move_forward, execute_action_id (on the last potential-actions image) and
// navigate_to_image_point (on the last front image). Blocked or refused motions are kFailed
// results saying why; every one adds the distance it drove to ToolContext::traveled_m. As the
// authors' tools do, rotate_robot returns the new front camera image and execute_action_id the new
// front camera image with its numbered actions (which execute_action_id runs next); the others
// return text only.
void RegisterBaseTools(ToolRegistry& registry);

// Registers the arm tools: set_joint_configuration, move_tip_camera (steps of kTipStepM)
// and center_tip_camera_on_target_point (on the last tip image). They need ToolContext::arm. As the
// authors' tools do, move_tip_camera and center_tip_camera_on_target_point return the new tip
// camera image (with its pixel grid, the image the next centring points at), even when the motion
// stopped short; it is not a photograph for the judge. set_joint_configuration returns text only.
void RegisterArmTools(ToolRegistry& registry);

}  // namespace horti::tools
