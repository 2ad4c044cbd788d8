#pragma once

// Paired statistics for comparing two variants (models, prompt packs, ...) run on the same
// episodes: the difference of a metric's means with a cluster-bootstrap interval, a p-value that
// agrees with the interval, the minimum detectable difference, the exact McNemar test for binary
// success, and Holm's adjustment for many comparisons. Pure functions; no I/O.
//
// The unit of resampling is the cluster (the task): repeats of one task by the same variants are
// correlated, so they are drawn together, never apart. With one pair per cluster this is the
// ordinary paired bootstrap.

#include <cstdint>
#include <limits>
#include <vector>

#include "metrics/statistics.h"

namespace horti::metrics {

// One paired unit: the same episode key (env, task, repeat, map, mode) run by variant A (value
// `a`) and by variant B (value `b`). `cluster` identifies the resampling unit, normally the task
// (env and task): pairs with equal `cluster` are resampled together. Any int; pairs may come in
// any order.
struct PairedValue {
  int cluster = 0;
  double a = 0;
  double b = 0;
};

struct PairedOptions {
  int resamples = 10000;  // bootstrap resamples R, >= 1
  double level = 0.95;    // interval coverage, in (0, 1)
  uint64_t seed = 1;      // the bootstrap's draws; the same seed gives the same bytes
  double alpha = 0.05;    // two-sided significance level of min_detectable, in (0, 1)
  double power = 0.8;     // power of min_detectable, in (0, 1)

  // Throws InputError naming the first bad field and its value.
  void Validate() const;
};

constexpr double kPairedNaN = std::numeric_limits<double>::quiet_NaN();

// The comparison of one metric. With k clusters of n_c pairs, d_c = sum over cluster c of (b - a)
// and N = sum n_c pairs:
//
// - difference D = (sum_c d_c) / N = mean_b - mean_a (up to rounding), every pair weighted the
//   same.
// - std_error: the cluster-robust standard error of D,
//     SE = (k / N) * sqrt( sum_c (d_c - D n_c)^2 / (k (k - 1)) ),
//   which with equal cluster sizes is the standard deviation of the per-cluster mean differences
//   divided by sqrt(k). NaN when k < 2.
// - interval: the cluster percentile bootstrap of D. Each of the R resamples draws k clusters
//   with replacement and takes (sum of d_c) / (sum of n_c) over the drawn clusters. The bounds are
//   the r-th smallest and the r-th largest of the R resampled differences, r = ceil(R * tail) with
//   tail = ExpandedPercentileTail(k, level): Hesterberg's expanded percentile interval, which
//   widens the plain percentile interval (tail (1 - level) / 2) to undo its small-sample
//   narrowness: over 60 simulated tasks, plain 95% intervals of tool calls flag 5.3% (one run per
//   task) and 5.8% (two) of A/A comparisons, expanded ones 4.8% and 5.0% (metrics/test/
//   paired_test.cc). When R * tail < 1/2 the resamples cannot reach the tail (k <= 3 at
//   R = 10,000): the bounds are -infinity and +infinity. NaN when k < 2.
// - p_value: two-sided, the bootstrap test inverted from the same interval. With f the smaller of
//   the fractions of resamples <= 0 and >= 0 (at least 1 / (2R), at most 1/2),
//     p = 2 * T_{k-1}( Phi^-1(f) * sqrt((k - 1) / k) ),
//   T_{k-1} Student's t distribution function and Phi^-1 the normal quantile. So p < 1 - level
//   exactly when the interval excludes 0 (up to rounding in the last bit of the two formulas); for
//   large k, p is the plain 2f. p_is_bound marks f = 1 / (2R), no resample on the far side of 0:
//   p is then an upper bound, about 3e-4 at R = 10,000 and k = 60 (raise `resamples` for a finer
//   p, e.g. before a Holm adjustment over hundreds of tests). NaN when k < 2.
// - min_detectable: the smallest true |difference| that a two-sided test at level `alpha` would
//   detect with probability `power`, for this number of clusters and the noise seen here:
//     MDE = (t_{1-alpha/2, k-1} + t_{power, k-1}) * SE,
//   t_{q, k-1} Student's t quantiles (the usual power approximation of a one-sample t-test over
//   clusters). Observed differences below it are not evidence of equality: the data could not
//   have told. NaN ("cannot tell") when k < 2 or SE = 0 (every cluster's difference is the same,
//   so the data give no estimate of the noise). For binary success (SR) take the p-value of
//   ExactMcNemar and the discordance-based McNemarMinDetectable that goes with it; the interval
//   applies to every metric.
// With no pairs every value is NaN and the counts are 0.
struct PairedResult {
  int pairs = 0;     // N
  int clusters = 0;  // k
  double mean_a = kPairedNaN;
  double mean_b = kPairedNaN;
  double difference = kPairedNaN;
  double std_error = kPairedNaN;
  Interval interval;
  double p_value = kPairedNaN;
  bool p_is_bound = false;
  double min_detectable = kPairedNaN;
};

// Compares several metrics of the same variants. metrics[m] holds metric m's pairs; metrics may
// cover different pairs and clusters (a metric unknown for some episodes), but metrics with the
// same set of cluster ids share one set of drawn clusters (the usual case, and the fast one).
// Each metric's draws are those of a fresh Rng(options.seed), so a metric's result does not
// depend on the other metrics passed with it, nor on the order of its pairs (sums are taken in the
// order of cluster, a, b). Throws InputError naming metric, pair and value when a value is NaN or
// infinite, and on bad options. Cost: R * k draws per group of metrics sharing clusters, plus
// R * k * (M + 1) additions; 10,000 pairs of 7 metrics over the 20 slices of a comparison take
// about 1 s on one core (docs/performance.md). Single-threaded; no shared state. The draws are
// the same on every platform (core/rng.h); p_value, min_detectable and the interval's tail go
// through Boost.Math and the C library, which may differ in the last bit between platforms.
std::vector<PairedResult> ComparePaired(const std::vector<std::vector<PairedValue>>& metrics,
                                        const PairedOptions& options);

// Tail fraction of the expanded percentile interval for k clusters at coverage `level`:
//   Phi( -sqrt(k / (k - 1)) * t_{(1 + level) / 2, k-1} ),
// which tends to (1 - level) / 2 as k grows (0.0218 at k = 60, level 0.95). NaN when k < 2.
double ExpandedPercentileTail(int clusters, double level);

// The exact McNemar test for a binary metric (success): of the pairs whose outcomes differ,
// `only_a` succeeded for A alone and `only_b` for B alone. Under the null hypothesis each
// discordant pair is equally likely either way, so p is the two-sided exact binomial p-value of
// only_a among only_a + only_b at probability 1/2 (scipy.stats.binomtest's), min(1, 2 * P(X <=
// min(only_a, only_b))); 1 when no pair is discordant. It treats pairs as independent: repeats of
// one task are not clustered (valid under "A and B are interchangeable", the A/A null; with
// strongly task-dependent differences between variants prefer ComparePaired's p).
struct McNemarResult {
  int only_a = 0;
  int only_b = 0;
  double p_value = 1;
};
// Precondition (checked): both counts >= 0.
McNemarResult ExactMcNemar(int only_a_success, int only_b_success);

// The minimum detectable difference of success rates (a fraction, 0..1; x100 for percentage
// points) of the McNemar test over N = `pairs` pairs, `discordant` of them discordant (Connor
// 1987): with psi = discordant / N, the delta that solves
//   delta * sqrt(N) = z_{1-alpha/2} * sqrt(psi) + z_power * sqrt(psi - delta^2),
// i.e. the difference a two-sided test at `alpha` detects with probability `power` when the
// discordance rate stays psi. NaN ("cannot tell") when no pair is discordant, and when even
// delta = psi (every discordant pair one way) falls short of the power: too few discordant pairs
// to detect anything. Preconditions (checked): 0 <= discordant <= pairs, alpha in (0, 1), power
// in [0.5, 1).
double McNemarMinDetectable(int pairs, int discordant, double alpha, double power);

// Holm's step-down adjustment of a family of p-values, controlling the family-wise error rate: with
// the m p-values sorted ascending p_(1) <= ... <= p_(m), adjusted p_(i) = max over j <= i of
// min(1, (m - j + 1) p_(j)), returned in the input order. Monotone in the sorted order and capped
// at 1; reject at level alpha where the adjusted p < alpha. NaN entries (tests that could not be
// run) are left NaN and not counted in m. Preconditions (checked): other values in [0, 1].
std::vector<double> HolmAdjust(const std::vector<double>& p_values);

}  // namespace horti::metrics
