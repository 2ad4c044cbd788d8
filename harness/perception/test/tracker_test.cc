#include "harness/perception/tracker.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "core/rng.h"
#include "harness/perception/camera_geometry.h"

namespace horti::perception {
namespace {

Detection At(const std::string& crop, double x, double y, double z = 0.5, double radius = 0.2) {
  Detection d;
  d.crop = crop;
  d.position_W = {x, y, z};
  d.radius_m = radius;
  return d;
}

// Steady-state variance of a scalar random-walk Kalman filter with process variance q and
// measurement variance r: the P that satisfies P = (P + q) r / (P + q + r).
double SteadyStateVariance(double q, double r) { return 0.5 * (-q + std::sqrt(q * q + 4 * q * r)); }

TEST(TrackerTest, ATrackOfAStaticObjectConvergesOnIt) {
  const double noise = 0.08, process = 0.01, radius_noise = 0.05;
  Tracker tracker(0.35, process, noise, radius_noise);
  const Eigen::Vector4d truth(1.0, -2.0, 0.6, 0.25);
  Rng rng(11);
  std::vector<double> variances;
  for (int i = 0; i < 400; ++i) {
    Detection d = At("tomato", truth.x() + noise * rng.Normal(), truth.y() + noise * rng.Normal(),
                     truth.z() + noise * rng.Normal(), truth[3] + radius_noise * rng.Normal());
    tracker.Update({d});
    ASSERT_EQ(tracker.tracks().size(), 1u) << "frame " << i;
    variances.push_back(tracker.tracks()[0].variance.x());
  }
  const Track& t = tracker.tracks()[0];
  EXPECT_EQ(t.crop, "tomato");
  EXPECT_EQ(t.hits, 400);
  EXPECT_EQ(t.misses, 0);
  // The variance falls from the first measurement's to the filter's steady state.
  EXPECT_DOUBLE_EQ(variances.front(), noise * noise);
  for (size_t i = 1; i < variances.size(); ++i) EXPECT_LE(variances[i], variances[i - 1] + 1e-15);
  const double steady = SteadyStateVariance(process * process, noise * noise);
  EXPECT_NEAR(t.variance.x(), steady, 1e-9);
  EXPECT_NEAR(t.variance.y(), steady, 1e-9);
  EXPECT_NEAR(t.variance.z(), steady, 1e-9);
  EXPECT_NEAR(t.variance[3], SteadyStateVariance(process * process, radius_noise * radius_noise),
              1e-9);
  // The estimate sits on the object, well inside the measurement noise (4 steady-state sigmas).
  for (int a = 0; a < 4; ++a) {
    EXPECT_NEAR(t.state[a], truth[a], 4 * std::sqrt(t.variance[a])) << "component " << a;
  }
  EXPECT_LT((t.state.head<3>() - truth.head<3>()).norm(), noise);
}

TEST(TrackerTest, MeasurementNoiseHasAFloorSoExactDetectionsStillAverage) {
  // Noise settings of zero: the filter still weighs measurements as 5 cm noisy.
  Tracker tracker(0.35, 0, 0, 0);
  tracker.Update({At("tomato", 0, 0)});
  EXPECT_DOUBLE_EQ(tracker.tracks()[0].variance.x(), 0.05 * 0.05);
  tracker.Update({At("tomato", 0.1, 0)});
  // Equal variances: the second measurement moves the estimate half way.
  EXPECT_NEAR(tracker.tracks()[0].state.x(), 0.05, 1e-12);
}

TEST(TrackerTest, ADetectionJoinsTheSameCropsTrackWithinTheGate) {
  Tracker tracker(0.35, 0.01, 0.08, 0.05);
  tracker.Update({At("tomato", 0, 0, 0.5, 0.2)});
  // The gate is 0.35 m plus half the track's radius (0.1 m), measured horizontally.
  tracker.Update({At("tomato", 0.44, 0, 1.5)});
  ASSERT_EQ(tracker.tracks().size(), 1u);
  EXPECT_EQ(tracker.tracks()[0].hits, 2);
  // Another crop at the same place is another object.
  tracker.Update({At("eggplant", 0.2, 0)});
  ASSERT_EQ(tracker.tracks().size(), 2u);
  EXPECT_EQ(tracker.tracks()[1].crop, "eggplant");
  EXPECT_EQ(tracker.tracks()[0].hits, 2);
  // Beyond the gate: a new track.
  Tracker far(0.35, 0.01, 0.08, 0.05);
  far.Update({At("tomato", 0, 0, 0.5, 0.2)});
  far.Update({At("tomato", 0, 0.46)});
  EXPECT_EQ(far.tracks().size(), 2u);
}

TEST(TrackerTest, TwoObjectsSeenInOneFrameNeverFeedOneTrack) {
  Tracker tracker(0.35, 0.01, 0.08, 0.05);
  tracker.Update({At("tomato", 0, 0)});
  // Both within the gate of the one track: the nearer joins it, the other starts its own.
  tracker.Update({At("tomato", 0.25, 0), At("tomato", 0.05, 0)});
  ASSERT_EQ(tracker.tracks().size(), 2u);
  EXPECT_EQ(tracker.tracks()[0].hits, 2);
  EXPECT_LT(tracker.tracks()[0].state.x(), 0.05);
  EXPECT_EQ(tracker.tracks()[1].hits, 1);
  EXPECT_DOUBLE_EQ(tracker.tracks()[1].state.x(), 0.25);
}

TEST(TrackerTest, AssociationIsGlobalNearestNeighbourNotFirstComeFirstServed) {
  Tracker tracker(0.35, 0.01, 0.08, 0.05);
  tracker.Update({At("tomato", 0, 0), At("tomato", 0.5, 0)});
  ASSERT_EQ(tracker.tracks().size(), 2u);
  // Detection A (listed first) is 0.2 m from track 0 and 0.3 m from track 1; detection B is 0.05 m
  // from track 0. Greedy by detection order would give track 0 to A; the closest pair goes first.
  tracker.Update({At("tomato", 0.2, 0), At("tomato", -0.05, 0)});
  ASSERT_EQ(tracker.tracks().size(), 2u) << "both detections joined a track";
  EXPECT_LT(tracker.tracks()[0].state.x(), 0);    // took B
  EXPECT_GT(tracker.tracks()[1].state.x(), 0.2);  // took A
  EXPECT_LT(tracker.tracks()[1].state.x(), 0.5);
  EXPECT_EQ(tracker.tracks()[0].hits, 2);
  EXPECT_EQ(tracker.tracks()[1].hits, 2);
}

// A 40x30 frame from a camera at the origin looking along world +x, with depth `depth` everywhere.
sim::Frame FrameLookingEast(float depth) {
  sim::Frame f;
  auto& k = f.intrinsics;
  k.width = 40;
  k.height = 30;
  k.fx = k.fy = 30;
  k.cx = 19.5;
  k.cy = 14.5;
  Eigen::Matrix3d R;
  R.col(0) = Eigen::Vector3d(0, -1, 0);
  R.col(1) = Eigen::Vector3d(0, 0, -1);
  R.col(2) = Eigen::Vector3d(1, 0, 0);
  f.X_WC.linear() = R;
  f.depth_m.assign(k.width * k.height, depth);
  f.geom_ids.assign(k.width * k.height, 0);
  return f;
}

TEST(TrackerTest, MissesCountOnlyFramesThatShouldHaveSeenTheTrack) {
  Tracker tracker(0.35, 0.01, 0.08, 0.05);
  // Track 0 in view 2 m ahead; track 1 behind the camera; track 2 in view but 5 m away.
  tracker.Update(
      {At("tomato", 2, 0, 0, 0.2), At("tomato", -2, 0, 0, 0.2), At("tomato", 5, 0, 0, 0.2)});
  ASSERT_EQ(tracker.tracks().size(), 3u);
  // Just updated: no miss, whatever the frame shows.
  tracker.CountMisses(FrameLookingEast(10), 3.5);
  for (const Track& t : tracker.tracks()) EXPECT_EQ(t.misses, 0);
  tracker.Update({});
  // Nothing in front of track 0 (depth 10 m): a miss. Track 1 is not in view, track 2 out of range.
  tracker.CountMisses(FrameLookingEast(10), 3.5);
  EXPECT_EQ(tracker.tracks()[0].misses, 1);
  EXPECT_EQ(tracker.tracks()[1].misses, 0);
  EXPECT_EQ(tracker.tracks()[2].misses, 0);
  // Something 1 m ahead hides track 0: not a miss. Its own surface (1.9 m) does not hide it.
  tracker.CountMisses(FrameLookingEast(1), 3.5);
  EXPECT_EQ(tracker.tracks()[0].misses, 1);
  tracker.CountMisses(FrameLookingEast(1.9f), 3.5);
  EXPECT_EQ(tracker.tracks()[0].misses, 2);
  // No depth return (0) does not hide anything.
  tracker.CountMisses(FrameLookingEast(0), 3.5);
  EXPECT_EQ(tracker.tracks()[0].misses, 3);
  EXPECT_EQ(tracker.tracks()[0].hits, 1);
}

TEST(TrackerTest, ConfidenceGrowsWithHitsAndFallsWithMisses) {
  Track t;
  EXPECT_DOUBLE_EQ(Tracker::Confidence(t), 0);
  t.hits = 1;
  EXPECT_DOUBLE_EQ(Tracker::Confidence(t), 0.5);
  t.hits = 3;
  EXPECT_DOUBLE_EQ(Tracker::Confidence(t), 0.875);
  t.misses = 1;
  EXPECT_DOUBLE_EQ(Tracker::Confidence(t), 0.75 * 0.875);
  t.hits = 60;
  t.misses = 0;
  EXPECT_NEAR(Tracker::Confidence(t), 1, 1e-12);
  EXPECT_LE(Tracker::Confidence(t), 1);
  // A track's confidence over its lifetime: seen in every in-view frame, it only rises.
  Tracker tracker(0.35, 0.01, 0.08, 0.05);
  double last = 0;
  for (int i = 0; i < 10; ++i) {
    tracker.Update({At("tomato", 2, 0, 0, 0.2)});
    tracker.CountMisses(FrameLookingEast(10), 3.5);
    const double c = Tracker::Confidence(tracker.tracks()[0]);
    EXPECT_GT(c, last);
    last = c;
  }
  // Then unseen while in view, it falls.
  for (int i = 0; i < 5; ++i) {
    tracker.Update({});
    tracker.CountMisses(FrameLookingEast(10), 3.5);
    const double c = Tracker::Confidence(tracker.tracks()[0]);
    EXPECT_LT(c, last);
    last = c;
  }
  EXPECT_EQ(tracker.tracks()[0].hits, 10);
  EXPECT_EQ(tracker.tracks()[0].misses, 5);
}

}  // namespace
}  // namespace horti::perception
