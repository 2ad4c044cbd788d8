#pragma once

#include <cstdint>
#include <limits>
#include <vector>

namespace horti::metrics {

// Mean and standard deviation of a sample. `std` is the population standard deviation (divides by
// n, numpy's default): the one that reproduces the paper's ± columns (e.g. Table III's
// 10.24 ± 2.72 over 21 episodes; the sample deviation would give 2.79). Both are NaN when n = 0;
// std is 0 when n = 1.
struct MeanStd {
  double mean = std::numeric_limits<double>::quiet_NaN();
  double std = std::numeric_limits<double>::quiet_NaN();
  int n = 0;
};
MeanStd ComputeMeanStd(const std::vector<double>& values);

// A two-sided confidence interval.
struct Interval {
  double lo = std::numeric_limits<double>::quiet_NaN();
  double hi = std::numeric_limits<double>::quiet_NaN();
};

struct BootstrapOptions {
  int resamples = 2000;
  double level = 0.95;
  uint64_t seed = 1;
};

// Percentile-bootstrap intervals of the means of several per-episode series that share the same
// episodes (paired: every resample draws one set of episode indices, used for every series).
// series[k][i] is series k's value for episode i; all series have the same length n > 0. The
// bounds are the order statistics at ceil(R * (1 - level) / 2) and ceil(R * (1 + level) / 2)
// (1-based) of the R resampled means. Deterministic for a given seed.
std::vector<Interval> BootstrapMeanIntervals(const std::vector<std::vector<double>>& series,
                                             const BootstrapOptions& options);

}  // namespace horti::metrics
