#include "metrics/statistics.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "core/rng.h"

namespace horti::metrics {

MeanStd ComputeMeanStd(const std::vector<double>& values) {
  MeanStd out;
  out.n = static_cast<int>(values.size());
  if (values.empty()) return out;
  double sum = 0;
  for (double v : values) sum += v;
  out.mean = sum / static_cast<double>(values.size());
  double squares = 0;
  for (double v : values) squares += (v - out.mean) * (v - out.mean);
  out.std = std::sqrt(squares / static_cast<double>(values.size()));
  return out;
}

std::vector<Interval> BootstrapMeanIntervals(const std::vector<std::vector<double>>& series,
                                             const BootstrapOptions& options) {
  HORTI_CHECK(!series.empty() && !series[0].empty(), "bootstrap needs at least one value");
  HORTI_CHECK(options.resamples > 0 && options.level > 0 && options.level < 1,
              "bad bootstrap options");
  const size_t n = series[0].size();
  for (const auto& s : series) HORTI_CHECK(s.size() == n, "bootstrap series of unequal length");
  Rng rng(options.seed);
  std::vector<std::vector<double>> means(series.size());
  for (auto& m : means) m.reserve(options.resamples);
  std::vector<int> draw(n);
  for (int r = 0; r < options.resamples; ++r) {
    for (size_t i = 0; i < n; ++i) draw[i] = rng.UniformInt(0, static_cast<int>(n) - 1);
    for (size_t k = 0; k < series.size(); ++k) {
      double sum = 0;
      for (int index : draw) sum += series[k][index];
      means[k].push_back(sum / static_cast<double>(n));
    }
  }
  const double tail = (1 - options.level) / 2;
  const auto rank = [&](double fraction) {
    const int r = static_cast<int>(std::ceil(fraction * options.resamples - 1e-9));
    return std::clamp(r, 1, options.resamples) - 1;
  };
  std::vector<Interval> intervals;
  for (auto& m : means) {
    std::sort(m.begin(), m.end());
    intervals.push_back({m[rank(tail)], m[rank(1 - tail)]});
  }
  return intervals;
}

}  // namespace horti::metrics
