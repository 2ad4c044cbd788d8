#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <set>

#include "core/error.h"
#include "core/text_format.h"
#include "harness/cli/commands.h"
#include "harness/cli/parse.h"
#include "harness/sim/image_io.h"
#include "harness/sim/renderer.h"
#include "harness/sim/world.h"
#include "scenes/builtin_scenes.h"
#include "scenes/scene_spec.h"

namespace horti::cli {
namespace {

using horti::FormatNumber;

struct RenderArgs {
  SceneSource source;
  std::string camera = "front";
  std::string pose;
  std::string arm = "home";
  std::string joints;
  std::string out;
  std::string depth_out;
  std::string seg_out;
  int width = 640;
  int height = 480;
  std::string profile = "fast";
};

std::array<double, 6> ParseJoints(const std::string& text, const scenes::RobotSpec& robot) {
  const std::vector<double> v =
      ParseNumbers("--joints", text, 6, "six joint angles in degrees q1,...,q6");
  std::array<double, 6> q{};
  for (int i = 0; i < 6; ++i) {
    q[i] = v[i] * M_PI / 180.0;
    if (q[i] < robot.lower[i] - 1e-9 || q[i] > robot.upper[i] + 1e-9) {
      throw InputError("--joints", scenes::kArmJointNames[i],
                       FormatNumber(v[i], 2) + " deg is outside the joint limits " +
                           FormatNumber(robot.lower[i] * 180 / M_PI, 1) + " .. " +
                           FormatNumber(robot.upper[i] * 180 / M_PI, 1) + " deg");
    }
  }
  return q;
}

void SceneList() {
  for (const std::string& name : scenes::BuiltinSceneNames()) {
    const scenes::SceneSpec spec = scenes::LoadBuiltinScene(name);
    std::printf("%-12s %s\n", name.c_str(), spec.description.c_str());
  }
}

void SceneInfo(const SceneSource& source) {
  const scenes::Scene scene = scenes::BuildScene(LoadSceneSpec(source));
  const scenes::SceneMetadata& m = scene.metadata;
  std::printf("scene       %s  (%s)\n", m.scene.c_str(), scene.spec.source.c_str());
  if (!scene.spec.description.empty())
    std::printf("            %s\n", scene.spec.description.c_str());
  std::printf("seed        %llu\n", static_cast<unsigned long long>(m.seed));
  std::printf("bounds      x %s .. %s m, y %s .. %s m (walls' outer faces)\n",
              FormatNumber(m.bounds.min_x, 2).c_str(), FormatNumber(m.bounds.max_x, 2).c_str(),
              FormatNumber(m.bounds.min_y, 2).c_str(), FormatNumber(m.bounds.max_y, 2).c_str());
  std::printf("interior    x %s .. %s m, y %s .. %s m\n", FormatNumber(m.interior.min_x, 2).c_str(),
              FormatNumber(m.interior.max_x, 2).c_str(), FormatNumber(m.interior.min_y, 2).c_str(),
              FormatNumber(m.interior.max_y, 2).c_str());
  std::map<std::string, int> per_type;
  for (const auto& p : m.plants) ++per_type[p.crop];
  std::printf("plants      %zu:", m.plants.size());
  for (const auto& [type, n] : per_type) std::printf(" %s %d", type.c_str(), n);
  std::printf("\nrows        %zu\n", m.rows.size());
  for (const auto& r : m.rows) {
    std::set<std::string> varieties;
    for (int id : r.plant_ids) varieties.insert(m.plants[id].variety);
    std::string vars;
    for (const auto& v : varieties) vars += (vars.empty() ? "" : ",") + v;
    std::printf("  %-20s %-12s %-14s %2zu plants  centre (%s, %s)\n", r.name.c_str(),
                r.crop.c_str(), vars.c_str(), r.plant_ids.size(),
                FormatNumber(r.center_W.x(), 2).c_str(), FormatNumber(r.center_W.y(), 2).c_str());
  }
  std::map<std::string, int> per_part;
  std::map<std::string, std::set<int>> fruit_colors;
  int plant_geoms = 0, robot_geoms = 0;
  for (const auto& g : m.geoms) {
    ++per_part[scenes::PartName(g.part)];
    if (g.plant_id >= 0) ++plant_geoms;
    if (g.part == scenes::Part::kRobot) ++robot_geoms;
    if (g.part == scenes::Part::kFruit)
      fruit_colors[g.plant_type + " " + g.color].insert(g.object_id);
  }
  std::printf("geoms       %zu (plants %d, structures %zu, robot %d)\n", m.geoms.size(),
              plant_geoms, m.geoms.size() - plant_geoms - robot_geoms, robot_geoms);
  std::printf("  by part  ");
  for (const auto& [part, n] : per_part) std::printf(" %s %d", part.c_str(), n);
  std::printf("\nfruits     ");
  for (const auto& [kind, ids] : fruit_colors) std::printf(" %s %zu;", kind.c_str(), ids.size());
  std::printf("\nobjects     %d\n", m.object_count);
  std::printf("robot start (%s, %s) yaw %s deg\n",
              FormatNumber(scene.spec.robot_start.x_m, 2).c_str(),
              FormatNumber(scene.spec.robot_start.y_m, 2).c_str(),
              FormatNumber(scene.spec.robot_start.yaw_deg, 1).c_str());
}

void SceneExport(const SceneSource& source, const std::string& out) {
  CheckOutputPath("--out", out);
  const scenes::Scene scene = scenes::BuildScene(LoadSceneSpec(source));
  std::filesystem::path json_path(out);
  json_path.replace_extension(".json");
  // Both files are produced in memory first, so a failure leaves neither half-written.
  const std::string json = scenes::MetadataJson(scene.metadata);
  sim::WriteFileAtomically(out, scene.mjcf);
  sim::WriteFileAtomically(json_path, json);
  std::printf("wrote %s (%zu geoms) and %s\n", out.c_str(), scene.metadata.geoms.size(),
              json_path.string().c_str());
}

void SceneRender(const RenderArgs& a) {
  CheckOutputPath("--out", a.out);
  CheckOutputPath("--depth", a.depth_out);
  CheckOutputPath("--seg", a.seg_out);
  const bool fast = a.profile == "fast";
  scenes::BuildOptions options;
  options.visual = fast ? scenes::VisualProfile::kFast : scenes::VisualProfile::kMujocoDefault;
  scenes::Scene scene = scenes::BuildScene(LoadSceneSpec(a.source), options);
  const std::string arm = scenes::FindArmConfiguration(a.arm, "--arm").name;
  const sim::BasePose pose = PoseOrStart(a.pose, scene);
  sim::World world(std::move(scene));
  world.SetBasePose(pose);
  world.SetArmConfiguration(arm);
  if (!a.joints.empty()) world.SetArmJoints(ParseJoints(a.joints, world.scene().robot));
  sim::RenderSettings settings;
  settings.shadows = settings.reflections = !fast;
  sim::Renderer renderer(world, settings);
  sim::RenderRequest req;
  req.camera = a.camera;
  req.width = a.width;
  req.height = a.height;
  req.rgb = true;
  req.depth = !a.depth_out.empty();
  req.segmentation = !a.seg_out.empty();
  const sim::Frame frame = renderer.Render(world, req);
  // Encode everything before writing anything.
  const auto rgb_png = sim::EncodePngRgb(frame.rgb, a.width, a.height);
  std::vector<uint8_t> depth_png, seg_png;
  if (req.depth) depth_png = sim::EncodePngDepthMm(frame.depth_m, a.width, a.height);
  if (req.segmentation)
    seg_png = sim::EncodePngSegmentation(world, frame.geom_ids, a.width, a.height);
  sim::WriteFileAtomically(a.out, rgb_png);
  if (req.depth) sim::WriteFileAtomically(a.depth_out, depth_png);
  if (req.segmentation) sim::WriteFileAtomically(a.seg_out, seg_png);
  for (const std::string& w : world.TakeWarnings())
    std::fprintf(stderr, "warning: %s\n", w.c_str());
  const auto& k = frame.intrinsics;
  const auto& t = frame.X_WC.translation();
  std::printf("wrote %s (%dx%d, camera %s at (%s, %s, %s) m, fx=fy=%s cx=%s cy=%s)\n",
              a.out.c_str(), a.width, a.height, a.camera.c_str(), FormatNumber(t.x(), 3).c_str(),
              FormatNumber(t.y(), 3).c_str(), FormatNumber(t.z(), 3).c_str(),
              FormatNumber(k.fx, 2).c_str(), FormatNumber(k.cx, 1).c_str(),
              FormatNumber(k.cy, 1).c_str());
}

}  // namespace

void AddSceneSourceOptions(CLI::App& cmd, SceneSource& source, const std::string& default_env) {
  auto* env =
      cmd.add_option("--env", source.env, "built-in greenhouse: complex_poly, mono, simple_poly");
  auto* file = cmd.add_option("--scene", source.scene_file,
                              "a scene YAML file of your own (see scenes/README.md)");
  env->excludes(file);
  file->excludes(env);
  source.default_env = default_env;
}

scenes::SceneSpec LoadSceneSpec(const SceneSource& source) {
  if (!source.scene_file.empty()) return scenes::LoadSceneSpec(source.scene_file);
  if (source.env.empty() && source.default_env.empty()) {
    throw InputError("--env/--scene", "",
                     "give a built-in environment (--env NAME) or a scene file (--scene FILE)");
  }
  return scenes::LoadBuiltinScene(source.env.empty() ? source.default_env : source.env);
}

void RegisterSceneCommands(CLI::App& app) {
  CLI::App* scene = app.add_subcommand("scene", "inspect, export and render greenhouse scenes");
  scene->require_subcommand(1);

  scene->add_subcommand("list", "list the built-in greenhouses")->callback(SceneList);

  auto info_source = std::make_shared<SceneSource>();
  CLI::App* info =
      scene->add_subcommand("info", "rows, plants per type, bounds and geom counts of a scene");
  AddSceneSourceOptions(*info, *info_source, "");
  info->final_callback([info_source] { SceneInfo(*info_source); });

  auto export_source = std::make_shared<SceneSource>();
  auto export_out = std::make_shared<std::string>();
  CLI::App* exp = scene->add_subcommand(
      "export", "write the scene's MJCF and its semantic metadata (JSON beside it)");
  AddSceneSourceOptions(*exp, *export_source, "");
  exp->add_option("--out", *export_out, "MJCF path, e.g. scene.xml; metadata goes to scene.json")
      ->required();
  exp->final_callback([export_source, export_out] { SceneExport(*export_source, *export_out); });

  auto r = std::make_shared<RenderArgs>();
  CLI::App* render = scene->add_subcommand(
      "render", "render a camera image (RGB, optional depth and segmentation)");
  AddSceneSourceOptions(*render, r->source, "");
  render->add_option("--camera", r->camera, "front | tip | overview")
      ->check(CLI::IsMember({"front", "tip", "overview"}))
      ->capture_default_str();
  render->add_option("--pose", r->pose,
                     "robot base pose x,y,yaw_deg (default: the scene's robot_start)");
  render->add_option("--arm", r->arm, "arm configuration: home | scanning")->capture_default_str();
  render->add_option("--joints", r->joints,
                     "arm joint angles q1,...,q6 in degrees (overrides --arm)");
  render->add_option("--out", r->out, "RGB PNG path")->required();
  render->add_option("--depth", r->depth_out,
                     "depth PNG path (16-bit, millimetres, 0 = no return)");
  render->add_option("--seg", r->seg_out, "segmentation PNG path (one colour per object)");
  render->add_option("--width", r->width, "image width in pixels")->capture_default_str();
  render->add_option("--height", r->height, "image height in pixels")->capture_default_str();
  render
      ->add_option("--profile", r->profile,
                   "visual profile: fast (what the benchmark uses) | mujoco-default (MuJoCo's own "
                   "settings, slow)")
      ->check(CLI::IsMember({"fast", "mujoco-default"}))
      ->capture_default_str();
  render->final_callback([r] { SceneRender(*r); });
}

}  // namespace horti::cli
