#include "reports/compare.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/error.h"
#include "reports/chart.h"

namespace horti::reports {
namespace {

using store::EpisodeRow;

EpisodeRow Episode(int64_t id, const std::string& env, const std::string& task, int category,
                   bool success, int tool_calls, double traveled_m) {
  EpisodeRow e;
  e.episode_id = id;
  e.run_id = 1;
  e.agent = "vlm";
  e.model = "m";
  e.env = env;
  e.task_id = task;
  e.category = category;
  e.mode = "polar";
  e.map = "gt";
  e.success = success;
  e.completion = success ? 1.0 : 0.5;
  e.tool_calls = tool_calls;
  e.traveled_m = traveled_m;
  e.termination = success ? Termination::kSuccess : Termination::kStepCap;
  e.wall_s = 10;
  return e;
}

// 60 tasks over two envs and four categories; `success(i)` decides task i.
Variant MakeVariant(const std::string& name, int64_t run, const std::function<bool(int)>& success,
                    int extra_calls) {
  Variant v;
  v.name = name;
  for (int i = 0; i < 60; ++i) {
    EpisodeRow e =
        Episode(run * 1000 + i, i < 30 ? "mono" : "complex_poly", "t" + std::to_string(i), i % 4,
                success(i), 10 + extra_calls + i % 3, 5.0);
    e.run_id = run;
    v.episodes.push_back(e);
  }
  return v;
}

const MetricDifference& Metric(const Comparison& c, const std::string& slice, size_t candidate,
                               CompareMetric metric) {
  for (const SliceComparison& s : c.slices) {
    if (s.slice != slice || s.candidate != candidate) continue;
    for (const MetricDifference& d : s.metrics) {
      if (d.metric == metric) return d;
    }
  }
  throw std::runtime_error("no slice " + slice);
}

CompareOptions FastOptions() {
  CompareOptions o;
  o.paired.resamples = 2000;
  return o;
}

TEST(CompareTest, PairsByTaskAndFindsARealDifference) {
  const Variant good = MakeVariant(
      "good", 1, [](int i) { return i % 20 != 0; }, 0);  // 95%
  const Variant bad = MakeVariant(
      "bad", 2, [](int i) { return i % 5 < 3; }, 4);  // 60%
  const Comparison c = Compare({good, bad}, {}, FastOptions());
  const MetricDifference& sr = Metric(c, "all", 1, CompareMetric::kSuccess);
  ASSERT_TRUE(sr.available);
  EXPECT_EQ(sr.paired.pairs, 60);
  EXPECT_NEAR(sr.paired.mean_a, 95, 1e-9);
  EXPECT_NEAR(sr.paired.mean_b, 60, 1e-9);
  EXPECT_NEAR(sr.paired.difference, -35, 1e-9);
  EXPECT_LT(sr.paired.interval.hi, 0);
  ASSERT_TRUE(sr.mcnemar);
  EXPECT_LT(sr.p_value, 0.001);
  EXPECT_TRUE(sr.significant);
  const MetricDifference& calls = Metric(c, "all", 1, CompareMetric::kToolCalls);
  EXPECT_NEAR(calls.paired.difference, 4, 1e-9);
  EXPECT_TRUE(calls.significant) << "every task took four more calls";
  // Slices: all, both envs, four categories.
  EXPECT_EQ(c.slices.size(), 7u);
  EXPECT_EQ(Metric(c, "env mono", 1, CompareMetric::kSuccess).paired.pairs, 30);
  EXPECT_EQ(Metric(c, "category 2", 1, CompareMetric::kSuccess).paired.pairs, 15);
  // The leaderboard puts the better variant first.
  ASSERT_EQ(c.leaderboard.size(), 2u);
  EXPECT_EQ(c.leaderboard[0].variant, 0u);
  EXPECT_NEAR(c.leaderboard[1].stats.success_rate_pct, 60, 1e-9);
  // No tokens, no reference: said, not printed as 0.
  EXPECT_FALSE(Metric(c, "all", 1, CompareMetric::kTokens).available);
  EXPECT_FALSE(Metric(c, "all", 1, CompareMetric::kSpl).available);
}

TEST(CompareTest, TheSameVariantTwiceShowsNoDifference) {
  const Variant a = MakeVariant(
      "a", 1, [](int i) { return i % 3 != 0; }, 0);
  Variant b = a;
  b.name = "b";
  const Comparison c = Compare({a, b}, {}, FastOptions());
  for (const MetricDifference& d : c.slices[0].metrics) {
    if (!d.available) continue;
    EXPECT_DOUBLE_EQ(d.paired.difference, 0) << CompareMetricTitle(d.metric);
    EXPECT_FALSE(d.significant);
  }
}

TEST(CompareTest, WhatCannotBePairedIsListedNotCounted) {
  Variant a = MakeVariant(
      "a", 1, [](int) { return true; }, 0);
  Variant b = MakeVariant(
      "b", 2, [](int) { return true; }, 0);
  a.episodes.erase(a.episodes.begin());                  // t0 only in b
  b.episodes.pop_back();                                 // t59 only in a
  b.episodes[6].termination = Termination::kInfraError;  // t6: a harness fault on one side
  const Comparison c = Compare({a, b}, {}, FastOptions());
  EXPECT_EQ(Metric(c, "all", 1, CompareMetric::kSuccess).paired.pairs, 57);
  ASSERT_EQ(c.unpaired.size(), 1u);
  EXPECT_EQ(c.unpaired[0].only_candidate, std::vector<std::string>{"mono/t0#0/gt/polar"});
  EXPECT_EQ(c.unpaired[0].only_baseline, std::vector<std::string>{"complex_poly/t59#0/gt/polar"});
  EXPECT_EQ(c.unpaired[0].unscored, std::vector<std::string>{"mono/t6#0/gt/polar"});
  bool listed = false;
  for (const std::string& note : c.notes)
    listed = listed || note.find("mono/t6#0") != std::string::npos;
  EXPECT_TRUE(listed);
}

TEST(CompareTest, AVariantOfOneMapPairsWithAnotherMapOnTheSameTasks) {
  const Variant gt = MakeVariant(
      "gt", 1, [](int) { return true; }, 0);
  Variant noisy = MakeVariant(
      "noisy", 2, [](int i) { return i % 2 == 0; }, 0);
  for (EpisodeRow& e : noisy.episodes) e.map = "noisy";
  const Comparison c = Compare({gt, noisy}, {}, FastOptions());
  EXPECT_EQ(Metric(c, "all", 1, CompareMetric::kSuccess).paired.pairs, 60);
  EXPECT_NEAR(Metric(c, "all", 1, CompareMetric::kSuccess).paired.difference, -50, 1e-9);
}

TEST(CompareTest, TwoEpisodesOfOneKeyInAVariantAreAnError) {
  Variant a = MakeVariant(
      "a", 1, [](int) { return true; }, 0);
  const Variant b = MakeVariant(
      "b", 2, [](int) { return true; }, 0);
  EpisodeRow twice = a.episodes[0];
  twice.run_id = 7;
  a.episodes.push_back(twice);
  try {
    Compare({a, b}, {}, FastOptions());
    FAIL() << "accepted a duplicate";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("runs 1 and 7"), std::string::npos) << e.what();
  }
  EXPECT_THROW(Compare({a}, {}, FastOptions()), InputError);
}

TEST(CompareTest, HolmCorrectsOverTheCandidatesOfOneTable) {
  const Variant base = MakeVariant(
      "base", 1, [](int i) { return i % 4 != 0; }, 0);
  const Variant b = MakeVariant(
      "b", 2, [](int i) { return i % 4 != 0 && i % 7 != 0; }, 0);
  const Variant c3 = MakeVariant(
      "c", 3, [](int i) { return i % 2 == 0; }, 0);
  const Comparison c = Compare({base, b, c3}, {}, FastOptions());
  const MetricDifference& sb = Metric(c, "all", 1, CompareMetric::kSuccess);
  const MetricDifference& sc = Metric(c, "all", 2, CompareMetric::kSuccess);
  // Two tests: the smaller p doubles, the larger is at least its own and the smaller's adjusted.
  const double lo = std::min(sb.p_value, sc.p_value), hi = std::max(sb.p_value, sc.p_value);
  EXPECT_NEAR(std::min(sb.p_holm, sc.p_holm), std::min(1.0, 2 * lo), 1e-12);
  EXPECT_NEAR(std::max(sb.p_holm, sc.p_holm), std::max(std::min(1.0, 2 * lo), hi), 1e-12);
}

TEST(CompareTest, RendersEveryFormatTheSameWayTwice) {
  const Variant good = MakeVariant(
      "good", 1, [](int i) { return i % 20 != 0; }, 0);
  const Variant bad = MakeVariant(
      "bad", 2, [](int i) { return i % 5 < 3; }, 4);
  const Comparison c = Compare({good, bad}, {}, FastOptions());
  for (CompareFormat f : {CompareFormat::kMarkdown, CompareFormat::kLatex, CompareFormat::kCsv,
                          CompareFormat::kJson}) {
    EXPECT_EQ(RenderComparison(c, f), RenderComparison(Compare({good, bad}, {}, FastOptions()), f));
  }
  const std::string md = RenderComparison(c, CompareFormat::kMarkdown);
  EXPECT_NE(md.find("| bad | SR (%) | 60 | 95.00 | 60.00 | -35.00 * |"), std::string::npos) << md;
  const nlohmann::json j = nlohmann::json::parse(RenderComparison(c, CompareFormat::kJson));
  EXPECT_EQ(j["slices"][0]["metrics"]["sr"]["pairs"], 60);
  EXPECT_TRUE(j["slices"][0]["metrics"]["sr"]["significant"].get<bool>());
  EXPECT_FALSE(j["slices"][0]["metrics"]["spl"]["available"].get<bool>());
  const std::string csv = RenderComparison(c, CompareFormat::kCsv);
  EXPECT_EQ(csv.substr(0, csv.find(',')), "slice");
  EXPECT_NE(csv.find("all,good,bad,sr,1,60,"), std::string::npos) << csv;
}

TEST(CompareTest, TooFewTasksGiveUnboundedIntervalsInEveryFormat) {
  Variant a = MakeVariant(
      "a", 1, [](int) { return true; }, 0);
  Variant b = MakeVariant(
      "b", 2, [](int i) { return i % 2 == 0; }, 1);
  a.episodes.resize(2);
  b.episodes.resize(2);
  const Comparison c = Compare({a, b}, {}, FastOptions());
  const MetricDifference& calls = Metric(c, "all", 1, CompareMetric::kToolCalls);
  EXPECT_TRUE(std::isinf(calls.paired.interval.lo));
  EXPECT_NE(RenderComparison(c, CompareFormat::kCsv).find(",-inf,inf,"), std::string::npos);
  EXPECT_NE(RenderComparison(c, CompareFormat::kMarkdown).find("[-inf, +inf]"), std::string::npos);
  EXPECT_NO_THROW(nlohmann::json::parse(RenderComparison(c, CompareFormat::kJson)));
  EXPECT_NE(RenderComparison(c, CompareFormat::kLatex).find("inf"), std::string::npos);
}

TEST(CompareTest, ChartsArePngOrSvg) {
  EXPECT_EQ(ChartFormatForPath("a/b.png", "--chart"), ChartFormat::kPng);
  EXPECT_EQ(ChartFormatForPath("b.svg", "--chart"), ChartFormat::kSvg);
  EXPECT_THROW(ChartFormatForPath("b.jpg", "--chart"), InputError);
  if (!ChartsAvailable()) GTEST_SKIP() << "built without Cairo";
  const Variant good = MakeVariant(
      "good", 1, [](int i) { return i % 20 != 0; }, 0);
  const Variant bad = MakeVariant(
      "bad", 2, [](int i) { return i % 5 < 3; }, 4);
  const Comparison c = Compare({good, bad}, {}, FastOptions());
  const std::string png = ComparisonChart(c, ChartFormat::kPng);
  ASSERT_GT(png.size(), 1000u);
  EXPECT_EQ(png.substr(1, 3), "PNG");
  EXPECT_EQ(png, ComparisonChart(c, ChartFormat::kPng)) << "deterministic";
  const std::string svg = ComparisonChart(c, ChartFormat::kSvg);
  EXPECT_NE(svg.find("<svg"), std::string::npos);
}

}  // namespace
}  // namespace horti::reports
