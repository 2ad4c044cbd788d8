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

// How a group of geoms would look with nothing in front of it (Renderer::Silhouettes). Areas are
// in pixels of the requested image; coordinates are image pixels, and may lie outside the image.
struct Silhouette {
  double full_px = 0;      // the whole silhouette, inside the image or not
  double in_frame_px = 0;  // the part of it inside the image
  // Bounding box of the whole silhouette (pixel centres), empty (x0 > x1) when nothing is drawn.
  double x0 = 1, y0 = 1, x1 = 0, y1 = 0;
  bool clipped = false;  // it reaches the canvas's edge: larger than the canvas measures
  bool empty() const { return full_px <= 0; }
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

  // The silhouette of each group of geoms drawn alone (nothing else in the scene, so nothing
  // occludes it) by the request's camera, measured on a canvas that widens the camera's field by
  // `widen` in each direction (same optical axis and aspect), so the part outside the image is
  // measured too. The canvas is rendered at widen times the request's size when the off-screen
  // buffer holds that (then one canvas pixel is one image pixel), else at the request's size.
  // Geom ids outside the model are ignored. Throws InputError for a bad request or widen < 1.
  std::vector<Silhouette> Silhouettes(const World& world, const RenderRequest& request,
                                      const std::vector<std::vector<int>>& geom_groups,
                                      double widen = 2.0);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace horti::sim
