#include "harness/perception/detector.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

#include "core/error.h"
#include "core/file_io.h"
#include "core/text_format.h"
#include "core/yaml_reader.h"
#include "harness/perception/camera_geometry.h"
#include "scenes/scene_spec.h"

namespace horti::perception {
namespace {

bool KnownCrop(const std::string& crop) {
  for (const char* c : scenes::kCrops)
    if (crop == c) return true;
  return false;
}

// Poisson sample by inversion (small means only).
int Poisson(Rng& rng, double mean) {
  if (mean <= 0) return 0;
  const double limit = std::exp(-mean);
  int k = 0;
  double p = rng.Uniform();
  while (p > limit && k < 100) {
    ++k;
    p *= rng.Uniform();
  }
  return k;
}

}  // namespace

DetectorConfig DetectorConfig::Defaults() {
  DetectorConfig c;
  c.confusion = {
      {"bell_pepper", {{"eggplant", 0.025}, {"strawberry", 0.01}}},
      {"eggplant", {{"bell_pepper", 0.025}}},
      {"tomato", {{"strawberry", 0.015}}},
      {"strawberry", {{"tomato", 0.015}, {"bell_pepper", 0.01}}},
  };
  return c;
}

DetectorConfig DetectorConfig::Noiseless() {
  DetectorConfig c;
  c.miss_probability = 0;
  c.surface_bias = 0;
  c.position_noise_m = 0;
  c.radius_noise_m = 0;
  c.false_positives_per_frame = 0;
  c.false_positive_sites = 0;
  c.confusion.clear();
  return c;
}

std::string DetectorConfig::Canonical() const {
  std::ostringstream o;
  o << "min_pixels=" << FormatNumber(min_pixels) << " max_range_m=" << FormatNumber(max_range_m)
    << " miss_probability=" << FormatNumber(miss_probability)
    << " surface_bias=" << FormatNumber(surface_bias)
    << " position_noise_m=" << FormatNumber(position_noise_m)
    << " radius_noise_m=" << FormatNumber(radius_noise_m)
    << " false_positives_per_frame=" << FormatNumber(false_positives_per_frame)
    << " false_positive_sites=" << false_positive_sites
    << " site_detection_probability=" << FormatNumber(site_detection_probability)
    << " association_gate_m=" << FormatNumber(association_gate_m)
    << " process_noise_m=" << FormatNumber(process_noise_m)
    << " min_observations=" << min_observations << " confusion=";
  bool first = true;
  for (const auto& [from, row] : confusion) {
    for (const auto& [to, p] : row) {
      if (p == 0) continue;
      o << (first ? "" : ",") << from << ">" << to << ":" << FormatNumber(p);
      first = false;
    }
  }
  if (first) o << "none";
  return o.str();
}

DetectorConfig ParseDetectorConfig(const std::string& yaml_text, const std::string& source) {
  const YamlNode root = ParseYaml(yaml_text, source);
  DetectorConfig c = DetectorConfig::Defaults();
  if (root.IsNull()) return c;
  if (!root.IsMap()) root.Fail("must be a mapping of detector settings");
  const auto non_negative = [](const YamlNode& node) { return node.AtLeast(0.0); };
  const auto probability = [](const YamlNode& node) {
    const double v = node.As<double>();
    if (v < 0 || v > 1) node.Fail("must be a probability in [0, 1], got " + FormatNumber(v));
    return v;
  };
  // A whole number in [lowest, 1000], written as any number (2 or 2.0).
  const auto count = [&](const YamlNode& node, int lowest) {
    const double n = non_negative(node);
    if (n != std::floor(n) || n < lowest || n > 1000) {
      node.Fail("must be an integer >= " + std::to_string(lowest) + ", got " + FormatNumber(n));
    }
    return static_cast<int>(n);
  };
  const std::pair<const char*, double DetectorConfig::*> kNonNegative[] = {
      {"min_pixels", &DetectorConfig::min_pixels},
      {"max_range_m", &DetectorConfig::max_range_m},
      {"position_noise_m", &DetectorConfig::position_noise_m},
      {"radius_noise_m", &DetectorConfig::radius_noise_m},
      {"false_positives_per_frame", &DetectorConfig::false_positives_per_frame},
      {"association_gate_m", &DetectorConfig::association_gate_m},
      {"process_noise_m", &DetectorConfig::process_noise_m}};
  const std::pair<const char*, double DetectorConfig::*> kProbability[] = {
      {"miss_probability", &DetectorConfig::miss_probability},
      {"surface_bias", &DetectorConfig::surface_bias},
      {"site_detection_probability", &DetectorConfig::site_detection_probability}};
  std::vector<std::string> known = {"min_observations", "false_positive_sites", "confusion"};
  for (const auto& [key, field] : kNonNegative) known.push_back(key);
  for (const auto& [key, field] : kProbability) known.push_back(key);
  root.ForbidUnknownKeys(known);
  for (const auto& [key, field] : kNonNegative) {
    if (const auto v = root.Find(key)) c.*field = non_negative(*v);
  }
  for (const auto& [key, field] : kProbability) {
    if (const auto v = root.Find(key)) c.*field = probability(*v);
  }
  if (const auto v = root.Find("min_observations")) c.min_observations = count(*v, 1);
  if (const auto v = root.Find("false_positive_sites")) c.false_positive_sites = count(*v, 0);
  if (const auto confusion = root.Find("confusion")) {
    if (!confusion->IsMap())
      confusion->Fail("must map a true crop to {reported crop: probability}");
    c.confusion.clear();
    for (const auto& [from, row] : confusion->Entries()) {
      if (!KnownCrop(from)) row.Fail("unknown crop '" + from + "'");
      if (!row.IsMap()) row.Fail("must map a reported crop to a probability");
      double sum = 0;
      for (const auto& [to, cell] : row.Entries()) {
        if (!KnownCrop(to)) cell.Fail("unknown crop '" + to + "'");
        if (to == from) cell.Fail("a crop cannot be confused with itself");
        const double p = probability(cell);
        c.confusion[from][to] = p;
        sum += p;
      }
      if (sum > 1 + 1e-9) row.Fail("probabilities sum to " + FormatNumber(sum) + ", more than 1");
    }
  }
  return c;
}

DetectorConfig LoadDetectorConfig(const std::filesystem::path& path) {
  return ParseDetectorConfig(ReadFileOrThrow(path, "detector file"), path.string());
}

std::vector<PhantomSite> SamplePhantomSites(const sim::World& world, const DetectorConfig& config,
                                            Rng& rng) {
  const auto& meta = world.scene().metadata;
  std::vector<const scenes::GeomInfo*> leaves, structures;
  for (const auto& g : meta.geoms) {
    if (g.part == scenes::Part::kLeaf) leaves.push_back(&g);
    if ((g.part == scenes::Part::kTable || g.part == scenes::Part::kWall)) structures.push_back(&g);
  }
  std::vector<PhantomSite> sites;
  if (meta.plants.empty()) return sites;
  auto other_crop = [&](const std::string& crop) {
    std::vector<std::string> others;
    for (const auto& p : meta.plants)
      if (p.crop != crop && std::find(others.begin(), others.end(), p.crop) == others.end())
        others.push_back(p.crop);
    if (others.empty())
      return crop == "tomato" ? std::string("bell_pepper") : std::string("tomato");
    return others[rng.UniformInt(0, static_cast<int>(others.size()) - 1)];
  };
  for (int i = 0; i < config.false_positive_sites; ++i) {
    PhantomSite s;
    s.radius_m = rng.Uniform(0.15, 0.3);
    const int kind = rng.UniformInt(0, 2);
    if (kind == 0 && !leaves.empty()) {
      const scenes::GeomInfo* g = leaves[rng.UniformInt(0, static_cast<int>(leaves.size()) - 1)];
      s.kind = "foliage";
      s.position_W = g->position_W;
      s.crop = other_crop(g->plant_type);
    } else if (kind == 1 && !structures.empty()) {
      const scenes::GeomInfo* g =
          structures[rng.UniformInt(0, static_cast<int>(structures.size()) - 1)];
      s.kind = "structure";
      s.position_W = g->position_W;
      s.position_W.z() = std::min(s.position_W.z(), 0.8);
      s.crop = scenes::kCrops[rng.UniformInt(0, 4)];
    } else {
      const auto& p = meta.plants[rng.UniformInt(0, static_cast<int>(meta.plants.size()) - 1)];
      s.kind = "wrong_row";
      const double side = rng.Bernoulli(0.5) ? 1 : -1;
      s.position_W = p.position_W + Eigen::Vector3d(rng.Uniform(-0.2, 0.2), side * 0.3,
                                                    0.5 * (p.height_m - p.position_W.z()));
      s.crop = other_crop(p.crop);
    }
    sites.push_back(s);
  }
  return sites;
}

std::vector<Detection> DetectPlants(const sim::World& world, const sim::Frame& frame,
                                    const DetectorConfig& config,
                                    const std::vector<PhantomSite>& sites, Rng& rng) {
  HORTI_CHECK(!frame.depth_m.empty() && !frame.geom_ids.empty(),
              "the detector needs depth and segmentation");
  const auto& k = frame.intrinsics;
  const auto& meta = world.scene().metadata;
  // Back-projected points of each plant seen in the frame.
  std::vector<std::vector<Eigen::Vector3d>> points(meta.plants.size());
  std::vector<size_t> surface_pixels;  // pixels usable for false positives
  for (int v = 0; v < k.height; ++v) {
    for (int u = 0; u < k.width; ++u) {
      const size_t i = static_cast<size_t>(v) * k.width + u;
      const float d = frame.depth_m[i];
      if (!(d > 0) || frame.geom_ids[i] < 0 || d > config.max_range_m) continue;
      const scenes::GeomInfo& g = world.GeomSemantics(frame.geom_ids[i]);
      if (g.part == scenes::Part::kRobot) continue;
      surface_pixels.push_back(i);
      if (g.plant_id >= 0) points[g.plant_id].push_back(PixelToWorld(k, frame.X_WC, u, v, d));
    }
  }
  const Eigen::Vector3d camera = frame.X_WC.translation();
  std::vector<Detection> out;
  for (size_t p = 0; p < points.size(); ++p) {
    const auto& pts = points[p];
    if (pts.size() < config.min_pixels) continue;
    if (rng.Bernoulli(config.miss_probability)) continue;
    // Position: the centroid of the mask's points, pushed back along the line of sight by half the
    // plant's radius, since the visible surface lies in front of the plant's centre (for a sphere
    // the visible cap's centroid is half a radius in front). Radius: half the spread of the points
    // across the line of sight (5th..95th percentile).
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (const auto& q : pts) mean += q;
    mean /= static_cast<double>(pts.size());
    Eigen::Vector2d view = (mean - camera).head<2>();
    if (view.norm() < 1e-6) continue;
    view.normalize();
    const Eigen::Vector2d across(-view.y(), view.x());
    std::vector<double> lateral;
    lateral.reserve(pts.size());
    for (const auto& q : pts) lateral.push_back((q - camera).head<2>().dot(across));
    std::sort(lateral.begin(), lateral.end());
    const size_t lo = pts.size() * 5 / 100, hi = pts.size() * 95 / 100;
    const double radius = std::max(0.05, 0.5 * (lateral[hi] - lateral[lo]));
    const Eigen::Vector2d centre = mean.head<2>() + view * (0.5 * radius);
    Detection d;
    d.true_plant_id = static_cast<int>(p);
    const scenes::PlantInfo& plant = meta.plants[p];
    const Eigen::Vector3d truth(plant.position_W.x(), plant.position_W.y(),
                                0.5 * (plant.position_W.z() + plant.height_m));
    const Eigen::Vector3d measured(centre.x(), centre.y(), mean.z());
    d.position_W = truth + config.surface_bias * (measured - truth);
    d.radius_m =
        plant.footprint_radius_m + config.surface_bias * (radius - plant.footprint_radius_m);
    for (int axis = 0; axis < 3; ++axis)
      d.position_W[axis] += config.position_noise_m * rng.Normal();
    d.radius_m = std::max(0.05, d.radius_m + config.radius_noise_m * rng.Normal());
    d.crop = meta.plants[p].crop;
    auto row = config.confusion.find(d.crop);
    if (row != config.confusion.end()) {
      double u = rng.Uniform();
      for (const auto& [to, prob] : row->second) {
        if (u < prob) {
          d.crop = to;
          break;
        }
        u -= prob;
      }
    }
    out.push_back(d);
  }
  for (const PhantomSite& site : sites) {
    const auto px = WorldToPixel(k, frame.X_WC, site.position_W);
    if (!px || px->z() > config.max_range_m) continue;
    const int u = static_cast<int>(std::lround(px->x())),
              v = static_cast<int>(std::lround(px->y()));
    if (u < 0 || v < 0 || u >= k.width || v >= k.height) continue;
    const float depth = frame.depth_m[static_cast<size_t>(v) * k.width + u];
    if (!(depth > 0) || depth < px->z() - site.radius_m - 0.1) continue;  // hidden behind something
    if (!rng.Bernoulli(config.site_detection_probability)) continue;
    Detection d;
    d.crop = site.crop;
    d.position_W = site.position_W;
    for (int axis = 0; axis < 3; ++axis)
      d.position_W[axis] += config.position_noise_m * rng.Normal();
    d.radius_m = std::max(0.05, site.radius_m + config.radius_noise_m * rng.Normal());
    out.push_back(d);
  }
  const int spurious =
      std::min<int>(Poisson(rng, config.false_positives_per_frame), surface_pixels.size());
  for (int s = 0; s < spurious; ++s) {
    const size_t i = surface_pixels[rng.UniformInt(0, static_cast<int>(surface_pixels.size()) - 1)];
    const int u = static_cast<int>(i % k.width), v = static_cast<int>(i / k.width);
    Detection d;
    d.position_W = PixelToWorld(k, frame.X_WC, u, v, frame.depth_m[i]);
    d.radius_m = rng.Uniform(0.12, 0.3);
    d.crop = scenes::kCrops[rng.UniformInt(0, 4)];
    out.push_back(d);
  }
  return out;
}

}  // namespace horti::perception
