#include "metrics/paired.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/rng.h"

namespace horti::metrics {
namespace {

bool Excludes0(const Interval& i) { return i.lo > 0 || i.hi < 0; }

// Every field's bytes, for "same seed, same bytes".
std::string Bytes(const PairedResult& r) {
  std::string out;
  const auto put = [&](const void* p, size_t n) { out.append(static_cast<const char*>(p), n); };
  for (const double* v : {&r.mean_a, &r.mean_b, &r.difference, &r.std_error, &r.interval.lo,
                          &r.interval.hi, &r.p_value, &r.min_detectable})
    put(v, sizeof(double));
  put(&r.pairs, sizeof(int));
  put(&r.clusters, sizeof(int));
  out.push_back(r.p_is_bound ? '1' : '0');
  return out;
}

PairedOptions Fast(int resamples = 2000) {
  PairedOptions o;
  o.resamples = resamples;
  return o;
}

// Pairs with one pair per cluster, cluster i = i.
std::vector<PairedValue> Singletons(const std::vector<double>& a, const std::vector<double>& b) {
  std::vector<PairedValue> out;
  for (size_t i = 0; i < a.size(); ++i) out.push_back({static_cast<int>(i), a[i], b[i]});
  return out;
}

// Beta(3, 2) (mean 0.6): the third smallest of four uniforms.
double Beta32(Rng& rng) {
  std::array<double, 4> u;
  for (double& x : u) x = rng.Uniform();
  std::sort(u.begin(), u.end());
  return u[2];
}

int Poisson(Rng& rng, double lambda) {
  const double limit = std::exp(-lambda);
  int k = 0;
  for (double p = rng.Uniform(); p > limit; p *= rng.Uniform()) ++k;
  return k;
}

// A simulated comparison of two variants on `tasks` tasks x `repeats` repeats. Each task has its
// own success probability (Beta(3, 2), mean 0.6) and tool-call rate (8..40, 1.6x on a failure).
// A negative success_* uses the task's probability; calls_b scales B's tool-call rate.
struct Scenario {
  int tasks = 60;
  int repeats = 1;
  double success_a = -1;
  double success_b = -1;
  double calls_b = 1;
};

struct Simulated {
  std::vector<PairedValue> success;  // 0 or 1
  std::vector<PairedValue> tool_calls;
  int only_a = 0;
  int only_b = 0;
};

Simulated Simulate(Rng& rng, const Scenario& s) {
  Simulated out;
  for (int t = 0; t < s.tasks; ++t) {
    const double p = Beta32(rng);
    const double rate = rng.Uniform(8, 40);
    for (int r = 0; r < s.repeats; ++r) {
      const bool a = rng.Bernoulli(s.success_a < 0 ? p : s.success_a);
      const bool b = rng.Bernoulli(s.success_b < 0 ? p : s.success_b);
      const int calls_a = Poisson(rng, rate * (a ? 1 : 1.6));
      const int calls_b = Poisson(rng, s.calls_b * rate * (b ? 1 : 1.6));
      out.success.push_back({t, a ? 1.0 : 0.0, b ? 1.0 : 0.0});
      out.tool_calls.push_back({t, static_cast<double>(calls_a), static_cast<double>(calls_b)});
      out.only_a += a && !b;
      out.only_b += b && !a;
    }
  }
  return out;
}

struct FlagRates {
  double mcnemar = 0;           // SR flagged by the exact McNemar test
  double success_interval = 0;  // SR flagged by the bootstrap interval
  double calls_interval = 0;    // tool calls flagged by the bootstrap interval
};

FlagRates RunTrials(const Scenario& scenario, int trials, uint64_t seed,
                    const PairedOptions& options) {
  Rng rng(seed);
  FlagRates rates;
  for (int i = 0; i < trials; ++i) {
    const Simulated sim = Simulate(rng, scenario);
    const std::vector<PairedResult> r = ComparePaired({sim.success, sim.tool_calls}, options);
    rates.mcnemar += ExactMcNemar(sim.only_a, sim.only_b).p_value < options.alpha;
    rates.success_interval += Excludes0(r[0].interval);
    rates.calls_interval += Excludes0(r[1].interval);
  }
  rates.mcnemar /= trials;
  rates.success_interval /= trials;
  rates.calls_interval /= trials;
  return rates;
}

TEST(PairedTest, HandComputedMeansErrorAndDetectable) {
  // Two tasks of two repeats and one of one: d_c = 2, 0, -1; N = 5, D = 1/5.
  const std::vector<PairedValue> pairs = {
      {7, 1, 2}, {7, 3, 4}, {2, 5, 5}, {2, 1, 1}, {4, 2, 1},
  };
  const PairedResult r = ComparePaired({pairs}, Fast())[0];
  EXPECT_EQ(r.pairs, 5);
  EXPECT_EQ(r.clusters, 3);
  EXPECT_DOUBLE_EQ(r.mean_a, 12.0 / 5);
  EXPECT_DOUBLE_EQ(r.mean_b, 13.0 / 5);
  EXPECT_DOUBLE_EQ(r.difference, 0.2);
  // Residuals d_c - D n_c = 1.6, -0.4, -1.2: SE = (3 / 5) sqrt(4.16 / 6).
  EXPECT_NEAR(r.std_error, 0.6 * std::sqrt(4.16 / 6), 1e-12);
  // t_{0.975, 2} = 4.302653, t_{0.8, 2} = 1.060660.
  EXPECT_NEAR(r.min_detectable, (4.302653 + 1.060660) * r.std_error, 1e-5);
}

TEST(PairedTest, OptionsAreValidated) {
  const auto field_of = [](const PairedOptions& o) {
    try {
      ComparePaired({}, o);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  PairedOptions o;
  o.resamples = 0;
  EXPECT_EQ(field_of(o), "paired statistics: resamples: must be >= 1, got 0");
  o = {};
  o.level = 1;
  EXPECT_EQ(field_of(o), "paired statistics: level: must be in (0, 1), got 1");
  o = {};
  o.alpha = 0;
  EXPECT_EQ(field_of(o), "paired statistics: alpha: must be in (0, 1), got 0");
  o = {};
  o.power = 0.3;
  EXPECT_EQ(field_of(o), "paired statistics: power: must be in [0.5, 1), got 0.3");
  EXPECT_EQ(PairedOptions().resamples, 10000);
}

TEST(PairedTest, NonFiniteValuesAreNamed) {
  const std::vector<PairedValue> good = {{0, 1, 2}, {1, 2, 3}};
  std::vector<PairedValue> bad = good;
  bad.push_back({2, 1, std::nan("")});
  try {
    ComparePaired({good, bad}, Fast());
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()),
              "paired statistics: metrics[1][2].b: must be a finite number, got nan");
  }
  bad[2] = {2, INFINITY, 1};
  EXPECT_THROW(ComparePaired({bad}, Fast()), InputError);
}

TEST(PairedTest, NoPairsGiveNaN) {
  const std::vector<PairedResult> r = ComparePaired({{}, {{0, 1, 1}, {1, 0, 1}}}, Fast());
  ASSERT_EQ(r.size(), 2u);
  EXPECT_EQ(r[0].pairs, 0);
  EXPECT_EQ(r[0].clusters, 0);
  for (double v : {r[0].mean_a, r[0].mean_b, r[0].difference, r[0].std_error, r[0].interval.lo,
                   r[0].interval.hi, r[0].p_value, r[0].min_detectable})
    EXPECT_TRUE(std::isnan(v));
  EXPECT_EQ(r[1].pairs, 2);
  EXPECT_TRUE(ComparePaired({}, Fast()).empty());
}

TEST(PairedTest, OneClusterHasMeansButNoInference) {
  const PairedResult r = ComparePaired({{{5, 1, 3}, {5, 2, 3}, {5, 0, 4}}}, Fast())[0];
  EXPECT_EQ(r.pairs, 3);
  EXPECT_EQ(r.clusters, 1);
  EXPECT_DOUBLE_EQ(r.mean_a, 1);
  EXPECT_DOUBLE_EQ(r.mean_b, 10.0 / 3);
  EXPECT_DOUBLE_EQ(r.difference, 7.0 / 3);
  EXPECT_TRUE(std::isnan(r.std_error));
  EXPECT_TRUE(std::isnan(r.interval.lo) && std::isnan(r.interval.hi));
  EXPECT_TRUE(std::isnan(r.p_value));
  EXPECT_TRUE(std::isnan(r.min_detectable));
}

TEST(PairedTest, AllDifferencesZero) {
  const PairedResult r =
      ComparePaired({Singletons({1, 0, 1, 1, 0, 7}, {1, 0, 1, 1, 0, 7})}, Fast())[0];
  EXPECT_EQ(r.difference, 0);
  EXPECT_EQ(r.std_error, 0);
  EXPECT_EQ(r.interval.lo, 0);
  EXPECT_EQ(r.interval.hi, 0);
  EXPECT_EQ(r.p_value, 1);
  EXPECT_FALSE(r.p_is_bound);
  EXPECT_TRUE(std::isnan(r.min_detectable)) << "no noise estimate: cannot tell";
}

TEST(PairedTest, SameShiftEverywhereIsSignificantWithUnknownNoise) {
  const PairedResult r =
      ComparePaired({Singletons({1, 2, 3, 4, 5, 6, 7, 8}, {2, 3, 4, 5, 6, 7, 8, 9})}, Fast())[0];
  EXPECT_DOUBLE_EQ(r.difference, 1);
  EXPECT_EQ(r.interval.lo, 1);
  EXPECT_EQ(r.interval.hi, 1);
  EXPECT_TRUE(r.p_is_bound);
  EXPECT_LT(r.p_value, 0.05);
  EXPECT_TRUE(std::isnan(r.min_detectable));
}

TEST(PairedTest, TooFewClustersForTheTailGiveUnboundedInterval) {
  // Three tasks all improving: the percentile bootstrap alone would exclude 0 (every resample is
  // > 0), but three clusters cannot support a 95% statement.
  const PairedResult three = ComparePaired({Singletons({0, 0, 0}, {1, 2, 3})}, PairedOptions())[0];
  EXPECT_EQ(three.interval.lo, -INFINITY);
  EXPECT_EQ(three.interval.hi, INFINITY);
  EXPECT_GE(three.p_value, 0.05);
  EXPECT_TRUE(three.p_is_bound);
  // Four can (R * tail >= 1/2 at R = 10,000).
  const PairedResult four =
      ComparePaired({Singletons({0, 0, 0, 0}, {1, 2, 3, 4})}, PairedOptions())[0];
  EXPECT_TRUE(std::isfinite(four.interval.lo));
  EXPECT_GT(four.interval.lo, 0);
  EXPECT_LT(four.p_value, 0.05);
}

TEST(PairedTest, ExpandedTail) {
  EXPECT_TRUE(std::isnan(ExpandedPercentileTail(1, 0.95)));
  EXPECT_NEAR(ExpandedPercentileTail(60, 0.95), 0.02180, 5e-5);
  EXPECT_NEAR(ExpandedPercentileTail(100000, 0.95), 0.025, 1e-5);
  EXPECT_LT(ExpandedPercentileTail(5, 0.95), ExpandedPercentileTail(10, 0.95));
}

TEST(PairedTest, PairOrderDoesNotMatter) {
  Rng rng(3);
  std::vector<PairedValue> pairs;
  for (int t = 0; t < 25; ++t) {
    for (int r = 0; r < 1 + t % 3; ++r) pairs.push_back({100 - 3 * t, rng.Normal(), rng.Normal()});
  }
  std::vector<PairedValue> shuffled = pairs;
  std::reverse(shuffled.begin(), shuffled.end());
  for (size_t i = 0; i + 1 < shuffled.size(); i += 2) std::swap(shuffled[i], shuffled[i + 1]);
  EXPECT_EQ(Bytes(ComparePaired({pairs}, Fast())[0]), Bytes(ComparePaired({shuffled}, Fast())[0]));
}

TEST(PairedTest, ClustersAreResampledWhole) {
  // Each task run twice with the same outcome: resampling tasks gives exactly the interval of one
  // run per task, where resampling the pairs one by one would be too narrow.
  Rng rng(11);
  std::vector<double> a, b;
  std::vector<PairedValue> twice;
  for (int t = 0; t < 30; ++t) {
    a.push_back(rng.Uniform(0, 10));
    b.push_back(a.back() + rng.Normal());
    twice.push_back({t, a.back(), b.back()});
    twice.push_back({t, a.back(), b.back()});
  }
  const PairedResult once = ComparePaired({Singletons(a, b)}, Fast())[0];
  const PairedResult clustered = ComparePaired({twice}, Fast())[0];
  EXPECT_EQ(clustered.pairs, 60);
  EXPECT_EQ(clustered.clusters, 30);
  EXPECT_DOUBLE_EQ(clustered.interval.lo, once.interval.lo);
  EXPECT_DOUBLE_EQ(clustered.interval.hi, once.interval.hi);
  EXPECT_DOUBLE_EQ(clustered.std_error, once.std_error);
  EXPECT_EQ(clustered.p_value, once.p_value);
}

TEST(PairedTest, DeterministicAndIndependentOfOtherMetrics) {
  Rng rng(5);
  const Simulated sim = Simulate(rng, {.tasks = 40, .repeats = 2});
  std::vector<PairedValue> partial(sim.tool_calls.begin(), sim.tool_calls.begin() + 51);
  const std::vector<PairedResult> all =
      ComparePaired({sim.success, sim.tool_calls, partial}, PairedOptions());
  const std::vector<PairedResult> again =
      ComparePaired({sim.success, sim.tool_calls, partial}, PairedOptions());
  for (size_t m = 0; m < all.size(); ++m) EXPECT_EQ(Bytes(all[m]), Bytes(again[m]));
  EXPECT_EQ(Bytes(ComparePaired({sim.tool_calls}, PairedOptions())[0]), Bytes(all[1]));
  EXPECT_EQ(Bytes(ComparePaired({partial}, PairedOptions())[0]), Bytes(all[2]));
  EXPECT_EQ(all[2].clusters, 26);
  PairedOptions other;
  other.seed = 2;
  const PairedResult reseeded = ComparePaired({sim.tool_calls}, other)[0];
  EXPECT_NE(Bytes(reseeded), Bytes(all[1]));
  EXPECT_EQ(reseeded.difference, all[1].difference);
  // Metrics of the same tasks with different repeat counts share the draws but not the counts.
  std::vector<PairedValue> first_repeats;
  for (size_t i = 0; i < sim.tool_calls.size(); i += 2) first_repeats.push_back(sim.tool_calls[i]);
  first_repeats.push_back(sim.tool_calls[1]);  // task 0 keeps both repeats
  const std::vector<PairedResult> mixed =
      ComparePaired({sim.tool_calls, first_repeats}, PairedOptions());
  EXPECT_EQ(Bytes(mixed[1]), Bytes(ComparePaired({first_repeats}, PairedOptions())[0]));
  EXPECT_EQ(Bytes(mixed[0]), Bytes(all[1]));
}

TEST(PairedTest, PValueAgreesWithInterval) {
  Rng rng(17);
  int cases = 0, significant = 0, disagreements = 0;
  for (int k : {2, 3, 4, 5, 8, 15, 40}) {
    for (int i = 0; i < 60; ++i) {
      const double shift = rng.Uniform(-1.5, 1.5) / std::sqrt(static_cast<double>(k));
      std::vector<PairedValue> pairs;
      for (int c = 0; c < k; ++c) {
        for (int r = 0; r < 1 + c % 2; ++r) {
          const double a = std::round(rng.Uniform(0, 20));
          pairs.push_back({c, a, a + std::round(4 * (shift + 0.5 * rng.Normal()))});
        }
      }
      const PairedResult r = ComparePaired({pairs}, Fast(997))[0];
      ++cases;
      significant += r.p_value < 0.05;
      disagreements += (r.p_value < 0.05) != Excludes0(r.interval);
    }
  }
  std::printf("p < 0.05 in %d of %d cases; interval disagrees in %d\n", significant, cases,
              disagreements);
  EXPECT_EQ(disagreements, 0);
  EXPECT_GT(significant, cases / 5);
}

TEST(McNemarTest, ExactBinomial) {
  EXPECT_EQ(ExactMcNemar(0, 0).p_value, 1);
  EXPECT_EQ(ExactMcNemar(1, 0).p_value, 1);
  EXPECT_EQ(ExactMcNemar(3, 3).p_value, 1);
  EXPECT_DOUBLE_EQ(ExactMcNemar(0, 5).p_value, 2.0 / 32);
  EXPECT_DOUBLE_EQ(ExactMcNemar(10, 2).p_value, 2.0 * (1 + 12 + 66) / 4096);
  EXPECT_DOUBLE_EQ(ExactMcNemar(10, 2).p_value, ExactMcNemar(2, 10).p_value);
  EXPECT_EQ(ExactMcNemar(10, 2).only_a, 10);
  EXPECT_EQ(ExactMcNemar(10, 2).only_b, 2);
  EXPECT_LT(ExactMcNemar(0, 3000).p_value, 1e-300);
}

TEST(McNemarTest, MinDetectable) {
  EXPECT_TRUE(std::isnan(McNemarMinDetectable(60, 0, 0.05, 0.8)));
  EXPECT_TRUE(std::isnan(McNemarMinDetectable(60, 3, 0.05, 0.8))) << "3 < 1.96^2";
  const double m60 = McNemarMinDetectable(60, 24, 0.05, 0.8);
  // Solves delta sqrt(N) = z_a sqrt(psi) + z_b sqrt(psi - delta^2).
  const double psi = 0.4, za = 1.959964, zb = 0.841621;
  EXPECT_NEAR(m60 * std::sqrt(60.0), za * std::sqrt(psi) + zb * std::sqrt(psi - m60 * m60), 1e-5);
  EXPECT_GT(m60, 0.2);
  EXPECT_LT(m60, 0.3);
  EXPECT_LT(McNemarMinDetectable(600, 240, 0.05, 0.8), m60 / 3);
  EXPECT_LT(McNemarMinDetectable(60, 24, 0.05, 0.8), McNemarMinDetectable(60, 24, 0.01, 0.9));
}

TEST(HolmTest, StepDownMonotoneCapped) {
  const std::vector<double> adjusted = HolmAdjust({0.01, 0.04, 0.03, 0.005});
  ASSERT_EQ(adjusted.size(), 4u);
  EXPECT_DOUBLE_EQ(adjusted[3], 0.02);  // 4 x 0.005
  EXPECT_DOUBLE_EQ(adjusted[0], 0.03);  // 3 x 0.01
  EXPECT_DOUBLE_EQ(adjusted[2], 0.06);  // 2 x 0.03
  EXPECT_DOUBLE_EQ(adjusted[1], 0.06);  // 1 x 0.04, raised to stay monotone
  const std::vector<double> capped = HolmAdjust({0.5, NAN, 0.2, 1});
  EXPECT_DOUBLE_EQ(capped[2], 0.6);  // m = 3: the NaN is not a test
  EXPECT_TRUE(std::isnan(capped[1]));
  EXPECT_EQ(capped[0], 1);
  EXPECT_EQ(capped[3], 1);
  EXPECT_TRUE(HolmAdjust({}).empty());
}

// A/A: the same variant twice, on tasks whose success probability varies (Beta(3, 2)). A test of
// size alpha flags a fraction of A/A comparisons that scatters around alpha (by 0.49% at 2000
// trials), so "at most alpha" is asserted up to two standard errors of that scatter: 5.97%.
// Measured over 10,000 trials, without and with repeats: tool-call interval 4.8% and 5.0% (the
// plain percentile interval, tail 2.5%, 5.3% and 5.8%), SR interval 3.7% and 4.3%, exact McNemar
// 2.9% and 3.8% (discrete, so below alpha).
TEST(CalibrationTest, AaComparisonsFlagAtMostAlpha) {
  constexpr int kTrials = 2000;
  const PairedOptions options;
  const double bound = options.alpha + 2 * std::sqrt(options.alpha * (1 - options.alpha) / kTrials);
  for (int repeats : {1, 2}) {
    const FlagRates rates =
        RunTrials({.tasks = 60, .repeats = repeats}, kTrials, 100 + repeats, options);
    std::printf(
        "A/A, 60 tasks x %d repeats, %d trials: flagged SR by McNemar %.2f%%, SR by the interval "
        "%.2f%%, tool calls by the interval %.2f%% (bound %.2f%%)\n",
        repeats, kTrials, 100 * rates.mcnemar, 100 * rates.success_interval,
        100 * rates.calls_interval, 100 * bound);
    EXPECT_LE(rates.mcnemar, bound);
    EXPECT_LE(rates.success_interval, bound);
    EXPECT_LE(rates.calls_interval, bound);
  }
}

TEST(CalibrationTest, RealDifferencesAreDetected) {
  constexpr int kTrials = 200;
  const FlagRates sr =
      RunTrials({.tasks = 60, .success_a = 0.60, .success_b = 0.95}, kTrials, 7, PairedOptions());
  const FlagRates calls = RunTrials({.tasks = 60, .calls_b = 0.8}, kTrials, 8, PairedOptions());
  std::printf(
      "SR 60%% vs 95%% over 60 pairs, %d trials: detected by McNemar %.1f%%, by the interval "
      "%.1f%%; tool calls -20%%: detected %.1f%%\n",
      kTrials, 100 * sr.mcnemar, 100 * sr.success_interval, 100 * calls.calls_interval);
  EXPECT_GE(sr.mcnemar, 0.98);
  EXPECT_GE(sr.success_interval, 0.98);
  EXPECT_GE(calls.calls_interval, 0.9);
}

// The minimum detectable difference means what it says: a true difference of that size is
// detected in about `power` of the trials.
TEST(CalibrationTest, DetectableDifferenceIsDetectedWithItsPower) {
  constexpr int kTrials = 400, kTasks = 40;
  const double sigma = 3;
  // (t_{0.975, 39} + t_{0.8, 39}) sigma / sqrt(k): 2.022691 + 0.851087.
  const double mde = (2.022691 + 0.851087) * sigma / std::sqrt(static_cast<double>(kTasks));
  Rng rng(23);
  double detected = 0, reported = 0;
  for (int i = 0; i < kTrials; ++i) {
    std::vector<PairedValue> pairs;
    for (int t = 0; t < kTasks; ++t) {
      const double a = rng.Uniform(10, 30);
      pairs.push_back({t, a, a + mde + sigma * rng.Normal()});
    }
    const PairedResult r = ComparePaired({pairs}, Fast())[0];
    detected += Excludes0(r.interval);
    reported += r.min_detectable;
  }
  detected /= kTrials;
  reported /= kTrials;
  std::printf(
      "true difference %.3f = the design's MDE: detected in %.1f%% of %d trials; "
      "mean reported MDE %.3f\n",
      mde, 100 * detected, kTrials, reported);
  EXPECT_NEAR(detected, 0.8, 0.06);
  EXPECT_NEAR(reported, mde, 0.05 * mde);
}

}  // namespace
}  // namespace horti::metrics
