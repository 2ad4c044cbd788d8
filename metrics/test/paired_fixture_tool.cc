// Reads paired-statistics cases from a JSON file and prints our results as JSON, for
// paired_scipy_test.py to check against SciPy. Input:
//   {"compare": [{"name": S, "options": {"resamples": R, "level": L, "seed": S, "alpha": A,
//                 "power": P}, "metrics": [[[cluster, a, b], ...], ...]}, ...],
//    "mcnemar": [[only_a, only_b], ...], "mcnemar_mde": [[pairs, discordant, alpha, power], ...],
//    "holm": [[p, ...], ...], "tail": [[clusters, level], ...]}
// Non-finite numbers are written as the strings "nan", "inf" and "-inf" (JSON has none).

#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "metrics/paired.h"

namespace horti::metrics {
namespace {

using nlohmann::json;

json Number(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  return v;
}

json Numbers(const std::vector<double>& values) {
  json out = json::array();
  for (double v : values) out.push_back(Number(v));
  return out;
}

json Compare(const json& c) {
  PairedOptions options;
  const json& o = c.at("options");
  options.resamples = o.value("resamples", options.resamples);
  options.level = o.value("level", options.level);
  options.seed = o.value("seed", options.seed);
  options.alpha = o.value("alpha", options.alpha);
  options.power = o.value("power", options.power);
  std::vector<std::vector<PairedValue>> metrics;
  for (const json& m : c.at("metrics")) {
    std::vector<PairedValue>& pairs = metrics.emplace_back();
    for (const json& p : m) pairs.push_back({p.at(0).get<int>(), p.at(1), p.at(2)});
  }
  json results = json::array();
  for (const PairedResult& r : ComparePaired(metrics, options)) {
    results.push_back({{"pairs", r.pairs},
                       {"clusters", r.clusters},
                       {"mean_a", Number(r.mean_a)},
                       {"mean_b", Number(r.mean_b)},
                       {"difference", Number(r.difference)},
                       {"std_error", Number(r.std_error)},
                       {"lo", Number(r.interval.lo)},
                       {"hi", Number(r.interval.hi)},
                       {"p_value", Number(r.p_value)},
                       {"p_is_bound", r.p_is_bound},
                       {"min_detectable", Number(r.min_detectable)}});
  }
  return {{"name", c.at("name")}, {"results", results}};
}

json Run(const json& in) {
  json out;
  out["compare"] = json::array();
  for (const json& c : in.value("compare", json::array())) out["compare"].push_back(Compare(c));
  out["mcnemar"] = json::array();
  for (const json& m : in.value("mcnemar", json::array()))
    out["mcnemar"].push_back(Number(ExactMcNemar(m.at(0), m.at(1)).p_value));
  out["mcnemar_mde"] = json::array();
  for (const json& m : in.value("mcnemar_mde", json::array()))
    out["mcnemar_mde"].push_back(Number(McNemarMinDetectable(m.at(0), m.at(1), m.at(2), m.at(3))));
  out["holm"] = json::array();
  for (const json& h : in.value("holm", json::array())) {
    std::vector<double> p;
    for (const json& v : h) p.push_back(v.is_string() ? std::nan("") : v.get<double>());
    out["holm"].push_back(Numbers(HolmAdjust(p)));
  }
  out["tail"] = json::array();
  for (const json& t : in.value("tail", json::array()))
    out["tail"].push_back(Number(ExpandedPercentileTail(t.at(0), t.at(1))));
  return out;
}

}  // namespace
}  // namespace horti::metrics

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: paired_fixture_tool CASES.json\n");
    return 2;
  }
  std::ifstream file(argv[1]);
  if (!file) {
    std::fprintf(stderr, "paired_fixture_tool: cannot read %s\n", argv[1]);
    return 2;
  }
  try {
    std::cout << horti::metrics::Run(nlohmann::json::parse(file)).dump() << "\n";
  } catch (const std::exception& e) {
    std::fprintf(stderr, "paired_fixture_tool: %s\n", e.what());
    return 1;
  }
  return 0;
}
