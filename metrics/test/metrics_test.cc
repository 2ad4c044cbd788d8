#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "core/error.h"
#include "metrics/aggregate.h"
#include "metrics/prices.h"
#include "metrics/spl.h"
#include "metrics/statistics.h"

namespace horti::metrics {
namespace {

using store::EpisodeRow;

EpisodeRow Episode(const std::string& agent, const std::string& task, bool success,
                   double completion, int tool_calls, double traveled_m,
                   Termination termination = Termination::kSuccess) {
  EpisodeRow e;
  e.agent = agent;
  e.env = "mono";
  e.task_id = task;
  e.success = success;
  e.completion = completion;
  e.tool_calls = tool_calls;
  e.traveled_m = traveled_m;
  e.termination = success ? Termination::kSuccess : termination;
  return e;
}

TEST(StatisticsTest, PopulationStandardDeviation) {
  const MeanStd s = ComputeMeanStd({2, 4, 4, 4, 5, 5, 7, 9});
  EXPECT_EQ(s.n, 8);
  EXPECT_DOUBLE_EQ(s.mean, 5);
  EXPECT_DOUBLE_EQ(s.std, 2);  // the sample deviation would be 2.138
  EXPECT_DOUBLE_EQ(ComputeMeanStd({3}).std, 0);
  EXPECT_TRUE(std::isnan(ComputeMeanStd({}).mean));
}

TEST(StatisticsTest, BootstrapIsSeededAndBracketsTheMean) {
  std::vector<double> coin;
  for (int i = 0; i < 100; ++i) coin.push_back(i % 2 == 0 ? 100.0 : 0.0);
  const std::vector<double> constant(100, 42.0);
  BootstrapOptions options;
  const std::vector<Interval> a = BootstrapMeanIntervals({coin, constant}, options);
  const std::vector<Interval> b = BootstrapMeanIntervals({coin, constant}, options);
  ASSERT_EQ(a.size(), 2u);
  EXPECT_EQ(a[0].lo, b[0].lo);
  EXPECT_EQ(a[0].hi, b[0].hi);
  // The binomial 95% interval of 50 successes in 100 is about 40..60.
  EXPECT_GT(a[0].lo, 38);
  EXPECT_LT(a[0].lo, 45);
  EXPECT_GT(a[0].hi, 55);
  EXPECT_LT(a[0].hi, 62);
  EXPECT_DOUBLE_EQ(a[1].lo, 42);
  EXPECT_DOUBLE_EQ(a[1].hi, 42);
  // Another seed draws other resamples (visible on a series with many distinct values).
  std::vector<double> spread;
  for (int i = 0; i < 50; ++i) spread.push_back(std::sqrt(i * 7.1));
  const Interval first = BootstrapMeanIntervals({spread}, options)[0];
  options.seed = 2;
  const Interval second = BootstrapMeanIntervals({spread}, options)[0];
  EXPECT_TRUE(first.lo != second.lo || first.hi != second.hi);
}

TEST(SplTest, ReferenceIsTheFirstSuccessfulRunOfTheReferenceAgent) {
  const std::vector<EpisodeRow> rows = {
      Episode("expert", "a", false, 0.5, 3, 1.0, Termination::kStepCap),  // not successful
      Episode("expert", "a", true, 1, 5, 5.0),
      Episode("expert", "a", true, 1, 5, 2.0),  // not the first
      Episode("human", "b", true, 1, 5, 4.0),
      Episode("expert", "z", true, 1, 5, 0.0),  // length 0: no usable reference
  };
  const SplReference expert = SplReference::Build(rows, SplReferenceRule::kExpert);
  EXPECT_EQ(expert.Find("mono", "a"), 5.0);
  EXPECT_FALSE(expert.Find("mono", "b").has_value());
  EXPECT_FALSE(expert.Find("complex_poly", "a").has_value()) << "the env is part of the key";
  const SplReference paper = SplReference::Build(rows, SplReferenceRule::kPaper);
  EXPECT_EQ(paper.Find("mono", "b"), 4.0);
  EXPECT_FALSE(paper.Find("mono", "a").has_value());

  EXPECT_DOUBLE_EQ(*SplTerm(Episode("vlm", "a", true, 1, 9, 10.0), expert), 0.5);
  EXPECT_DOUBLE_EQ(*SplTerm(Episode("vlm", "a", true, 1, 9, 4.0), expert), 1.0)
      << "a path shorter than the reference scores 1";
  EXPECT_DOUBLE_EQ(*SplTerm(Episode("vlm", "a", false, 0.5, 9, 1.0), expert), 0.0);
  EXPECT_FALSE(SplTerm(Episode("vlm", "b", true, 1, 9, 1.0), expert).has_value());
  EXPECT_FALSE(SplTerm(Episode("vlm", "z", true, 1, 9, 0.0), expert).has_value());
}

TEST(SplTest, ShortestReferenceIsTheEpisodesOwn) {
  const SplReference shortest = SplReference::Build({}, SplReferenceRule::kShortest);
  EXPECT_EQ(shortest.rule(), SplReferenceRule::kShortest);
  EpisodeRow e = Episode("vlm", "a", true, 1, 9, 10.0);
  e.shortest_m = 4.0;
  EXPECT_DOUBLE_EQ(*SplTerm(e, shortest), 0.4);
  EpisodeRow same_task = Episode("vlm", "a", true, 1, 9, 3.0);
  same_task.shortest_m = 2.0;  // another start, another reference
  EXPECT_DOUBLE_EQ(*SplTerm(same_task, shortest), 2.0 / 3.0);
  // None stored (an import, an old database), or 0 (the start already reached every plant).
  EXPECT_FALSE(SplTerm(Episode("vlm", "a", true, 1, 9, 3.0), shortest).has_value());
  EpisodeRow at_start = Episode("vlm", "a", true, 1, 9, 0.0);
  at_start.shortest_m = 0.0;
  EXPECT_FALSE(SplTerm(at_start, shortest).has_value());
  // A failure scores 0 with or without a reference.
  EXPECT_DOUBLE_EQ(*SplTerm(Episode("vlm", "a", false, 0.5, 9, 1.0), shortest), 0.0);
  // The expert's path is no reference under this rule, and the episode's own is none under the
  // expert's.
  const SplReference expert =
      SplReference::Build({Episode("expert", "a", true, 1, 5, 5.0)}, SplReferenceRule::kExpert);
  EXPECT_DOUBLE_EQ(*SplTerm(e, expert), 0.5);
  EXPECT_EQ(ParseSplReferenceRule("shortest"), SplReferenceRule::kShortest);
  EXPECT_EQ(ParseSplReferenceRule("paper"), SplReferenceRule::kPaper);
  EXPECT_FALSE(ParseSplReferenceRule("human").has_value());
  EXPECT_STREQ(SplReferenceRuleName(SplReferenceRule::kShortest), "shortest");
}

// Five episodes worked by hand with the paper's formulas.
TEST(GroupStatsTest, HandComputedGroup) {
  SplReference reference = SplReference::Build(
      {Episode("expert", "a", true, 1, 4, 5.0), Episode("expert", "b", true, 1, 4, 4.0)},
      SplReferenceRule::kExpert);
  std::vector<EpisodeRow> rows = {
      Episode("vlm", "a", true, 1.0, 10, 5.0),   // SPL term 5 / 5 = 1
      Episode("vlm", "b", true, 1.0, 12, 10.0),  // 4 / 10 = 0.4
      Episode("vlm", "a", false, 0.5, 30, 3.0, Termination::kAllSkipped),
      Episode("vlm", "c", true, 1.0, 8, 4.0),  // no reference: counts 0, reported
      Episode("vlm", "a", false, 0.0, 2, 0.0, Termination::kInfraError),  // not a trial
  };
  rows[0].prompt_tokens = 1000000;
  rows[0].completion_tokens = 100000;
  rows[0].total_tokens = 1100000;
  rows[0].model = "gpt-4.1";
  const GroupStats g = ComputeGroupStats(rows, reference, {});
  EXPECT_EQ(g.trials, 4);
  EXPECT_EQ(g.excluded, 1);
  EXPECT_EQ(g.successes, 3);
  EXPECT_DOUBLE_EQ(g.success_rate_pct, 75);
  EXPECT_DOUBLE_EQ(g.completion_pct.mean, 87.5);
  EXPECT_NEAR(g.completion_pct.std, std::sqrt(468.75), 1e-12);  // population deviation
  EXPECT_DOUBLE_EQ(g.spl_pct, 35);                              // 100 * (1 + 0.4 + 0 + 0) / 4
  EXPECT_EQ(g.spl_unreferenced, 1);
  EXPECT_DOUBLE_EQ(g.tool_calls_successful.mean, 10);  // successful episodes only: 10, 12, 8
  EXPECT_NEAR(g.tool_calls_successful.std, std::sqrt(8.0 / 3.0), 1e-12);
  EXPECT_DOUBLE_EQ(g.tool_calls_all.mean, 15);
  EXPECT_NEAR(g.tool_calls_all.std, std::sqrt(77.0), 1e-12);
  EXPECT_DOUBLE_EQ(g.total_tokens.mean, 275000);
  EXPECT_FALSE(g.cost_usd.has_value()) << "no price table";
  EXPECT_FALSE(g.intervals.has_value());

  const PriceTable prices = DefaultPriceTable();
  StatsOptions options;
  options.prices = &prices;
  options.bootstrap = true;
  const GroupStats priced = ComputeGroupStats(rows, reference, options);
  ASSERT_TRUE(priced.cost_usd.has_value());
  // gpt-4.1: 1M input tokens at $2 + 0.1M output at $8 = $2.80 over 4 trials.
  EXPECT_NEAR(*priced.cost_usd, 2.8 / 4, 1e-12);
  ASSERT_TRUE(priced.intervals.has_value());
  EXPECT_LE(priced.intervals->success_rate_pct.lo, 75);
  EXPECT_GE(priced.intervals->success_rate_pct.hi, 75);
  EXPECT_GE(priced.intervals->spl_pct.lo, 0);
  EXPECT_LE(priced.intervals->spl_pct.hi, 100);
}

TEST(SplReferenceTest, ShippedReferencesServeTasksTheDatabaseHasNoExpertRunOf) {
  ShippedReferences shipped;
  shipped.env = "mono";
  shipped.suite_hash = "suite-1";
  shipped.lengths = {{"a", 9.0}, {"b", 2.0}};
  // The database's own expert run of "a" wins over the shipped one.
  const SplReference reference = SplReference::Build({Episode("expert", "a", true, 1, 4, 5.0)},
                                                     SplReferenceRule::kExpert, {shipped});
  EpisodeRow a = Episode("vlm", "a", true, 1, 8, 5.0);
  EpisodeRow b = Episode("vlm", "b", true, 1, 8, 4.0);
  EpisodeRow c = Episode("vlm", "c", true, 1, 8, 4.0);
  for (EpisodeRow* e : {&a, &b, &c}) e->suite_hash = "suite-1";
  EXPECT_EQ(reference.For(a), 5.0);
  EXPECT_EQ(reference.SourceOf(a), ReferenceSource::kDatabase);
  EXPECT_EQ(reference.For(b), 2.0);
  EXPECT_EQ(reference.SourceOf(b), ReferenceSource::kShipped);
  EXPECT_FALSE(reference.For(c));
  EXPECT_EQ(reference.SourceOf(c), ReferenceSource::kNone);
  // Another suite's task "b" is another task: no shipped reference.
  EpisodeRow other = b;
  other.suite_hash = "suite-2";
  EXPECT_FALSE(reference.For(other));
  other.env = "simple_poly";
  other.suite_hash = "suite-1";
  EXPECT_FALSE(reference.For(other));
  // Other rules ignore shipped references.
  EXPECT_FALSE(SplReference::Build({}, SplReferenceRule::kPaper, {shipped}).For(b));
  const GroupStats g = ComputeGroupStats({a, b}, reference, {});
  EXPECT_DOUBLE_EQ(g.spl_pct, 100 * (1.0 + 2.0 / 4.0) / 2);
  EXPECT_FALSE(g.spl_na);
}

TEST(SplReferenceTest, SuccessesWithoutAnyReferenceMakeSplUnknownNotZero) {
  const std::vector<EpisodeRow> rows = {Episode("vlm", "a", true, 1, 8, 5.0),
                                        Episode("vlm", "b", false, 0.5, 8, 5.0)};
  const GroupStats none = ComputeGroupStats(rows, SplReference(), {});
  EXPECT_TRUE(none.spl_na);
  EXPECT_EQ(none.spl_unreferenced, 1);
  // Without successes SPL is 0 and known; with one referenced success it is known too.
  EXPECT_FALSE(ComputeGroupStats({rows[1]}, SplReference(), {}).spl_na);
  const SplReference partial =
      SplReference::Build({Episode("expert", "a", true, 1, 4, 5.0)}, SplReferenceRule::kExpert);
  EXPECT_FALSE(
      ComputeGroupStats({rows[0], Episode("vlm", "c", true, 1, 8, 5.0)}, partial, {}).spl_na);
  // The category average is n/a when a category is.
  GroupStats known;
  known.trials = 1;
  EXPECT_TRUE(AverageOverCategories({known, none}).spl_na);
  EXPECT_FALSE(AverageOverCategories({known, known}).spl_na);
}

TEST(GroupStatsTest, NoSuccessesMeansNoToolCallMean) {
  const GroupStats g = ComputeGroupStats(
      {Episode("vlm", "a", false, 0.25, 40, 9.0, Termination::kStepCap)}, SplReference(), {});
  EXPECT_EQ(g.trials, 1);
  EXPECT_EQ(g.tool_calls_successful.n, 0);
  EXPECT_TRUE(std::isnan(g.tool_calls_successful.mean));  // printed "NA"
  EXPECT_DOUBLE_EQ(g.spl_pct, 0);
  EXPECT_EQ(g.spl_unreferenced, 0) << "a failure needs no reference";
}

// Table II's zero-shot VLM "Average Over All Categories" row from its category rows.
TEST(GroupStatsTest, AverageOverCategoriesAsThePaper) {
  auto category = [](int trials, double sr, double tc, double tc_std, double tcr, double tcr_std,
                     double spl) {
    GroupStats g;
    g.trials = trials;
    g.success_rate_pct = sr;
    g.tool_calls_successful = {tc, tc_std, 1};
    g.completion_pct = {tcr, tcr_std, trials};
    g.spl_pct = spl;
    return g;
  };
  const GroupStats average = AverageOverCategories({
      category(60, 86.67, 11.33, 3.04, 96.72, 11.24, 60.84),
      category(57, 68.42, 18.38, 5.28, 88.33, 20.97, 47.64),
      category(38, 42.11, 33.44, 7.79, 85.05, 15.12, 28.63),
      category(32, 9.38, 43.33, 9.29, 76.19, 17.04, 5.87),
  });
  EXPECT_EQ(average.trials, 187);
  EXPECT_NEAR(average.success_rate_pct, 51.645, 1e-9);  // printed 51.64
  EXPECT_NEAR(average.tool_calls_successful.mean, 26.62, 1e-9);
  EXPECT_NEAR(average.tool_calls_successful.std, 6.35, 1e-9);
  EXPECT_NEAR(average.completion_pct.mean, 86.5725, 1e-9);
  EXPECT_NEAR(average.completion_pct.std, 16.0925, 1e-9);
  EXPECT_NEAR(average.spl_pct, 35.745, 1e-9);

  // A category without successes ("NA") is left out of the tool-call average (Table VI's few-shot
  // row: 13.28 = mean of 9.80 and 16.75).
  GroupStats none = category(7, 0, 0, 0, 57.29, 25.0, 0);
  none.tool_calls_successful = {};
  const GroupStats few_shot =
      AverageOverCategories({category(7, 71.43, 9.80, 0.98, 78.57, 36.42, 55.71),
                             category(7, 57.14, 16.75, 0.83, 67.86, 43.74, 48.68), none, none});
  EXPECT_NEAR(few_shot.tool_calls_successful.mean, 13.275, 1e-9);
  EXPECT_NEAR(few_shot.tool_calls_successful.std, 0.905, 1e-9);
  EXPECT_NEAR(few_shot.success_rate_pct, 32.1425, 1e-9);
}

TEST(PricesTest, DefaultTableAndStrictKeys) {
  const PriceTable table = DefaultPriceTable();
  ASSERT_EQ(table.models.count("gpt-4.1"), 1u);
  EXPECT_DOUBLE_EQ(table.models.at("gpt-4.1").input_usd_per_mtok, 2.0);
  auto error = [](const std::string& yaml) {
    try {
      ParsePriceTable(yaml, "prices.yaml");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_EQ(error("version: 1\nmodels: {m: {input_per_mtok: 1, output_per_mtok: 2}}\n"), "");
  EXPECT_EQ(error("version: 1\nmodels: {}\ncolour: red\n"),
            "prices.yaml: colour: unknown key (known: as_of, currency, models, version) (line 3)");
  EXPECT_EQ(error("version: 2\nmodels: {}\n"),
            "prices.yaml: version: unsupported version '2' (this build reads version 1) (line 1)");
  EXPECT_EQ(error("version: 1\nmodels: {m: {input_per_mtok: 1, output: 2}}\n"),
            "prices.yaml: models.m.output: unknown key (known: input_per_mtok, output_per_mtok) "
            "(line 2)");
  EXPECT_EQ(error("version: 1\nmodels: {m: {input_per_mtok: -1, output_per_mtok: 2}}\n"),
            "prices.yaml: models.m.input_per_mtok: must be >= 0, got -1 (line 2)");
  EXPECT_EQ(error("version: 1\nmodels: {m: {input_per_mtok: 1}}\n"),
            "prices.yaml: models.m.output_per_mtok: missing required key (line 2)");
  EXPECT_EQ(error("models: {}\n"), "prices.yaml: version: missing required key (line 1)");
  EXPECT_EQ(error("version: 1\nmodels: {m: {input_per_mtok: wide, output_per_mtok: 2}}\n"),
            "prices.yaml: models.m.input_per_mtok: must be a number, got 'wide' (line 2)");

  EpisodeRow e = Episode("vlm", "a", true, 1, 5, 1);
  e.model = "gpt-4.1";
  e.prompt_tokens = 500000;
  e.completion_tokens = 0;
  e.total_tokens = 500000;
  EXPECT_DOUBLE_EQ(*EpisodeCostUsd(e, table), 1.0);
  e.total_tokens = 600000;  // only a total is known for part of it
  EXPECT_FALSE(EpisodeCostUsd(e, table).has_value());
  e.model = "unknown-model";
  EXPECT_FALSE(EpisodeCostUsd(e, table).has_value());
  e.model = "";
  EXPECT_DOUBLE_EQ(*EpisodeCostUsd(e, table), 0.0);
}

TEST(DimensionTest, NamesRoundTrip) {
  for (const char* name :
       {"category", "env", "agent", "model", "prompt", "mode", "map", "few_shot"}) {
    ASSERT_TRUE(ParseDimension(name).has_value()) << name;
    EXPECT_STREQ(DimensionName(*ParseDimension(name)), name);
  }
  EXPECT_FALSE(ParseDimension("colour").has_value());
  EXPECT_STREQ(CategoryName(2), "Multiple Plant - Single Target");
}

}  // namespace
}  // namespace horti::metrics
