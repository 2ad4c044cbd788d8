#include "harness/perception/detector.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "core/error.h"
#include "harness/perception/camera_geometry.h"
#include "scenes/scene.h"
#include "scenes/scene_spec.h"

namespace horti::perception {
namespace {

// A small greenhouse: one row of two tomato plants 1 m apart.
constexpr const char* kTinyScene = R"(name: tiny
seed: 3
robot_start:
  position: [-2, 0]
  yaw_deg: 0
walls:
  - {name: north, center: [0, 2.1], length_m: 6, thickness_m: 0.2, height_m: 2.8}
  - {name: south, center: [0, -2.1], length_m: 6, thickness_m: 0.2, height_m: 2.8}
  - {name: east, center: [3.1, 0], yaw_deg: 90, length_m: 4.4, thickness_m: 0.2, height_m: 2.8}
  - {name: west, center: [-3.1, 0], yaw_deg: 90, length_m: 4.4, thickness_m: 0.2, height_m: 2.8}
rows:
  - {name: row_1, crop: tomato, start: [0, 0], spacing_m: 1, count: 2}
)";

const sim::World& TinyWorld() {
  static const auto* world =
      new sim::World(scenes::BuildScene(scenes::ParseSceneSpec(kTinyScene, "tiny.yaml")));
  return *world;
}

// MuJoCo id of a geom of plant `plant_id`.
int PlantGeom(const sim::World& world, int plant_id) {
  for (const auto& g : world.scene().metadata.geoms) {
    if (g.plant_id == plant_id) return world.GeomId(g.name);
  }
  ADD_FAILURE() << "plant " << plant_id << " has no geom";
  return -1;
}

// The middle of a plant, where a perfect detector puts it.
Eigen::Vector3d TrueCentre(const scenes::PlantInfo& p) {
  return {p.position_W.x(), p.position_W.y(), 0.5 * (p.position_W.z() + p.height_m)};
}

// A 64x48 frame from a camera 2 m west of plant 0 looking east at its middle: a 21x21 pixel block
// of plant 0 at 1.8 m depth around the image centre; the rest is background (no return).
sim::Frame FrameOfPlant0(const sim::World& world) {
  const scenes::PlantInfo& plant = world.scene().metadata.plants.at(0);
  sim::Frame f;
  f.camera = "test";
  auto& k = f.intrinsics;
  k.width = 64;
  k.height = 48;
  k.fx = k.fy = 40;
  k.cx = 31.5;
  k.cy = 23.5;
  // Optical frame: z forward = world +x, x right = world -y, y down = world -z.
  Eigen::Matrix3d R;
  R.col(0) = Eigen::Vector3d(0, -1, 0);
  R.col(1) = Eigen::Vector3d(0, 0, -1);
  R.col(2) = Eigen::Vector3d(1, 0, 0);
  f.X_WC.linear() = R;
  f.X_WC.translation() = TrueCentre(plant) - Eigen::Vector3d(2, 0, 0);
  f.depth_m.assign(k.width * k.height, 0.0f);
  f.geom_ids.assign(k.width * k.height, -1);
  const int geom = PlantGeom(world, 0);
  for (int v = 14; v <= 34; ++v) {
    for (int u = 22; u <= 42; ++u) {
      f.depth_m[v * k.width + u] = 1.8f;
      f.geom_ids[v * k.width + u] = geom;
    }
  }
  return f;
}

// A detector whose only noise is what the test switches on.
DetectorConfig Quiet() {
  DetectorConfig c = DetectorConfig::Noiseless();
  c.min_pixels = 100;
  return c;
}

struct Moments {
  double mean = 0, stddev = 0;
};
Moments MomentsOf(const std::vector<double>& xs) {
  Moments m;
  for (double x : xs) m.mean += x;
  m.mean /= xs.size();
  for (double x : xs) m.stddev += (x - m.mean) * (x - m.mean);
  m.stddev = std::sqrt(m.stddev / (xs.size() - 1));
  return m;
}

TEST(DetectorTest, NoiselessDetectorReportsTheTrueCentreRadiusAndCrop) {
  const sim::World& world = TinyWorld();
  const sim::Frame frame = FrameOfPlant0(world);
  Rng rng(1);
  const std::vector<Detection> d = DetectPlants(world, frame, Quiet(), {}, rng);
  ASSERT_EQ(d.size(), 1u);
  const scenes::PlantInfo& plant = world.scene().metadata.plants[0];
  EXPECT_EQ(d[0].crop, "tomato");
  EXPECT_EQ(d[0].true_plant_id, 0);
  EXPECT_LT((d[0].position_W - TrueCentre(plant)).norm(), 1e-12);
  EXPECT_DOUBLE_EQ(d[0].radius_m, std::max(0.05, plant.footprint_radius_m));
}

TEST(DetectorTest, TooFewPixelsOrTooFarIsNotSeen) {
  const sim::World& world = TinyWorld();
  const sim::Frame frame = FrameOfPlant0(world);  // 441 pixels at 1.8 m
  Rng rng(1);
  DetectorConfig c = Quiet();
  c.min_pixels = 442;
  EXPECT_TRUE(DetectPlants(world, frame, c, {}, rng).empty());
  c.min_pixels = 441;
  EXPECT_EQ(DetectPlants(world, frame, c, {}, rng).size(), 1u);
  c.max_range_m = 1.7;
  EXPECT_TRUE(DetectPlants(world, frame, c, {}, rng).empty());
}

TEST(DetectorTest, NoiseStatisticsMatchTheSettings) {
  const sim::World& world = TinyWorld();
  const sim::Frame frame = FrameOfPlant0(world);
  const Eigen::Vector3d truth = TrueCentre(world.scene().metadata.plants[0]);
  const double true_radius = world.scene().metadata.plants[0].footprint_radius_m;
  DetectorConfig c = Quiet();
  c.position_noise_m = 0.08;
  c.radius_noise_m = 0.01;  // small beside the radius, so the 0.05 m floor never clips it
  c.miss_probability = 0.2;
  c.confusion["tomato"]["strawberry"] = 0.1;
  ASSERT_GT(true_radius, 0.05 + 5 * c.radius_noise_m);
  constexpr int kFrames = 4000;
  Rng rng(42);
  std::vector<std::vector<double>> axis(3);
  std::vector<double> radius;
  int seen = 0, strawberry = 0;
  for (int i = 0; i < kFrames; ++i) {
    for (const Detection& d : DetectPlants(world, frame, c, {}, rng)) {
      ASSERT_EQ(d.true_plant_id, 0);
      ++seen;
      strawberry += d.crop == "strawberry";
      for (int a = 0; a < 3; ++a) axis[a].push_back(d.position_W[a] - truth[a]);
      radius.push_back(d.radius_m - true_radius);
    }
  }
  // Misses and mislabels at their rates (4 standard errors).
  const double p_seen = 1 - c.miss_probability;
  EXPECT_NEAR(static_cast<double>(seen) / kFrames, p_seen,
              4 * std::sqrt(p_seen * (1 - p_seen) / kFrames));
  EXPECT_NEAR(static_cast<double>(strawberry) / seen, 0.1, 4 * std::sqrt(0.1 * 0.9 / seen));
  // Unbiased position with the set standard deviation on every axis.
  for (int a = 0; a < 3; ++a) {
    const Moments m = MomentsOf(axis[a]);
    EXPECT_NEAR(m.mean, 0, 4 * c.position_noise_m / std::sqrt(seen)) << "axis " << a;
    EXPECT_NEAR(m.stddev, c.position_noise_m, 0.06 * c.position_noise_m) << "axis " << a;
  }
  const Moments r = MomentsOf(radius);
  EXPECT_NEAR(r.mean, 0, 4 * c.radius_noise_m / std::sqrt(seen));
  EXPECT_NEAR(r.stddev, c.radius_noise_m, 0.06 * c.radius_noise_m);
}

TEST(DetectorTest, FalsePositivesFollowTheirRates) {
  const sim::World& world = TinyWorld();
  const sim::Frame frame = FrameOfPlant0(world);
  DetectorConfig c = Quiet();
  c.false_positives_per_frame = 0.5;
  c.site_detection_probability = 0.3;
  // One persistent site in view, in front of the plant's surface (not hidden by it).
  PhantomSite site;
  site.crop = "eggplant";
  site.radius_m = 0.2;
  site.position_W = frame.X_WC * Eigen::Vector3d(0, 0, 1.9);
  constexpr int kFrames = 4000;
  Rng rng(7);
  int spurious = 0, from_site = 0;
  for (int i = 0; i < kFrames; ++i) {
    for (const Detection& d : DetectPlants(world, frame, c, {site}, rng)) {
      if (d.true_plant_id >= 0) continue;
      if (d.crop == "eggplant" && (d.position_W - site.position_W).norm() < 1e-12) {
        ++from_site;
      } else {
        ++spurious;
        // Spurious detections lie on a surface the frame sees.
        const auto px = WorldToPixel(frame.intrinsics, frame.X_WC, d.position_W);
        ASSERT_TRUE(px.has_value());
        EXPECT_NEAR(px->z(), 1.8, 1e-4);
      }
    }
  }
  EXPECT_NEAR(static_cast<double>(from_site) / kFrames, 0.3, 4 * std::sqrt(0.3 * 0.7 / kFrames));
  // Poisson: the variance of the mean is mean / n.
  EXPECT_NEAR(static_cast<double>(spurious) / kFrames, 0.5, 4 * std::sqrt(0.5 / kFrames));

  // A site behind something nearer is never reported.
  PhantomSite hidden = site;
  hidden.position_W = frame.X_WC * Eigen::Vector3d(0, 0, 2.5);
  c.site_detection_probability = 1;
  c.false_positives_per_frame = 0;
  for (int i = 0; i < 20; ++i) {
    for (const Detection& d : DetectPlants(world, frame, c, {hidden}, rng)) {
      EXPECT_GE(d.true_plant_id, 0);
    }
  }
}

TEST(DetectorTest, SameSeedSameDetectionsOtherSeedOthers) {
  const sim::World& world = TinyWorld();
  const sim::Frame frame = FrameOfPlant0(world);
  const DetectorConfig c = DetectorConfig::Defaults();
  auto run = [&](uint64_t seed) {
    Rng rng(seed);
    const std::vector<PhantomSite> sites = SamplePhantomSites(world, c, rng);
    std::vector<Detection> all;
    for (int i = 0; i < 50; ++i) {
      for (const Detection& d : DetectPlants(world, frame, c, sites, rng)) all.push_back(d);
    }
    return std::make_pair(sites, all);
  };
  const auto [sites_a, a] = run(5);
  const auto [sites_b, b] = run(5);
  ASSERT_EQ(sites_a.size(), sites_b.size());
  for (size_t i = 0; i < sites_a.size(); ++i) {
    EXPECT_EQ(sites_a[i].kind, sites_b[i].kind);
    EXPECT_EQ(sites_a[i].crop, sites_b[i].crop);
    EXPECT_EQ(sites_a[i].position_W, sites_b[i].position_W);
  }
  ASSERT_EQ(a.size(), b.size());
  ASSERT_GT(a.size(), 20u);
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].crop, b[i].crop);
    EXPECT_EQ(a[i].position_W, b[i].position_W);
    EXPECT_EQ(a[i].radius_m, b[i].radius_m);
  }
  const auto [sites_c, other] = run(6);
  EXPECT_FALSE(other.size() == a.size() &&
               std::equal(a.begin(), a.end(), other.begin(), [](const auto& x, const auto& y) {
                 return x.position_W == y.position_W;
               }));
}

TEST(DetectorTest, PhantomSitesAreTheConfiguredNumberAndKinds) {
  const sim::World& world = TinyWorld();
  DetectorConfig c = DetectorConfig::Defaults();
  c.false_positive_sites = 30;
  Rng rng(3);
  const std::vector<PhantomSite> sites = SamplePhantomSites(world, c, rng);
  ASSERT_EQ(sites.size(), 30u);
  std::map<std::string, int> kinds;
  for (const PhantomSite& s : sites) {
    ++kinds[s.kind];
    EXPECT_GE(s.radius_m, 0.15);
    EXPECT_LT(s.radius_m, 0.3);
    // Foliage and wrong-row phantoms carry a crop other than the plant's (the only crop is
    // tomato here).
    if (s.kind != "structure") {
      EXPECT_NE(s.crop, "tomato") << s.kind;
    }
  }
  EXPECT_EQ(kinds.size(), 3u) << "foliage, structure and wrong_row";
  c.false_positive_sites = 0;
  EXPECT_TRUE(SamplePhantomSites(world, c, rng).empty());
}

TEST(DetectorTest, NoiselessAndDefaultsAreWhatTheySay) {
  const DetectorConfig n = DetectorConfig::Noiseless();
  EXPECT_EQ(n.miss_probability, 0);
  EXPECT_EQ(n.position_noise_m, 0);
  EXPECT_EQ(n.radius_noise_m, 0);
  EXPECT_EQ(n.false_positives_per_frame, 0);
  EXPECT_EQ(n.false_positive_sites, 0);
  EXPECT_TRUE(n.confusion.empty());
  EXPECT_NE(n.Canonical().find("confusion=none"), std::string::npos) << n.Canonical();
  const DetectorConfig d = DetectorConfig::Defaults();
  EXPECT_NE(d.Canonical().find("bell_pepper>eggplant:0.025"), std::string::npos) << d.Canonical();
  EXPECT_NE(d.Canonical(), n.Canonical());
  // The shipped settings file holds the defaults.
  const DetectorConfig shipped =
      LoadDetectorConfig(std::filesystem::path(HORTI_SOURCE_DIR) / "maps/detector.yaml");
  EXPECT_EQ(shipped.Canonical(), d.Canonical());
  // A file sets a subset over the defaults.
  const DetectorConfig partial = ParseDetectorConfig("miss_probability: 0.3\n", "d.yaml");
  DetectorConfig expected = DetectorConfig::Defaults();
  expected.miss_probability = 0.3;
  EXPECT_EQ(partial.Canonical(), expected.Canonical());
  EXPECT_EQ(ParseDetectorConfig("", "d.yaml").Canonical(), d.Canonical());
}

// Expects ParseDetectorConfig to reject `yaml` with a message holding every fragment.
void ExpectRejected(const std::string& yaml, const std::vector<std::string>& fragments) {
  try {
    ParseDetectorConfig(yaml, "detector.yaml");
    ADD_FAILURE() << "accepted: " << yaml;
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.rfind("detector.yaml", 0), 0u) << what;
    for (const std::string& f : fragments) {
      EXPECT_NE(what.find(f), std::string::npos) << "'" << f << "' not in: " << what;
    }
  }
}

TEST(DetectorTest, BadSettingsAreRejectedNamingKeyAndValue) {
  ExpectRejected("miss_probability: 1.5\n", {"miss_probability", "1.5"});
  ExpectRejected("surface_bias: -0.1\n", {"surface_bias", "-0.1"});
  ExpectRejected("position_noise_m: -0.2\n", {"position_noise_m", "-0.2"});
  ExpectRejected("max_range_m: far\n", {"max_range_m", "far"});
  ExpectRejected("min_observations: 0\n", {"min_observations", "0"});
  ExpectRejected("min_observations: 2.5\n", {"min_observations", "2.5"});
  ExpectRejected("false_positive_sites: -1\n", {"false_positive_sites", "-1"});
  ExpectRejected("miss_rate: 0.1\n", {"miss_rate", "unknown"});
  ExpectRejected("confusion:\n  cucumber: {tomato: 0.1}\n", {"confusion.cucumber", "cucumber"});
  ExpectRejected("confusion:\n  tomato: {kale: 0.1}\n", {"confusion.tomato.kale", "kale"});
  ExpectRejected("confusion:\n  tomato: {tomato: 0.1}\n", {"confusion.tomato.tomato", "itself"});
  ExpectRejected("confusion:\n  tomato: {strawberry: 0.7, lettuce: 0.6}\n",
                 {"confusion.tomato", "1.3"});
  ExpectRejected("confusion:\n  tomato: {strawberry: 2}\n", {"confusion.tomato.strawberry", "2"});
  ExpectRejected("- 1\n- 2\n", {});
  ExpectRejected("miss_probability: [0.1\n", {});
  try {
    LoadDetectorConfig("/nonexistent/detector.yaml");
    ADD_FAILURE() << "a missing file loaded";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/detector.yaml"), std::string::npos);
  }
}

}  // namespace
}  // namespace horti::perception
