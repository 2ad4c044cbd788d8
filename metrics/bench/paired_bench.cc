// The cost of ComparePaired at the sizes a comparison of two variants has: 10,000 paired episodes,
// seven metrics (SR, TCR, SPL, tool calls, tokens, cost, wall time), and the slices a comparison
// prints (overall, 4 categories, 3 envs, 12 category x env). Run:
//   build/metrics/paired_bench [--benchmark_filter=...]

#include <benchmark/benchmark.h>

#include <vector>

#include "core/rng.h"
#include "metrics/paired.h"

namespace horti::metrics {
namespace {

constexpr int kMetrics = 7;

struct Episodes {
  std::vector<int> category, env;
  std::vector<std::vector<PairedValue>> metrics;  // [metric][pair]
};

// `pairs` paired episodes, `repeats` per task; the task decides category and env.
Episodes MakeEpisodes(int pairs, int repeats) {
  Rng rng(42);
  Episodes e;
  e.metrics.resize(kMetrics);
  for (int i = 0; i < pairs; ++i) {
    const int task = i / repeats;
    e.category.push_back(task % 4);
    e.env.push_back((task / 4) % 3);
    e.metrics[0].push_back({task, rng.Bernoulli(0.6) ? 1.0 : 0.0, rng.Bernoulli(0.7) ? 1.0 : 0.0});
    for (int m = 1; m < kMetrics; ++m) {
      const double a = rng.Uniform(0, 40);
      e.metrics[m].push_back({task, a, a + rng.Normal()});
    }
  }
  return e;
}

std::vector<std::vector<PairedValue>> Slice(const Episodes& e, int category, int env) {
  std::vector<std::vector<PairedValue>> out(kMetrics);
  for (size_t i = 0; i < e.category.size(); ++i) {
    if (category >= 0 && e.category[i] != category) continue;
    if (env >= 0 && e.env[i] != env) continue;
    for (int m = 0; m < kMetrics; ++m) out[m].push_back(e.metrics[m][i]);
  }
  return out;
}

// One call: every metric over every pair.
void BM_ComparePaired(benchmark::State& state) {
  const Episodes e =
      MakeEpisodes(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  PairedOptions options;
  for (auto _ : state) benchmark::DoNotOptimize(ComparePaired(e.metrics, options));
  state.counters["clusters"] = static_cast<double>(state.range(0) / state.range(1));
}
BENCHMARK(BM_ComparePaired)
    ->ArgNames({"pairs", "repeats"})
    ->Args({1000, 1})
    ->Args({10000, 1})
    ->Args({10000, 2})
    ->Unit(benchmark::kMillisecond);

// A whole comparison: the 20 slices of 10,000 pairs, 7 metrics each (slicing not timed).
void BM_CompareSlices(benchmark::State& state) {
  const Episodes e = MakeEpisodes(10000, static_cast<int>(state.range(0)));
  std::vector<std::vector<std::vector<PairedValue>>> slices = {Slice(e, -1, -1)};
  for (int c = 0; c < 4; ++c) slices.push_back(Slice(e, c, -1));
  for (int v = 0; v < 3; ++v) slices.push_back(Slice(e, -1, v));
  for (int c = 0; c < 4; ++c) {
    for (int v = 0; v < 3; ++v) slices.push_back(Slice(e, c, v));
  }
  PairedOptions options;
  for (auto _ : state) {
    for (const auto& s : slices) benchmark::DoNotOptimize(ComparePaired(s, options));
  }
  state.counters["slices"] = static_cast<double>(slices.size());
}
BENCHMARK(BM_CompareSlices)->ArgNames({"repeats"})->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);

// Metrics that do not share their clusters (one of them unknown for a tenth of the tasks) draw
// twice: the cost of a second group.
void BM_ComparePairedTwoGroups(benchmark::State& state) {
  Episodes e = MakeEpisodes(10000, 1);
  std::vector<PairedValue>& cost = e.metrics.back();
  std::vector<PairedValue> known;
  for (const PairedValue& p : cost) {
    if (p.cluster % 10 != 0) known.push_back(p);
  }
  cost = known;
  PairedOptions options;
  for (auto _ : state) benchmark::DoNotOptimize(ComparePaired(e.metrics, options));
}
BENCHMARK(BM_ComparePairedTwoGroups)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace horti::metrics
