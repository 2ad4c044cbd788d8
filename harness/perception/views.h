#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "core/vocabulary.h"
#include "harness/perception/semantic_map.h"
#include "harness/sim/renderer.h"
#include "harness/sim/world.h"

namespace horti::perception {

// The pictures a vision-language model sees when it drives the robot. Every function here is a pure
// function of its arguments (no shared state: safe to call from several threads) and deterministic:
// the same input gives the same pixels and text, byte for byte.

// An image for the agent, with a plain-text companion that lists what it shows (for models and
// people who cannot read the picture, and for logs). RGB, 8-bit, row-major, top row first.
struct ViewImage {
  int width = 0, height = 0;
  std::vector<uint8_t> rgb;
  std::string text;
};

using ImageFormat = ::horti::ImageFormat;
// Encodes a view in memory. `jpeg_quality` 1..100. Throws InputError when the view's size does not
// match its pixels or the quality is out of range.
std::vector<uint8_t> EncodeView(const ViewImage& view, ImageFormat format, int jpeg_quality = 90);

// Tiles in a grid of `columns`, each scaled to `tile_width` (keeping its aspect) with its caption
// in a band above it: for looking at many images at once (the judge's labelled set). Tiles may
// differ in size; an empty list gives a blank 1 x 1 image. Throws InputError for a tile whose size
// does not match its pixels, columns < 1 or tile_width < 16.
ViewImage ContactSheet(const std::vector<ViewImage>& tiles,
                       const std::vector<std::string>& captions, int columns, int tile_width);

// The colour (R, G, B) the map views draw objects of `label` in: fixed for the plant labels of
// LabelOfCrop (tomato red, bell pepper orange, eggplant purple, strawberry pink, lettuce green), a
// stable palette colour chosen by the label's text for any other label.
std::array<uint8_t, 3> LabelColor(const std::string& label);

// 1. The global semantic occupancy map, top-down, north up: metric axes with tick labels (m), grid
//    lines every `grid_step_m`, free / occupied / unknown shading, every object as a disc of its
//    radius in its label's colour with its id, a legend of labels, and the robot's position and
//    heading.
//    The map covers the grid, every object and the robot, widened to whole grid steps; a title sits
//    in the top margin, the legend to the right of the map. The text lists the axes convention, the
//    robot's pose and every object (id, label, position, radius, confidence).
//    Throws InputError for invalid options, a map without a grid, or a picture larger than
//    10000 x 10000 pixels.
struct GlobalMapOptions {
  int pixels_per_m = 80;
  double grid_step_m = 0.5;
  int margin_px = 60;  // room for axes and tick labels

  // Throws InputError naming the field when pixels_per_m < 1, grid_step_m <= 0 or margin_px < 40.
  void Validate() const;
};
ViewImage RenderGlobalMap(const SemanticMap& map, const sim::BasePose& robot,
                          const GlobalMapOptions& options = {});
// The pixel (u, v) (centre convention as in sim::CameraIntrinsics) at which RenderGlobalMap(map,
// robot, options) draws the world point p_W (x, y in metres). For overlays and tests.
Eigen::Vector2d GlobalMapPixel(const SemanticMap& map, const sim::BasePose& robot,
                               const GlobalMapOptions& options, const Eigen::Vector2d& p_W);

// 2. The robot-centric map: a window of `window_m` x `window_m` around the robot, rotated so
//    that the robot's forward (+x) axis points up in the image and its left (+y) axis points left;
//    range rings every `ring_step_m`, angle ticks every `angle_step_deg` (0 = straight ahead,
//    positive = counter-clockwise, as in rotate_robot_and_move_forward), objects with ids and
//    labels. The map is the top size_px x size_px square of the image, with the robot's centre
//    at its centre ((size_px - 1) / 2 in both pixel coordinates) and size_px / window_m pixels per
//    metre; a two-line caption strip (48 pixels) below it states the convention. The text lists
//    the convention and every object whose centre lies in the window with its distance (m) and
//    bearing (deg, positive = left), nearest first. Throws InputError for invalid options or a map
//    without a grid.
struct RobotCentricOptions {
  double window_m = 4.0;
  int size_px = 640;
  double ring_step_m = 0.5;
  double angle_step_deg = 30;

  // Throws InputError naming the field when window_m <= 0, size_px outside 64..4096,
  // ring_step_m <= 0 or angle_step_deg outside (0, 180].
  void Validate() const;
};
ViewImage RenderRobotCentricMap(const SemanticMap& map, const sim::BasePose& robot,
                                const RobotCentricOptions& options = {});

// 3. Polar actions: candidate moves "turn by angle_deg (positive = left / counter-clockwise), then
//    drive distance_m forward", kept when their end point is free on the inflated map and the
//    straight segment to it crosses only free cells. Ids start at 1 in a fixed order (angle, then
//    distance). The end point is the robot's position + distance_m * (cos(yaw + angle), sin(yaw +
//    angle)); the segment is sampled every half cell of map.inflated, and a sample outside the grid
//    is not free.
struct PolarAction {
  int id = 0;
  double angle_deg = 0;
  double distance_m = 0;
  Eigen::Vector2d end_W = Eigen::Vector2d::Zero();
};
struct PolarOptions {
  double min_angle_deg = -60, max_angle_deg = 60, angle_step_deg = 20;
  double min_distance_m = 0.5, max_distance_m = 2.0, distance_step_m = 0.5;

  // Throws InputError naming the field when a step is <= 0, a maximum is below its minimum,
  // min_distance_m <= 0 or the grid would exceed 10000 candidates.
  void Validate() const;
};
// Throws InputError for invalid options or a map whose inflated grid is empty.
std::vector<PolarAction> CandidatePolarActions(const SemanticMap& map, const sim::BasePose& robot,
                                               const PolarOptions& options = {});
// Draws each action's end point (on the floor, z = 0) projected through the front camera as a
// numbered marker; actions outside the image, or (when the frame has depth) hidden behind a nearer
// surface, are left out of the picture and the text says so. The
// text lists id -> (angle, distance). A marker is centred on WorldToPixel(front.intrinsics,
// front.X_WC, (end_W, 0)); it is left out when that point is behind the camera or its nearest pixel
// lies outside the image. Nearer markers are drawn over farther ones. Throws InputError when
// `front` has no RGB image.
ViewImage RenderPolarActions(const sim::Frame& front, const std::vector<PolarAction>& actions);

// 4. The tip camera with a labelled pixel grid every `step_px` (pixel coordinates on the axes),
//    so a model can name a pixel for center_tip_camera_on_target_point. Each grid line is two
//    pixels wide: a light line at x (or y) = k * step_px and a dark one just after it, both blended
//    over the image, so that it shows on any background. Labels sit in a band along the top and
//    left edges; every other pixel is the camera's. Throws InputError when `tip` has no RGB image
//    or for invalid options.
struct TipGridOptions {
  int step_px = 80;

  // Throws InputError naming the field when step_px < 20.
  void Validate() const;
};
ViewImage RenderTipGrid(const sim::Frame& tip, const TipGridOptions& options = {});

}  // namespace horti::perception
