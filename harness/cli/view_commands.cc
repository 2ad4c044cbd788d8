#include <cctype>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include "core/error.h"
#include "core/vocabulary.h"
#include "harness/cli/commands.h"
#include "harness/cli/parse.h"
#include "harness/perception/map_builder.h"
#include "harness/perception/semantic_map.h"
#include "harness/perception/views.h"
#include "harness/sim/image_io.h"
#include "harness/sim/renderer.h"
#include "harness/sim/world.h"

namespace horti::cli {
namespace {

enum class ViewKind { kMap, kRobotMap, kPolar, kTip };

struct ViewArgs {
  SceneSource source;
  std::string pose;
  std::string map_file;
  std::string out;
  std::string text_out;
  std::string format;  // empty: from the extension of --out
  int width = 640;
  int height = 480;
};

ImageFormat ChooseFormat(const std::string& format, const std::string& out) {
  if (!format.empty()) return ParseImageFormat(format, "--format");
  std::string ext = std::filesystem::path(out).extension().string();
  for (char& ch : ext) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  return ext == ".jpg" || ext == ".jpeg" ? ImageFormat::kJpeg : ImageFormat::kPng;
}

// The map of --map, or the scene's ground-truth map without it.
perception::SemanticMap LoadMap(const ViewArgs& a, const scenes::Scene& scene) {
  if (a.map_file.empty()) return perception::BuildGroundTruthMap(scene);
  return perception::LoadSemanticMap(a.map_file, scene);
}

// The frame of `camera` at `pose`; the tip camera with the arm in its scanning configuration.
sim::Frame RenderCamera(const scenes::Scene& scene, const sim::BasePose& pose,
                        const std::string& camera, const ViewArgs& a) {
  sim::World world(scene);
  world.SetBasePose(pose);
  if (camera == "tip") world.SetArmConfiguration("scanning");
  sim::Renderer renderer(world);
  sim::RenderRequest request;
  request.camera = camera;
  request.width = a.width;
  request.height = a.height;
  request.rgb = true;
  request.depth = camera == "front";
  sim::Frame frame = renderer.Render(world, request);
  for (const std::string& w : world.TakeWarnings())
    std::fprintf(stderr, "warning: %s\n", w.c_str());
  return frame;
}

void RunView(ViewKind kind, const ViewArgs& a) {
  CheckOutputPath("--out", a.out);
  CheckOutputPath("--text", a.text_out);
  const ImageFormat format = ChooseFormat(a.format, a.out);
  const scenes::Scene scene = scenes::BuildScene(LoadSceneSpec(a.source));
  const sim::BasePose pose = PoseOrStart(a.pose, scene);
  perception::ViewImage view;
  switch (kind) {
    case ViewKind::kMap:
      view = perception::RenderGlobalMap(LoadMap(a, scene), pose);
      break;
    case ViewKind::kRobotMap:
      view = perception::RenderRobotCentricMap(LoadMap(a, scene), pose);
      break;
    case ViewKind::kPolar: {
      const perception::SemanticMap map = LoadMap(a, scene);
      view = perception::RenderPolarActions(RenderCamera(scene, pose, "front", a),
                                            perception::CandidatePolarActions(map, pose));
      break;
    }
    case ViewKind::kTip:
      view = perception::RenderTipGrid(RenderCamera(scene, pose, "tip", a));
      break;
  }
  // Encode before writing anything, so that a failure leaves no file behind.
  const std::vector<uint8_t> image = perception::EncodeView(view, format);
  sim::WriteFileAtomically(a.out, image);
  if (a.text_out.empty()) {
    std::fputs(view.text.c_str(), stdout);
    std::fprintf(stderr, "wrote %s (%dx%d)\n", a.out.c_str(), view.width, view.height);
    return;
  }
  sim::WriteFileAtomically(a.text_out, view.text);
  std::printf("wrote %s (%dx%d) and %s\n", a.out.c_str(), view.width, view.height,
              a.text_out.c_str());
}

void AddViewCommand(CLI::App& view, const std::string& name, const std::string& help,
                    ViewKind kind) {
  auto a = std::make_shared<ViewArgs>();
  CLI::App* cmd = view.add_subcommand(name, help);
  AddSceneSourceOptions(*cmd, a->source, "");
  cmd->add_option("--pose", a->pose,
                  "robot base pose x,y,yaw_deg (default: the scene's robot_start)");
  if (kind != ViewKind::kTip) {
    cmd->add_option("--map", a->map_file,
                    "semantic map JSON built for this scene by `horti-bench map build` (default: "
                    "the ground-truth map)");
  }
  cmd->add_option("--out", a->out, "image path")->required();
  cmd->add_option("--text", a->text_out,
                  "write the text companion here (default: print it to stdout)");
  cmd->add_option("--format", a->format, "png | jpeg (default: from the extension of --out)");
  if (kind == ViewKind::kPolar || kind == ViewKind::kTip) {
    cmd->add_option("--width", a->width, "camera image width in pixels")->capture_default_str();
    cmd->add_option("--height", a->height, "camera image height in pixels")->capture_default_str();
  }
  cmd->final_callback([a, kind] { RunView(kind, *a); });
}

}  // namespace

void RegisterViewCommands(CLI::App& app) {
  CLI::App* view = app.add_subcommand(
      "view", "the images a vision-language model sees, with their text companions");
  view->require_subcommand(1);
  AddViewCommand(*view, "map",
                 "global semantic map, top-down, north up, with the robot, objects and a legend",
                 ViewKind::kMap);
  AddViewCommand(*view, "robot-map",
                 "map around the robot, its forward up, with range rings and bearings",
                 ViewKind::kRobotMap);
  AddViewCommand(*view, "polar",
                 "front camera image with numbered candidate moves (turn, then drive forward)",
                 ViewKind::kPolar);
  AddViewCommand(*view, "tip", "tip camera image (arm scanning) with a labelled pixel grid",
                 ViewKind::kTip);
}

}  // namespace horti::cli
