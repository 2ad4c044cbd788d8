#include "scenes/plant_generator.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "core/rng.h"
#include "scenes/scene_spec.h"

namespace horti::scenes {
namespace {

using Eigen::Vector3d;
using Rgba = std::array<double, 4>;

constexpr double kGolden = 137.5 * M_PI / 180.0;

// Palette. Values were tuned by rendering each species from the tip camera at 0.3 m and the front
// camera at 2 m under the default lighting.
constexpr Rgba kTomatoRed = {0.78, 0.09, 0.06, 1};
constexpr Rgba kTomatoYellow = {0.93, 0.66, 0.12, 1};
constexpr Rgba kTomatoGreen = {0.42, 0.66, 0.20, 1};
constexpr Rgba kPepperRed = {0.72, 0.04, 0.05, 1};
constexpr Rgba kPepperOrange = {0.95, 0.42, 0.04, 1};
constexpr Rgba kPepperYellow = {0.95, 0.82, 0.08, 1};
constexpr Rgba kPepperGreen = {0.14, 0.46, 0.10, 1};
constexpr Rgba kEggplantPurple = {0.22, 0.06, 0.24, 1};
constexpr Rgba kStrawberryRed = {0.86, 0.07, 0.10, 1};
constexpr Rgba kStrawberryWhite = {0.93, 0.91, 0.76, 1};
constexpr Rgba kFlowerYellow = {0.98, 0.86, 0.15, 1};
constexpr Rgba kFlowerWhite = {0.97, 0.97, 0.93, 1};
constexpr Rgba kFlowerViolet = {0.60, 0.45, 0.80, 1};
constexpr Rgba kCalyx = {0.20, 0.40, 0.12, 1};

Rgba Jitter(Rng& rng, Rgba c, double amount) {
  const double k = 1.0 + rng.Uniform(-amount, amount);
  for (int i = 0; i < 3; ++i) c[i] = std::clamp(c[i] * k, 0.0, 1.0);
  return c;
}

// Accumulates geoms and assigns object ids within the plant.
class PlantBuilder {
 public:
  explicit PlantBuilder(Rng& rng) : rng_(rng) {}

  int NewObject() { return next_object_++; }
  int NewCluster() { return next_cluster_++; }

  // Adds a geom with its semantics; `semantics.object` < 0 makes it an object of its own.
  void Add(GeomSpec g, Semantics semantics, const Rgba& rgba, const char* material) {
    if (semantics.object < 0) semantics.object = NewObject();
    g.semantics = std::move(semantics);
    g.rgba = rgba;
    g.material = material;
    geoms_.push_back(std::move(g));
  }
  void Add(GeomSpec g, Part part, const Rgba& rgba, const char* material) {
    Add(std::move(g), Semantics{part}, rgba, material);
  }

  // One straight segment of a stem. Thin stems (petioles, peduncles, rachises, branches) are
  // rods; main stems keep round capsules. The segments of one stem pass the same `object` (from
  // NewObject()), so that the stem is one object, as a person counts stems; -1 makes the segment
  // a stem of its own.
  void Stem(const Vector3d& a, const Vector3d& b, double radius, const Rgba& rgba,
            int object = -1) {
    Add(SegmentGeom(radius < 0.0095 ? Shape::kRod : Shape::kCapsule, a, b, radius),
        Semantics{Part::kStem, "", "", object}, rgba, "stem");
  }

  // A flat leaf blade centred at `center`, its length along `along`, facing roughly `normal`.
  void Leaf(const Vector3d& center, const Vector3d& along, const Vector3d& normal,
            double half_length, double half_width, const Rgba& rgba) {
    GeomSpec g;
    g.shape = Shape::kLeaf;
    g.size = {half_length, half_width, std::max(0.002, half_width * 0.06)};
    g.pos = center;
    g.quat = FrameAlong(along, normal);
    Add(g, Part::kLeaf, rgba, "leaf");
  }

  Rng& rng() { return rng_; }
  std::vector<GeomSpec> Take() { return std::move(geoms_); }

 private:
  Rng& rng_;
  std::vector<GeomSpec> geoms_;
  int next_object_ = 0;
  int next_cluster_ = 0;
};

Vector3d Horizontal(double azimuth) { return {std::cos(azimuth), std::sin(azimuth), 0}; }

// A main stem from the origin to `height` with gentle random lean, as a polyline of `segments`.
std::vector<Vector3d> StemPolyline(Rng& rng, double height, int segments, double wobble) {
  std::vector<Vector3d> pts{{0, 0, 0}};
  for (int i = 1; i <= segments; ++i) {
    const double z = height * i / segments;
    pts.push_back({rng.Uniform(-wobble, wobble), rng.Uniform(-wobble, wobble), z});
  }
  return pts;
}

// Point on a polyline at height z (linear interpolation between the nodes around it).
Vector3d AtHeight(const std::vector<Vector3d>& pts, double z) {
  for (size_t i = 1; i < pts.size(); ++i) {
    if (z <= pts[i].z()) {
      const double t = (z - pts[i - 1].z()) / (pts[i].z() - pts[i - 1].z());
      return pts[i - 1] + t * (pts[i] - pts[i - 1]);
    }
  }
  return pts.back();
}

void Fruit(PlantBuilder& b, Shape shape, const Vector3d& pos, const Vector3d& size,
           const Eigen::Quaterniond& quat, const Rgba& rgba, const char* color,
           const char* ripeness, int cluster, const char* material = "fruit") {
  GeomSpec g;
  g.shape = shape;
  g.size = size;
  g.pos = pos;
  g.quat = quat;
  b.Add(g, {Part::kFruit, color, ripeness, -1, cluster}, rgba, material);
}

// --- tomato
// ---------------------------------------------------------------------------------------

struct TomatoStage {
  const Rgba* rgba;
  const char* color;
  const char* ripeness;
};

TomatoStage TomatoStageFor(double maturity) {
  if (maturity > 0.62) return {&kTomatoRed, "red", "ripe"};
  if (maturity > 0.40) return {&kTomatoYellow, "yellow", "turning"};
  return {&kTomatoGreen, "green", "unripe"};
}

void Tomato(PlantBuilder& b, const std::string& variety) {
  Rng& rng = b.rng();
  const double height = rng.Uniform(1.45, 1.9);
  const auto stem = StemPolyline(rng, height, 3, 0.03);
  const Rgba stem_rgba = Jitter(rng, {0.30, 0.48, 0.16, 1}, 0.08);
  const int main_stem = b.NewObject();
  for (size_t i = 1; i < stem.size(); ++i) {
    b.Stem(stem[i - 1], stem[i], 0.013 - 0.0015 * i, stem_rgba, main_stem);
  }
  const Rgba leaf_rgba = Jitter(rng, {0.20, 0.47, 0.14, 1}, 0.12);
  const double azimuth0 = rng.Uniform(0, 2 * M_PI);

  // Compound leaves spiralling up the stem: a drooping rachis with two pairs of leaflets and a
  // terminal one, as on a real tomato leaf.
  const int leaves = rng.UniformInt(7, 8);
  for (int k = 0; k < leaves; ++k) {
    const double z = 0.22 + (height - 0.30) * (k + rng.Uniform(0.0, 0.4)) / leaves;
    const double az = azimuth0 + k * kGolden + rng.Uniform(-0.2, 0.2);
    const Vector3d base = AtHeight(stem, z);
    const double len = rng.Uniform(0.30, 0.40);
    const Vector3d dir = (Horizontal(az) + Vector3d(0, 0, rng.Uniform(-0.30, 0.10))).normalized();
    const Vector3d tip = base + len * dir + Vector3d(0, 0, -0.05);
    b.Stem(base, tip, 0.0035, stem_rgba);
    const Vector3d side = Vector3d::UnitZ().cross(dir).normalized();
    const double s = rng.Uniform(0.9, 1.15);
    for (double t : {0.45, 0.75}) {
      const Vector3d at = base + t * (tip - base);
      for (double sign : {1.0, -1.0}) {
        const Vector3d blade = (dir + 0.9 * sign * side + Vector3d(0, 0, -0.35)).normalized();
        const Vector3d normal(rng.Uniform(-0.7, 0.7), rng.Uniform(-0.7, 0.7), 1);
        b.Leaf(at + 0.05 * s * sign * side, blade, normal, 0.065 * s, 0.035 * s, leaf_rgba);
      }
    }
    b.Leaf(tip + 0.055 * s * dir, (dir + Vector3d(0, 0, -0.4)).normalized(),
           {rng.Uniform(-0.7, 0.7), rng.Uniform(-0.7, 0.7), 1}, 0.07 * s, 0.038 * s, leaf_rgba);
  }

  // Trusses: lower trusses ripen first. `offset` shifts the whole plant's ripeness.
  const double offset = variety == "ripe"     ? 0.6
                        : variety == "unripe" ? -1.0
                                              : rng.Uniform(-0.35, 0.35);
  const int trusses = rng.UniformInt(3, 4);
  for (int t = 0; t < trusses; ++t) {
    const int cluster = b.NewCluster();
    const double z = 0.40 + (height - 0.75) * (t + rng.Uniform(0.1, 0.5)) / trusses;
    const double az = azimuth0 + M_PI * t + rng.Uniform(-0.6, 0.6);
    const Vector3d base = AtHeight(stem, z);
    const Vector3d out = Horizontal(az);
    const Vector3d knee = base + 0.09 * out + Vector3d(0, 0, -0.02);
    b.Stem(base, knee, 0.004, stem_rgba);
    const double maturity_base = 1.0 - static_cast<double>(t) / std::max(1, trusses - 1);
    const int fruits = rng.UniformInt(3, 5);
    const Vector3d along = out.cross(Vector3d::UnitZ()).normalized();
    for (int f = 0; f < fruits; ++f) {
      const double r = rng.Uniform(0.022, 0.032);
      // Fruits hang from the truss in a zig-zag, lower ones further out.
      const double s = (f % 2 == 0 ? 1 : -1) * 0.026;
      const Vector3d pos = knee + (0.02 + 0.035 * f) * out + s * along +
                           Vector3d(0, 0, -0.04 - 0.015 * f + rng.Uniform(-0.008, 0.008));
      const TomatoStage stage = TomatoStageFor(maturity_base + offset + rng.Uniform(-0.18, 0.18));
      Fruit(b, Shape::kSphere, pos, {r, 0, 0}, Eigen::Quaterniond::Identity(),
            Jitter(rng, *stage.rgba, 0.06), stage.color, stage.ripeness, cluster);
    }
  }

  // A flowering truss near the top.
  const Vector3d top = AtHeight(stem, height - 0.12);
  const double faz = azimuth0 + rng.Uniform(0, 2 * M_PI);
  for (int f = 0; f < 2; ++f) {
    GeomSpec g;
    g.shape = Shape::kEllipsoid;
    g.size = {0.014, 0.014, 0.006};
    g.pos = top + 0.06 * Horizontal(faz + 0.5 * f) + Vector3d(0, 0, -0.02 * f);
    b.Add(g, {Part::kFlower, "yellow"}, kFlowerYellow, "leaf");
  }
}

// --- bell pepper
// ----------------------------------------------------------------------------------

struct PepperColour {
  const Rgba* rgba;
  const char* color;
};

PepperColour PepperColourFor(const std::string& variety) {
  if (variety == "orange") return {&kPepperOrange, "orange"};
  if (variety == "yellow") return {&kPepperYellow, "yellow"};
  if (variety == "green") return {&kPepperGreen, "green"};
  return {&kPepperRed, "red"};
}

// Branching shrub: returns branch polylines (used by pepper and eggplant).
std::vector<std::vector<Vector3d>> Shrub(PlantBuilder& b, double height, double fork_z,
                                         int branches, double spread, double radius,
                                         const Rgba& rgba) {
  Rng& rng = b.rng();
  const Vector3d fork(rng.Uniform(-0.02, 0.02), rng.Uniform(-0.02, 0.02), fork_z);
  b.Stem({0, 0, 0}, fork, radius, rgba);
  std::vector<std::vector<Vector3d>> out;
  const double az0 = rng.Uniform(0, 2 * M_PI);
  for (int i = 0; i < branches; ++i) {
    const double az = az0 + 2 * M_PI * i / branches + rng.Uniform(-0.3, 0.3);
    const Vector3d mid =
        fork + Vector3d(0, 0, (height - fork_z) * 0.5) + 0.5 * spread * Horizontal(az);
    const Vector3d tip = fork + Vector3d(0, 0, height - fork_z - rng.Uniform(0.0, 0.08)) +
                         spread * Horizontal(az + rng.Uniform(-0.2, 0.2));
    // A branch is one stem from the fork to its tip.
    const int branch = b.NewObject();
    b.Stem(fork, mid, radius * 0.75, rgba, branch);
    b.Stem(mid, tip, radius * 0.6, rgba, branch);
    out.push_back({fork, mid, tip});
  }
  return out;
}

// Point at parameter t in [0, 1] along a branch polyline (fork, mid, tip).
Vector3d AlongBranch(const std::vector<Vector3d>& br, double t) {
  return t < 0.5 ? br[0] + (t / 0.5) * (br[1] - br[0])
                 : br[1] + ((t - 0.5) / 0.5) * (br[2] - br[1]);
}

// Leaves spread along every branch, pointing away from the plant's axis and drooping, with blades
// tilted at random so that a level camera sees them face-on as often as edge-on.
void LeavesAlong(PlantBuilder& b, const std::vector<std::vector<Vector3d>>& branches, int count,
                 double half_length, double half_width, const Rgba& rgba) {
  Rng& rng = b.rng();
  for (int k = 0; k < count; ++k) {
    const auto& br = branches[k % branches.size()];
    const double t = (k / static_cast<double>(branches.size()) + rng.Uniform(0.0, 1.0)) /
                     (count / static_cast<double>(branches.size()) + 1.0);
    const Vector3d p = AlongBranch(br, 0.05 + 0.95 * t);
    Vector3d away(p.x(), p.y(), 0);
    const double az =
        (away.norm() > 0.02 ? std::atan2(away.y(), away.x()) : rng.Uniform(0, 2 * M_PI)) +
        rng.Uniform(-1.2, 1.2);
    const Vector3d dir = (Horizontal(az) + Vector3d(0, 0, rng.Uniform(-0.8, 0.3))).normalized();
    const double s = rng.Uniform(0.8, 1.15);
    b.Leaf(p + (half_length * s + 0.01) * dir, dir,
           {rng.Uniform(-0.9, 0.9), rng.Uniform(-0.9, 0.9), 1}, half_length * s, half_width * s,
           rgba);
  }
}

void BellPepper(PlantBuilder& b, const std::string& variety) {
  Rng& rng = b.rng();
  const double height = rng.Uniform(0.70, 0.95);
  const Rgba stem_rgba = Jitter(rng, {0.26, 0.46, 0.16, 1}, 0.08);
  const auto branches = Shrub(b, height, rng.Uniform(0.15, 0.22), 3, 0.17, 0.009, stem_rgba);
  const Rgba leaf_rgba = Jitter(rng, {0.14, 0.42, 0.11, 1}, 0.10);
  LeavesAlong(b, branches, rng.UniformInt(20, 24), 0.068, 0.036, leaf_rgba);
  const PepperColour ripe = PepperColourFor(variety);
  const int fruits = rng.UniformInt(3, 5);
  for (int f = 0; f < fruits; ++f) {
    // Fruits hang under the canopy from the lower half of the branches.
    const auto& br = branches[f % branches.size()];
    const Vector3d attach = AlongBranch(br, rng.Uniform(0.15, 0.55));
    Vector3d out(attach.x(), attach.y(), 0);
    out = out.norm() > 0.01 ? out.normalized() : Horizontal(rng.Uniform(0, 2 * M_PI));
    const Vector3d pos = attach + 0.035 * out + Vector3d(0, 0, -0.06);
    const bool is_ripe = variety != "green" && rng.Bernoulli(0.75);
    const PepperColour c = is_ripe ? ripe : PepperColour{&kPepperGreen, "green"};
    const Eigen::Quaterniond tilt(Eigen::AngleAxisd(rng.Uniform(-0.3, 0.3), Vector3d::UnitX()));
    const int object = b.NewObject();
    GeomSpec fruit;
    fruit.shape = Shape::kEllipsoid;
    fruit.size = {0.040, 0.038, 0.046};
    fruit.pos = pos;
    fruit.quat = tilt;
    const char* ripeness = (is_ripe || variety == "green") ? "ripe" : "unripe";
    b.Add(fruit, {Part::kFruit, c.color, ripeness, object}, Jitter(rng, *c.rgba, 0.05), "fruit");
    GeomSpec cap = SegmentGeom(Shape::kRod, pos + tilt * Vector3d(0, 0, 0.036),
                               pos + tilt * Vector3d(0, 0, 0.058), 0.006);
    b.Add(cap, {Part::kFruit, c.color, ripeness, object}, kCalyx, "stem");
  }
}

// --- eggplant
// -------------------------------------------------------------------------------------

void Eggplant(PlantBuilder& b) {
  Rng& rng = b.rng();
  const double height = rng.Uniform(0.75, 1.0);
  const Rgba stem_rgba = Jitter(rng, {0.30, 0.36, 0.22, 1}, 0.08);
  const auto branches = Shrub(b, height, rng.Uniform(0.15, 0.22), 3, 0.20, 0.011, stem_rgba);
  const Rgba leaf_rgba = Jitter(rng, {0.22, 0.40, 0.20, 1}, 0.08);
  LeavesAlong(b, branches, rng.UniformInt(14, 17), 0.085, 0.052, leaf_rgba);
  const int fruits = rng.UniformInt(2, 4);
  for (int f = 0; f < fruits; ++f) {
    const auto& br = branches[f % branches.size()];
    const Vector3d attach = br[0] + rng.Uniform(0.4, 0.9) * (br[1] - br[0]);
    Vector3d out = Vector3d(attach.x(), attach.y(), 0);
    out = out.norm() > 1e-6 ? out.normalized() : Vector3d::UnitX();
    out = Eigen::AngleAxisd(rng.Uniform(-0.8, 0.8), Vector3d::UnitZ()) * out;
    const Vector3d axis = (Vector3d(0, 0, -1) + rng.Uniform(0.15, 0.45) * out).normalized();
    const Vector3d top = attach + 0.05 * out;
    const double half = rng.Uniform(0.075, 0.095);
    const int object = b.NewObject();
    GeomSpec fruit;
    fruit.shape = Shape::kEllipsoid;
    fruit.size = {0.031, 0.031, half};
    fruit.pos = top + (half + 0.015) * axis;
    fruit.quat = Eigen::Quaterniond::FromTwoVectors(Vector3d::UnitZ(), axis);
    b.Add(fruit, {Part::kFruit, "purple", "ripe", object}, Jitter(rng, kEggplantPurple, 0.08),
          "glossy");
    GeomSpec calyx;
    calyx.shape = Shape::kEllipsoid;
    calyx.size = {0.024, 0.024, 0.016};
    calyx.pos = top + 0.018 * axis;
    calyx.quat = fruit.quat;
    b.Add(calyx, {Part::kFruit, "purple", "ripe", object}, kCalyx, "leaf");
  }
  GeomSpec flower;
  flower.shape = Shape::kEllipsoid;
  flower.size = {0.016, 0.016, 0.007};
  flower.pos = branches[0][2] + Vector3d(0.02, 0, -0.03);
  b.Add(flower, {Part::kFlower, "violet"}, kFlowerViolet, "leaf");
}

// --- strawberry
// -----------------------------------------------------------------------------------

void Strawberry(PlantBuilder& b) {
  Rng& rng = b.rng();
  const Rgba stem_rgba = Jitter(rng, {0.34, 0.50, 0.20, 1}, 0.08);
  GeomSpec crown;
  crown.shape = Shape::kEllipsoid;
  crown.size = {0.03, 0.03, 0.02};
  crown.pos = {0, 0, 0.015};
  b.Add(crown, Part::kStem, {0.30, 0.34, 0.16, 1}, "stem");
  const Rgba leaf_rgba = Jitter(rng, {0.10, 0.42, 0.12, 1}, 0.10);
  // Trifoliate leaves on long petioles arching out of the crown.
  const int leaves = rng.UniformInt(6, 7);
  const double az0 = rng.Uniform(0, 2 * M_PI);
  for (int k = 0; k < leaves; ++k) {
    const double az = az0 + 2 * M_PI * k / leaves + rng.Uniform(-0.25, 0.25);
    const Vector3d out = Horizontal(az);
    const Vector3d tip = Vector3d(0, 0, 0.02) + rng.Uniform(0.06, 0.11) * out +
                         Vector3d(0, 0, rng.Uniform(0.08, 0.14));
    b.Stem({0, 0, 0.02}, tip, 0.0025, stem_rgba);
    const Vector3d side = Vector3d::UnitZ().cross(out);
    const Vector3d normal = Vector3d(0, 0, 1) + rng.Uniform(0.2, 0.6) * out;
    const double s = rng.Uniform(0.85, 1.15);
    for (int l = -1; l <= 1; ++l) {
      const Vector3d dir = (out + 0.9 * l * side).normalized();
      b.Leaf(tip + 0.036 * s * dir, dir, normal, 0.04 * s, 0.031 * s, leaf_rgba);
    }
  }
  // Trusses hang over the long edges of the table (local +-y), as in tabletop cultivation.
  for (int t = 0; t < 2; ++t) {
    const int cluster = b.NewCluster();
    const double side = t == 0 ? 1.0 : -1.0;
    const Vector3d edge(rng.Uniform(-0.06, 0.06), side * 0.33, -0.02);
    b.Stem({0, 0, 0.03}, edge, 0.003, stem_rgba);
    const int fruits = rng.UniformInt(2, 3);
    for (int f = 0; f < fruits; ++f) {
      const Vector3d pos =
          edge + Vector3d((f - (fruits - 1) / 2.0) * 0.035, side * 0.012, -0.035 - 0.01 * (f % 2));
      const bool ripe = rng.Bernoulli(0.7);
      const int object = b.NewObject();
      for (int part = 0; part < 2; ++part) {
        // The berry, then its green calyx on top (the same object).
        GeomSpec g;
        g.shape = Shape::kEllipsoid;
        g.size = part == 0 ? Vector3d(0.015, 0.015, 0.021) : Vector3d(0.013, 0.013, 0.004);
        g.pos = part == 0 ? pos : pos + Vector3d(0, 0, 0.02);
        b.Add(g, {Part::kFruit, ripe ? "red" : "white", ripe ? "ripe" : "unripe", object, cluster},
              part == 0 ? Jitter(rng, ripe ? kStrawberryRed : kStrawberryWhite, 0.05) : kCalyx,
              part == 0 ? "fruit" : "leaf");
      }
    }
  }
  GeomSpec flower;
  flower.shape = Shape::kEllipsoid;
  flower.size = {0.012, 0.012, 0.004};
  flower.pos = {rng.Uniform(-0.05, 0.05), 0.06, 0.09};
  b.Add(flower, {Part::kFlower, "white"}, kFlowerWhite, "leaf");
}

// --- lettuce
// --------------------------------------------------------------------------------------

void Lettuce(PlantBuilder& b) {
  Rng& rng = b.rng();
  // Six heads in two rows of three, on a planter whose top is the plant's base.
  for (int h = 0; h < 6; ++h) {
    const int cluster = b.NewCluster();
    const Vector3d c((h % 3 - 1) * 0.24 + rng.Uniform(-0.02, 0.02),
                     (h < 3 ? -0.11 : 0.11) + rng.Uniform(-0.015, 0.015), 0);
    const double scale = rng.Uniform(0.85, 1.1);
    const Rgba core_rgba = Jitter(rng, {0.62, 0.84, 0.32, 1}, 0.06);
    const Rgba leaf_rgba = Jitter(rng, {0.40, 0.70, 0.22, 1}, 0.08);
    GeomSpec core;
    core.shape = Shape::kEllipsoid;
    core.size = Vector3d(0.06, 0.06, 0.055) * scale;
    core.pos = c + Vector3d(0, 0, 0.05 * scale);
    b.Add(core, {Part::kLettuceHead, "green", "", -1, cluster}, core_rgba, "leaf");
    const double az0 = rng.Uniform(0, 2 * M_PI);
    for (int l = 0; l < 5; ++l) {
      const Vector3d out = Horizontal(az0 + 2 * M_PI * l / 5);
      GeomSpec leaf;
      leaf.shape = Shape::kEllipsoid;
      leaf.size = Vector3d(0.06, 0.045, 0.01) * scale;
      leaf.pos = c + out * 0.055 * scale + Vector3d(0, 0, 0.035 * scale);
      leaf.quat = FrameAlong(out + Vector3d(0, 0, 0.55), -out + Vector3d(0, 0, 1.2));
      b.Add(leaf, {Part::kLeaf, "green", "", -1, cluster}, leaf_rgba, "leaf");
    }
  }
}

}  // namespace

PlantModel GeneratePlant(const std::string& crop, const std::string& variety, uint64_t seed) {
  const auto varieties = VarietiesOf(crop);
  HORTI_CHECK(!varieties.empty(), "unknown crop " + crop);
  PlantModel model;
  model.crop = crop;
  model.variety = variety.empty() ? varieties.front() : variety;
  Rng rng(seed);
  PlantBuilder b(rng);
  if (crop == "tomato") Tomato(b, model.variety);
  if (crop == "bell_pepper") BellPepper(b, model.variety);
  if (crop == "eggplant") Eggplant(b);
  if (crop == "strawberry") Strawberry(b);
  if (crop == "lettuce") Lettuce(b);
  model.geoms = b.Take();
  for (const GeomSpec& g : model.geoms) {
    const double r = BoundingRadius(g);
    model.height_m = std::max(model.height_m, g.pos.z() + r);
    model.footprint_radius_m =
        std::max(model.footprint_radius_m, std::hypot(g.pos.x(), g.pos.y()) + r);
  }
  return model;
}

}  // namespace horti::scenes
