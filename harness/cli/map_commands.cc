#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>

#include "core/error.h"
#include "core/file_io.h"
#include "core/vocabulary.h"
#include "harness/cli/commands.h"
#include "harness/perception/detector.h"
#include "harness/perception/map_builder.h"
#include "harness/perception/map_stats.h"
#include "harness/perception/semantic_map.h"
#include "harness/perception/views.h"
#include "harness/sim/image_io.h"

namespace horti::cli {
namespace {

struct MapBuildArgs {
  SceneSource source;
  std::string mode = ToString(MapKind::kGroundTruth);
  uint64_t seed = 1;
  std::string detector_file;
  std::string out;
  std::string preview;
};

void MapBuild(const MapBuildArgs& a) {
  const MapKind kind = ParseMapKind(a.mode, "--mode");
  if (a.out.empty()) throw InputError("--out", "", "give the map file to write");
  const std::filesystem::path out(a.out);
  const std::filesystem::path dir = out.has_parent_path() ? out.parent_path() : ".";
  if (!std::filesystem::is_directory(dir))
    throw InputError("--out", "", "directory of '" + a.out + "' does not exist");
  const scenes::Scene scene = scenes::BuildScene(LoadSceneSpec(a.source));
  perception::DetectorConfig detector = perception::DetectorConfig::Defaults();
  if (!a.detector_file.empty()) {
    if (kind != MapKind::kNoisy)
      throw InputError("--detector", "", "only noisy maps use a detector (add --mode noisy)");
    detector = perception::LoadDetectorConfig(a.detector_file);
  }
  const auto t0 = std::chrono::steady_clock::now();
  perception::SemanticMap map;
  if (kind == MapKind::kGroundTruth) {
    map = perception::BuildGroundTruthMap(scene);
  } else {
    const bool tty = isatty(fileno(stderr));
    int last_percent = -1;
    map = perception::BuildNoisyMap(scene, a.seed, detector, {}, [&](int done, int total) {
      const int percent = 100 * done / total;
      if (percent == last_percent || (!tty && percent % 25 != 0)) return;
      last_percent = percent;
      std::fprintf(stderr,
                   tty ? "\rmapping: %3d%% (%d/%d frames)" : "mapping: %d%% (%d/%d frames)\n",
                   percent, done, total);
      if (tty && done == total) std::fprintf(stderr, "\n");
    });
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  // Produce everything in memory, then write: a failure never leaves a half-written map.
  std::filesystem::path preview = a.preview.empty() ? out : std::filesystem::path(a.preview);
  if (a.preview.empty()) preview.replace_extension(".png");
  const perception::ViewImage image = perception::RenderGlobalMap(
      map,
      {scene.spec.robot_start.x_m, scene.spec.robot_start.y_m, scene.spec.robot_start.yaw_deg});
  const auto png = perception::EncodeView(image, perception::ImageFormat::kPng);
  perception::SaveSemanticMap(out, map);
  sim::WriteFileAtomically(preview, png);
  const perception::MapStats stats = perception::ComputeMapStats(map, scene);
  std::printf("wrote %s (%s map of %s, %zu objects, %.1f s), %s (octree, %zu bytes) and %s\n",
              a.out.c_str(), map.mode.c_str(), map.scene.c_str(), map.objects.size(), seconds,
              perception::OctreePathFor(out).string().c_str(), map.octree.binary().size(),
              preview.string().c_str());
  std::printf("%s", perception::FormatMapStats(stats).c_str());
}

void MapStats(const SceneSource& source, const std::string& file) {
  const scenes::Scene scene = scenes::BuildScene(LoadSceneSpec(source));
  const perception::SemanticMap map = perception::LoadSemanticMap(file, scene);
  std::printf("map              %s (%s, scene %s, seed %llu)\n", file.c_str(), map.mode.c_str(),
              map.scene.c_str(), static_cast<unsigned long long>(map.seed));
  std::printf("grid             %dx%d cells of %.2f m: %d free, %d occupied, %d unknown\n",
              map.grid.width, map.grid.height, map.grid.resolution_m,
              map.grid.Count(perception::Cell::kFree), map.grid.Count(perception::Cell::kOccupied),
              map.grid.Count(perception::Cell::kUnknown));
  std::printf("%s", perception::FormatMapStats(perception::ComputeMapStats(map, scene)).c_str());
}

}  // namespace

void RegisterMapCommands(CLI::App& app) {
  CLI::App* map =
      app.add_subcommand("map", "build semantic occupancy maps and compare them with ground truth");
  map->require_subcommand(1);

  auto b = std::make_shared<MapBuildArgs>();
  CLI::App* build = map->add_subcommand(
      "build", "build a ground-truth or noisy semantic map (JSON + PNG preview)");
  AddSceneSourceOptions(*build, b->source, "");
  build
      ->add_option("--mode", b->mode,
                   "gt (from the scene's geometry) | noisy (OctoMap + simulated detector)")
      ->capture_default_str();
  build->add_option("--seed", b->seed, "detector noise seed (noisy maps)")->capture_default_str();
  build->add_option("--detector", b->detector_file,
                    "detector settings YAML (default: maps/detector.yaml's values)");
  build->add_option("--out", b->out, "map file to write, e.g. map.json")->required();
  build->add_option("--preview", b->preview, "PNG preview path (default: the map path with .png)");
  build->final_callback([b] { MapBuild(*b); });

  auto s_source = std::make_shared<SceneSource>();
  auto s_file = std::make_shared<std::string>();
  CLI::App* stats = map->add_subcommand(
      "stats", "precision, recall, label accuracy, position RMSE, false positives");
  stats->add_option("file", *s_file, "map file")->required();
  AddSceneSourceOptions(*stats, *s_source, "");
  stats->final_callback([s_source, s_file] {
    SceneSource source = *s_source;
    if (source.env.empty() && source.scene_file.empty()) {
      // The map names its built-in scene.
      const std::filesystem::path path(*s_file);
      source.env =
          perception::SemanticMapFromJson(ReadFileOrThrow(path, "map file"), *s_file,
                                          path.has_parent_path() ? path.parent_path() : ".")
              .scene;
    }
    MapStats(source, *s_file);
  });
}

}  // namespace horti::cli
