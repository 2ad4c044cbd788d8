#include "harness/perception/detector.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

#include "core/error.h"
#include "core/file_io.h"
#include "core/text_format.h"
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
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    throw InputError(source, "",
                     "malformed YAML at line " + std::to_string(e.mark.line + 1) + ": " + e.msg);
  }
  DetectorConfig c = DetectorConfig::Defaults();
  if (!root || root.IsNull()) return c;
  if (!root.IsMap()) throw InputError(source, "", "must be a mapping of detector settings");
  auto number = [&](const std::string& key, const YAML::Node& node) {
    try {
      const double v = node.as<double>();
      if (!std::isfinite(v)) throw YAML::BadConversion(node.Mark());
      return v;
    } catch (const YAML::BadConversion&) {
      throw InputError(source, key,
                       "must be a number, got '" + (node.IsScalar() ? node.Scalar() : "?") + "'");
    }
  };
  auto probability = [&](const std::string& key, const YAML::Node& node) {
    const double v = number(key, node);
    if (v < 0 || v > 1)
      throw InputError(source, key, "must be a probability in [0, 1], got " + FormatNumber(v));
    return v;
  };
  auto non_negative = [&](const std::string& key, const YAML::Node& node) {
    const double v = number(key, node);
    if (v < 0) throw InputError(source, key, "must be >= 0, got " + FormatNumber(v));
    return v;
  };
  for (const auto& kv : root) {
    const std::string key = kv.first.as<std::string>();
    const YAML::Node& v = kv.second;
    if (key == "min_pixels")
      c.min_pixels = non_negative(key, v);
    else if (key == "max_range_m")
      c.max_range_m = non_negative(key, v);
    else if (key == "miss_probability")
      c.miss_probability = probability(key, v);
    else if (key == "surface_bias")
      c.surface_bias = probability(key, v);
    else if (key == "position_noise_m")
      c.position_noise_m = non_negative(key, v);
    else if (key == "radius_noise_m")
      c.radius_noise_m = non_negative(key, v);
    else if (key == "false_positives_per_frame")
      c.false_positives_per_frame = non_negative(key, v);
    else if (key == "association_gate_m")
      c.association_gate_m = non_negative(key, v);
    else if (key == "process_noise_m")
      c.process_noise_m = non_negative(key, v);
    else if (key == "site_detection_probability")
      c.site_detection_probability = probability(key, v);
    else if (key == "min_observations" || key == "false_positive_sites") {
      const double n = non_negative(key, v);
      const int lowest = key == "min_observations" ? 1 : 0;
      if (n != std::floor(n) || n < lowest || n > 1000) {
        throw InputError(
            source, key,
            "must be an integer >= " + std::to_string(lowest) + ", got " + FormatNumber(n));
      }
      (key == "min_observations" ? c.min_observations : c.false_positive_sites) =
          static_cast<int>(n);
    } else if (key == "confusion") {
      if (!v.IsMap())
        throw InputError(source, key, "must map a true crop to {reported crop: probability}");
      c.confusion.clear();
      for (const auto& row : v) {
        const std::string from = row.first.as<std::string>();
        const std::string rkey = "confusion." + from;
        if (!KnownCrop(from)) throw InputError(source, rkey, "unknown crop '" + from + "'");
        if (!row.second.IsMap())
          throw InputError(source, rkey, "must map a reported crop to a probability");
        double sum = 0;
        for (const auto& cell : row.second) {
          const std::string to = cell.first.as<std::string>();
          const std::string ckey = rkey + "." + to;
          if (!KnownCrop(to)) throw InputError(source, ckey, "unknown crop '" + to + "'");
          if (to == from) throw InputError(source, ckey, "a crop cannot be confused with itself");
          const double p = probability(ckey, cell.second);
          c.confusion[from][to] = p;
          sum += p;
        }
        if (sum > 1 + 1e-9)
          throw InputError(source, rkey,
                           "probabilities sum to " + FormatNumber(sum) + ", more than 1");
      }
    } else {
      throw InputError(source, key, "unknown key");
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
