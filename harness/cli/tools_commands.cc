#include <cstdio>
#include <memory>

#include "core/error.h"
#include "core/vocabulary.h"
#include "harness/cli/commands.h"
#include "harness/cli/parse.h"
#include "harness/perception/map_builder.h"
#include "harness/sim/image_io.h"
#include "harness/tools/tool_registry.h"
#include "harness/tools/tool_schema.h"

namespace horti::cli {
namespace {

struct ToolArgs {
  SceneSource source;
  std::string pose;
  std::string arm = "home";
  std::string map_file;
  std::string name;
  std::string arguments = "{}";
  std::string out;
};

void RunTool(const ToolArgs& a) {
  CheckOutputPath("--out", a.out);
  if (!tools::FindToolSchema(a.name)) {
    std::string known;
    for (const auto& s : tools::AllToolSchemas()) known += (known.empty() ? "" : ", ") + s.name;
    throw InputError("NAME", "", "unknown tool '" + a.name + "' (tools: " + known + ")");
  }
  tools::ToolRegistry registry;
  tools::RegisterObservationTools(registry);
  tools::RegisterArmTools(registry);
  tools::RegisterBaseTools(registry);
  if (!registry.Has(a.name)) {
    std::string available;
    for (const auto& n : registry.Names()) available += (available.empty() ? "" : ", ") + n;
    throw InputError(
        "NAME", "",
        "tool '" + a.name + "' has no handler in this build yet (runnable: " + available + ")");
  }
  const scenes::Scene scene = scenes::BuildScene(LoadSceneSpec(a.source));
  const sim::BasePose pose = PoseOrStart(a.pose, scene);
  const perception::SemanticMap map = a.map_file.empty()
                                          ? perception::BuildGroundTruthMap(scene)
                                          : perception::LoadSemanticMap(a.map_file, scene);
  sim::World world(scene);
  world.SetBasePose(pose);
  world.SetArmConfiguration(scenes::FindArmConfiguration(a.arm, "--arm").name);
  sim::Renderer renderer(world);
  tools::ScriptedSupervisor supervisor;
  control::ArmController arm(world, control::ArmObstacles::Octree(map.octree));
  tools::ToolContext context{world, renderer, map, supervisor};
  context.arm = &arm;
  const tools::ToolResult r = registry.Execute(context, a.name, a.arguments);
  if (r.status == tools::ToolResult::Status::kInvalidArguments ||
      r.status == tools::ToolResult::Status::kUnknownTool) {
    throw InputError("ARGUMENTS", r.field, r.text);
  }
  if (r.status == tools::ToolResult::Status::kInternalError) throw InternalError(r.text);
  std::printf("status: %s\n%s\n", ToString(r.status), r.text.c_str());
  if (r.image && !a.out.empty()) {
    sim::WriteFileAtomically(a.out,
                             perception::EncodeView(*r.image, perception::ImageFormat::kPng));
    std::printf("image: %s (%dx%d)\n", a.out.c_str(), r.image->width, r.image->height);
  }
}

}  // namespace

void RegisterToolsCommands(CLI::App& app) {
  auto mode = std::make_shared<std::string>(ToString(Mode::kRobotCentric));
  CLI::App* tools = app.add_subcommand(
      "tools", "print the tool schemas of an agent mode (OpenAI function format)");
  tools
      ->add_option(
          "--mode", *mode,
          "polar (front camera with potential actions) | robot_centric (robot-centric map)")
      ->capture_default_str();
  tools->final_callback(
      [mode] { std::fputs(tools::ModeToolsJson(ParseMode(*mode, "--mode")).c_str(), stdout); });

  auto a = std::make_shared<ToolArgs>();
  CLI::App* tool = app.add_subcommand(
      "tool", "run one tool call in a scene and print its result (saves any image)");
  AddSceneSourceOptions(*tool, a->source, "complex_poly");
  tool->add_option("--pose", a->pose,
                   "robot base pose x,y,yaw_deg (default: the scene's robot_start)");
  tool->add_option("--arm", a->arm, "arm configuration: home | scanning")->capture_default_str();
  tool->add_option("--map", a->map_file, "semantic map JSON (default: the ground-truth map)");
  tool->add_option("--out", a->out, "PNG path for the tool's image, if it returns one");
  tool->add_option("NAME", a->name, "tool name, e.g. get_occupancy_map_with_objects")->required();
  tool->add_option("ARGUMENTS", a->arguments, "the call's arguments as a JSON object")
      ->capture_default_str();
  tool->final_callback([a] { RunTool(*a); });
}

}  // namespace horti::cli
