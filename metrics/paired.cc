#include "metrics/paired.h"

#include <algorithm>
#include <boost/math/distributions/binomial.hpp>
#include <boost/math/distributions/normal.hpp>
#include <boost/math/distributions/students_t.hpp>
#include <cmath>
#include <map>
#include <span>
#include <string>

#include "core/error.h"
#include "core/rng.h"
#include "core/text_format.h"

namespace horti::metrics {
namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();

// One metric's pairs reduced to clusters, in ascending cluster id.
struct ClusterSums {
  std::vector<int> ids;
  std::vector<double> differences;  // d_c = sum of (b - a) over the cluster's pairs
  std::vector<double> counts;       // n_c
  double sum_a = 0;
  double sum_b = 0;
  double sum_difference = 0;
  int pairs = 0;
};

void CheckFinite(double value, int metric, size_t pair, const char* side) {
  if (std::isfinite(value)) return;
  throw InputError("paired statistics",
                   "metrics[" + std::to_string(metric) + "][" + std::to_string(pair) + "]." + side,
                   std::string("must be a finite number, got ") + (std::isnan(value) ? "nan"
                                                                   : value > 0       ? "inf"
                                                                                     : "-inf"));
}

// Sums in the order of (cluster, a, b), so that the sums, and everything after them, do not depend
// on the order the caller listed the pairs in.
ClusterSums SumClusters(const std::vector<PairedValue>& pairs, int metric) {
  for (size_t i = 0; i < pairs.size(); ++i) {
    CheckFinite(pairs[i].a, metric, i, "a");
    CheckFinite(pairs[i].b, metric, i, "b");
  }
  std::vector<PairedValue> sorted = pairs;
  std::stable_sort(sorted.begin(), sorted.end(), [](const PairedValue& x, const PairedValue& y) {
    if (x.cluster != y.cluster) return x.cluster < y.cluster;
    return x.a != y.a ? x.a < y.a : x.b < y.b;
  });
  ClusterSums out;
  out.pairs = static_cast<int>(sorted.size());
  for (const PairedValue& p : sorted) {
    if (out.ids.empty() || out.ids.back() != p.cluster) {
      out.ids.push_back(p.cluster);
      out.differences.push_back(0);
      out.counts.push_back(0);
    }
    out.differences.back() += p.b - p.a;
    out.counts.back() += 1;
    out.sum_a += p.a;
    out.sum_b += p.b;
    out.sum_difference += p.b - p.a;
  }
  return out;
}

// Uniform index in [0, k) from 64 random bits by a multiply-shift (Lemire): the same on every
// platform, without the division of Rng::UniformInt, which would dominate the draw.
inline size_t DrawIndex(Rng& rng, uint64_t k) {
  return static_cast<size_t>((static_cast<unsigned __int128>(rng.NextU64()) * k) >> 64);
}

// The metrics of one group share their cluster ids. Row c of `rows` holds cluster c's d_c of the
// group's M metrics side by side, then its n_c: once when every metric has the same counts (the
// usual case), else once per metric. A drawn cluster adds one contiguous row.
struct Group {
  std::vector<int> metrics;
  size_t clusters = 0;
  size_t stride = 0;  // M + 1 or 2M
  bool shared_counts = true;
  std::vector<double> rows;  // clusters x stride
};

Group MakeGroup(const std::vector<int>& metrics, const std::vector<ClusterSums>& sums) {
  Group g;
  g.metrics = metrics;
  g.clusters = sums[metrics[0]].ids.size();
  for (int m : metrics)
    g.shared_counts = g.shared_counts && sums[m].counts == sums[metrics[0]].counts;
  const size_t width = metrics.size();
  g.stride = g.shared_counts ? width + 1 : 2 * width;
  g.rows.resize(g.clusters * g.stride);
  for (size_t j = 0; j < width; ++j) {
    const ClusterSums& s = sums[metrics[j]];
    for (size_t c = 0; c < g.clusters; ++c) {
      double* row = &g.rows[c * g.stride];
      row[j] = s.differences[c];
      if (!g.shared_counts || j == 0) row[g.shared_counts ? width : width + j] = s.counts[c];
    }
  }
  return g;
}

// Resampled differences of the group's metrics: replicates[j * R + r] for the group's j-th metric.
std::vector<double> Resample(const Group& g, const PairedOptions& options) {
  const size_t width = g.metrics.size();
  const size_t resamples = static_cast<size_t>(options.resamples);
  std::vector<double> replicates(width * resamples);
  // Two sets of sums, for alternate draws: one set alone would chain every addition to the last.
  std::vector<double> even(g.stride), odd(g.stride);
  Rng rng(options.seed);
  for (size_t r = 0; r < resamples; ++r) {
    std::fill(even.begin(), even.end(), 0.0);
    std::fill(odd.begin(), odd.end(), 0.0);
    size_t i = 0;
    for (; i + 1 < g.clusters; i += 2) {
      const double* x = &g.rows[DrawIndex(rng, g.clusters) * g.stride];
      const double* y = &g.rows[DrawIndex(rng, g.clusters) * g.stride];
      for (size_t j = 0; j < g.stride; ++j) {
        even[j] += x[j];
        odd[j] += y[j];
      }
    }
    if (i < g.clusters) {
      const double* x = &g.rows[DrawIndex(rng, g.clusters) * g.stride];
      for (size_t j = 0; j < g.stride; ++j) even[j] += x[j];
    }
    for (size_t j = 0; j < g.stride; ++j) even[j] += odd[j];
    for (size_t j = 0; j < width; ++j)
      replicates[j * resamples + r] = even[j] / even[g.shared_counts ? width : width + j];
  }
  return replicates;
}

double StandardError(const ClusterSums& s, double difference) {
  const double k = static_cast<double>(s.ids.size());
  double squares = 0;
  for (size_t c = 0; c < s.ids.size(); ++c) {
    const double residual = s.differences[c] - difference * s.counts[c];
    squares += residual * residual;
  }
  return k / s.pairs * std::sqrt(squares / (k * (k - 1)));
}

double StudentQuantile(int degrees, double probability) {
  return boost::math::quantile(boost::math::students_t(degrees), probability);
}

// The percentile interval at tail fraction `tail` of `replicates` (reordered).
Interval PercentileInterval(std::span<double> replicates, double tail) {
  const auto begin = replicates.begin(), end = replicates.end();
  const size_t resamples = replicates.size();
  const double reach = tail * static_cast<double>(resamples);
  if (!(reach >= 0.5)) return {-kInfinity, kInfinity};
  const size_t rank = std::min(static_cast<size_t>(std::ceil(reach)), resamples);  // >= 1
  Interval out;
  std::nth_element(begin, begin + (rank - 1), end);
  out.lo = begin[rank - 1];
  std::nth_element(begin, begin + (resamples - rank), end);
  out.hi = begin[resamples - rank];
  return out;
}

// The bootstrap p-value inverted from the expanded percentile interval (see the header).
void BootstrapPValue(std::span<const double> replicates, int clusters, PairedResult* out) {
  const auto begin = replicates.begin(), end = replicates.end();
  const auto resamples = static_cast<double>(replicates.size());
  const auto at_most_zero =
      static_cast<double>(std::count_if(begin, end, [](double v) { return v <= 0; }));
  const auto at_least_zero =
      static_cast<double>(std::count_if(begin, end, [](double v) { return v >= 0; }));
  const double far_side = std::min(at_most_zero, at_least_zero);
  out->p_is_bound = far_side == 0;
  const double f = std::min(0.5, std::max(far_side, 0.5) / resamples);
  const double k = clusters;
  const double z = boost::math::quantile(boost::math::normal(), f) * std::sqrt((k - 1) / k);
  out->p_value = std::min(1.0, 2 * boost::math::cdf(boost::math::students_t(k - 1), z));
}

// The result of one metric from its sums and its resampled differences (empty when k < 2).
PairedResult Describe(const ClusterSums& s, std::span<double> replicates,
                      const PairedOptions& options) {
  PairedResult out;
  out.pairs = s.pairs;
  out.clusters = static_cast<int>(s.ids.size());
  if (s.pairs == 0) return out;
  out.mean_a = s.sum_a / s.pairs;
  out.mean_b = s.sum_b / s.pairs;
  out.difference = s.sum_difference / s.pairs;
  if (out.clusters < 2) return out;
  out.std_error = StandardError(s, out.difference);
  BootstrapPValue(replicates, out.clusters, &out);
  out.interval =
      PercentileInterval(replicates, ExpandedPercentileTail(out.clusters, options.level));
  if (out.std_error > 0) {
    const int degrees = out.clusters - 1;
    out.min_detectable = (StudentQuantile(degrees, 1 - options.alpha / 2) +
                          StudentQuantile(degrees, options.power)) *
                         out.std_error;
  }
  return out;
}

}  // namespace

void PairedOptions::Validate() const {
  const char* source = "paired statistics";
  if (resamples < 1)
    throw InputError(source, "resamples", "must be >= 1, got " + std::to_string(resamples));
  if (!(level > 0 && level < 1))
    throw InputError(source, "level", "must be in (0, 1), got " + FormatNumber(level));
  if (!(alpha > 0 && alpha < 1))
    throw InputError(source, "alpha", "must be in (0, 1), got " + FormatNumber(alpha));
  if (!(power >= 0.5 && power < 1))
    throw InputError(source, "power", "must be in [0.5, 1), got " + FormatNumber(power));
}

double ExpandedPercentileTail(int clusters, double level) {
  if (clusters < 2) return kPairedNaN;
  const double k = clusters;
  const double t = StudentQuantile(clusters - 1, (1 + level) / 2);
  return boost::math::cdf(boost::math::normal(), -std::sqrt(k / (k - 1)) * t);
}

std::vector<PairedResult> ComparePaired(const std::vector<std::vector<PairedValue>>& metrics,
                                        const PairedOptions& options) {
  options.Validate();
  std::vector<ClusterSums> sums;
  sums.reserve(metrics.size());
  for (size_t m = 0; m < metrics.size(); ++m)
    sums.push_back(SumClusters(metrics[m], static_cast<int>(m)));
  // Metrics with the same cluster ids share their draws; std::map keeps the groups in a fixed
  // order (the draws do not depend on it: each group starts a fresh Rng).
  std::map<std::vector<int>, std::vector<int>> by_clusters;
  for (size_t m = 0; m < sums.size(); ++m) by_clusters[sums[m].ids].push_back(static_cast<int>(m));
  std::vector<PairedResult> results(metrics.size());
  const size_t resamples = static_cast<size_t>(options.resamples);
  for (const auto& [ids, members] : by_clusters) {
    std::vector<double> replicates;
    if (ids.size() >= 2) replicates = Resample(MakeGroup(members, sums), options);
    for (size_t j = 0; j < members.size(); ++j) {
      const std::span<double> own =
          replicates.empty() ? std::span<double>()
                             : std::span<double>(replicates).subspan(j * resamples, resamples);
      results[members[j]] = Describe(sums[members[j]], own, options);
    }
  }
  return results;
}

McNemarResult ExactMcNemar(int only_a_success, int only_b_success) {
  HORTI_CHECK(only_a_success >= 0 && only_b_success >= 0, "McNemar counts must be >= 0");
  McNemarResult out;
  out.only_a = only_a_success;
  out.only_b = only_b_success;
  const int discordant = only_a_success + only_b_success;
  if (discordant == 0) return out;
  const boost::math::binomial binomial(discordant, 0.5);
  const double tail = boost::math::cdf(binomial, std::min(only_a_success, only_b_success));
  out.p_value = std::min(1.0, 2 * tail);
  return out;
}

double McNemarMinDetectable(int pairs, int discordant, double alpha, double power) {
  HORTI_CHECK(discordant >= 0 && discordant <= pairs, "need 0 <= discordant <= pairs");
  HORTI_CHECK(alpha > 0 && alpha < 1 && power >= 0.5 && power < 1, "bad alpha or power");
  const boost::math::normal normal;
  const double za = boost::math::quantile(normal, 1 - alpha / 2);
  const double zb = boost::math::quantile(normal, power);
  if (discordant == 0) return kPairedNaN;
  const double n = pairs;
  const double psi = discordant / n;
  // The excess of the left side over the right rises with delta; where it is still negative at
  // delta = psi, the largest difference psi allows, no difference reaches the power.
  const double excess_at_psi =
      psi * std::sqrt(n) - za * std::sqrt(psi) - zb * std::sqrt(psi - psi * psi);
  if (excess_at_psi < 0) return kPairedNaN;
  return std::sqrt(psi) * (za * std::sqrt(n) + zb * std::sqrt(n - za * za + zb * zb)) /
         (n + zb * zb);
}

std::vector<double> HolmAdjust(const std::vector<double>& p_values) {
  std::vector<size_t> order;
  for (size_t i = 0; i < p_values.size(); ++i) {
    if (std::isnan(p_values[i])) continue;
    HORTI_CHECK(p_values[i] >= 0 && p_values[i] <= 1, "p-values must be in [0, 1]");
    order.push_back(i);
  }
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t x, size_t y) { return p_values[x] < p_values[y]; });
  std::vector<double> adjusted(p_values.size(), kPairedNaN);
  const size_t m = order.size();
  double running = 0;
  for (size_t j = 0; j < m; ++j) {
    running = std::max(running, std::min(1.0, static_cast<double>(m - j) * p_values[order[j]]));
    adjusted[order[j]] = running;
  }
  return adjusted;
}

}  // namespace horti::metrics
