#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "harness/sim/world.h"

namespace horti::sim {

// Pinhole intrinsics in the OpenCV convention: pixel (u, v) has its centre at integer coordinates,
// u to the right, v down; u = fx * X / Z + cx for a point (X, Y, Z) in the optical frame.
struct CameraIntrinsics {
  int width = 0, height = 0;
  double fx = 0, fy = 0, cx = 0, cy = 0;
  double fovy_deg = 0;
  double znear_m = 0, zfar_m = 0;
};

// What to render. Segmentation costs a second pass: ask for it only when something needs it.
struct RenderRequest {
  std::string camera = "front";  // "front", "tip", "overview" or any camera in the model
  int width = 640, height = 480;
  bool rgb = true;
  bool depth = false;
  bool segmentation = false;
};

// One rendered frame. Images are row-major with the top row first.
struct Frame {
  std::string camera;
  CameraIntrinsics intrinsics;
  Eigen::Isometry3d X_WC = Eigen::Isometry3d::Identity();  // optical frame C in the world W
  std::vector<uint8_t> rgb;                                // width*height*3, empty unless requested
  std::vector<float> depth_m;     // metric depth along the optical axis; 0 = no return within range
  std::vector<int32_t> geom_ids;  // MuJoCo geom id per pixel, -1 = background
};

// Scene-level render flags. Shadows and reflections are off by default (they multiply the cost of a
// frame on a software renderer); the tessellation, multisampling and lights come from the scene's
// visual profile (scenes::VisualProfile), fixed when the model is compiled.
struct RenderSettings {
  bool shadows = false;
  bool reflections = false;
  // Depth beyond this reads 0 (no return), like a real RGB-D sensor's range limit. It also removes
  // the sky backdrop, which MuJoCo draws 0.75 * zfar (37.5 m) away.
  double max_depth_m = 20.0;
};

// Off-screen renderer on an OSMesa (software) GL context: no display or GPU needed. One context per
// Renderer, created once and reused for every frame. Not thread-safe; use one per thread. The
// renderer keeps a pointer to nothing: each Render() takes the world to draw.
class Renderer {
 public:
  // Creates the GL context and uploads the world's model. Throws InternalError when OSMesa or
  // MuJoCo cannot provide a context.
  explicit Renderer(const World& world, RenderSettings settings = {});
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  // Renders the world in its current state. Throws InputError for an unknown camera or a size
  // outside 16x16 .. the scene's off-screen buffer (1280x960 by default). `world` must be the one
  // the renderer was made for or share its model (a scratch copy of it, World::MakeScratch).
  Frame Render(const World& world, const RenderRequest& request);

  // The raw cost baseline: MuJoCo's mjv_updateScene + mjr_render + mjr_readPixels (RGB and raw
  // depth) with the same settings, with none of this class's conversions. For benchmarks.
  void RenderRawForBenchmark(const World& world, const RenderRequest& request);
  // The same, with MuJoCo's segmentation flags set (one pass, RGB read back).
  void RenderRawSegmentationForBenchmark(const World& world, const RenderRequest& request);

  CameraIntrinsics Intrinsics(const World& world, const std::string& camera, int width,
                              int height) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace horti::sim
