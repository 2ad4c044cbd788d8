#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "harness/perception/semantic_map.h"
#include "harness/sim/renderer.h"
#include "harness/sim/world.h"

namespace horti::perception {

// An image for the agent, with a plain-text companion that lists what it shows (for models and
// people who cannot read the picture, and for logs). RGB, 8-bit, row-major, top row first.
struct ViewImage {
  int width = 0, height = 0;
  std::vector<uint8_t> rgb;
  std::string text;
};

enum class ImageFormat { kPng, kJpeg };
// Encodes a view in memory. `jpeg_quality` 1..100.
std::vector<uint8_t> EncodeView(const ViewImage& view, ImageFormat format, int jpeg_quality = 90);

// 1. The global semantic occupancy map, top-down, north up: metric axes with tick labels (m), grid
//    lines every `grid_step_m`, free / occupied / unknown shading, every object as a disc of its
//    radius in its label's colour with its id, a legend of labels, and the robot's position and
//    heading.
struct GlobalMapOptions {
  int pixels_per_m = 80;
  double grid_step_m = 0.5;
  int margin_px = 60;  // room for axes and tick labels
};
ViewImage RenderGlobalMap(const SemanticMap& map, const sim::BasePose& robot, const GlobalMapOptions& options = {});

// 2. The robot-centric map: a window of `window_m` x `window_m` around the robot, rotated so that the
//    robot's forward (+x) axis points up in the image and its left (+y) axis points left; range
//    rings every `ring_step_m`, angle ticks every `angle_step_deg` (0 = straight ahead, positive =
//    counter-clockwise, as in rotate_robot_and_move_forward), objects with ids and labels.
struct RobotCentricOptions {
  double window_m = 4.0;
  int size_px = 640;
  double ring_step_m = 0.5;
  double angle_step_deg = 30;
};
ViewImage RenderRobotCentricMap(const SemanticMap& map, const sim::BasePose& robot,
                                const RobotCentricOptions& options = {});

// 3. Polar actions: candidate moves "turn by angle_deg (positive = left / counter-clockwise), then
//    drive distance_m forward", kept when their end point is free on the inflated map and the straight
//    segment to it crosses only free cells. Ids start at 1 in a fixed order (angle, then distance).
struct PolarAction {
  int id = 0;
  double angle_deg = 0;
  double distance_m = 0;
  Eigen::Vector2d end_W = Eigen::Vector2d::Zero();
};
struct PolarOptions {
  double min_angle_deg = -60, max_angle_deg = 60, angle_step_deg = 20;
  double min_distance_m = 0.5, max_distance_m = 2.0, distance_step_m = 0.5;
};
std::vector<PolarAction> CandidatePolarActions(const SemanticMap& map, const sim::BasePose& robot,
                                               const PolarOptions& options = {});
// Draws each action's end point (on the floor, z = 0) projected through the front camera as a
// numbered marker; actions outside the image are left out of the picture and the text says so. The
// text lists id -> (angle, distance).
ViewImage RenderPolarActions(const sim::Frame& front, const std::vector<PolarAction>& actions);

// 4. The tip camera with a labelled pixel grid every `step_px` (pixel coordinates on the axes), so a
//    model can name a pixel for center_tip_camera_on_target_point.
struct TipGridOptions {
  int step_px = 80;
};
ViewImage RenderTipGrid(const sim::Frame& tip, const TipGridOptions& options = {});

}  // namespace horti::perception
