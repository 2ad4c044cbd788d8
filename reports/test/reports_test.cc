#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "metrics/prices.h"
#include "reports/report.h"

namespace horti::reports {
namespace {

using store::EpisodeRow;

EpisodeRow Episode(int64_t id, const std::string& agent, const std::string& env,
                   const std::string& task, int category, bool success, double completion,
                   int tool_calls, double traveled_m) {
  EpisodeRow e;
  e.episode_id = id;
  e.agent = agent;
  e.model = agent == "vlm" ? "gpt-4.1" : "";
  e.env = env;
  e.task_id = task;
  e.category = category;
  e.mode = "robot_centric";
  e.map = "gt";
  e.success = success;
  e.completion = completion;
  e.tool_calls = tool_calls;
  e.traveled_m = traveled_m;
  e.termination = success ? Termination::kSuccess : Termination::kStepCap;
  return e;
}

// Two envs, the expert and a VLM on the same tasks.
std::vector<EpisodeRow> Fixture() {
  std::vector<EpisodeRow> rows = {
      Episode(1, "expert", "mono", "m0", 0, true, 1.0, 6, 4.0),
      Episode(2, "expert", "mono", "m1", 1, true, 1.0, 9, 5.0),
      Episode(3, "expert", "complex_poly", "c0", 0, true, 1.0, 7, 6.0),
      Episode(4, "vlm", "mono", "m0", 0, true, 1.0, 10, 8.0),          // SPL 4/8
      Episode(5, "vlm", "mono", "m1", 1, false, 0.5, 20, 9.0),         // failure
      Episode(6, "vlm", "complex_poly", "c0", 0, true, 1.0, 12, 6.0),  // SPL 1
      Episode(7, "vlm", "complex_poly", "c9", 0, true, 1.0, 14, 3.0),  // no reference
      Episode(8, "vlm", "complex_poly", "c0", 0, false, 0, 1, 0),      // infra error
  };
  rows[7].termination = Termination::kInfraError;
  rows[3].prompt_tokens = 400000;
  rows[3].completion_tokens = 50000;
  rows[3].total_tokens = 450000;
  return rows;
}

TEST(ReportsTest, TablesPerEnvPlusAllEnvs) {
  const std::vector<EpisodeRow> rows = Fixture();
  const std::vector<Table> tables = BuildReport(rows, rows, {});
  ASSERT_EQ(tables.size(), 3u);
  EXPECT_EQ(tables[0].caption, "Results, env complex_poly");
  EXPECT_EQ(tables[1].caption, "Results, env mono");
  EXPECT_EQ(tables[2].caption, "Results, all values of env");
  const Table& mono = tables[1];
  // Category 0: Expert, VLM; category 1: Expert, VLM; then averages and pooled rows.
  ASSERT_EQ(mono.rows.size(), 8u);
  EXPECT_EQ(mono.rows[0].operator_label, "Expert");
  EXPECT_EQ(mono.rows[1].operator_label, "Zero-Shot VLM");
  EXPECT_EQ(mono.rows[4].kind, RowKind::kCategoryAverage);
  EXPECT_EQ(mono.rows[6].kind, RowKind::kPooled);
  EXPECT_EQ(FormatCell(mono.rows[1], Column::kSpl, " ± "), "50.00");
  EXPECT_EQ(FormatCell(mono.rows[3], Column::kToolCalls, " ± "), "NA");
  EXPECT_EQ(FormatCell(mono.rows[3], Column::kCompletion, " ± "), "50.00 ± 0.00");
  // The VLM's average over categories: SR mean of 100 and 0; pooled over its two episodes: same.
  EXPECT_EQ(FormatCell(mono.rows[5], Column::kSuccessRate, " ± "), "50.00");
  EXPECT_EQ(FormatCell(mono.rows[5], Column::kToolCalls, " ± "), "10.00 ± 0.00");

  const Table& complex = tables[0];
  ASSERT_EQ(complex.rows.size(), 6u);  // one category, two operators
  const Row& vlm = complex.rows[1];
  EXPECT_EQ(vlm.stats.trials, 2) << "the infra error is not a trial";
  EXPECT_EQ(vlm.stats.excluded, 1);
  EXPECT_EQ(FormatCell(vlm, Column::kSpl, " ± "), "50.00");  // (1 + 0) / 2
  EXPECT_TRUE(complex.excluded);
  bool unreferenced = false, excluded = false;
  for (const std::string& note : complex.notes) {
    unreferenced = unreferenced ||
                   note.find("Zero-Shot VLM, Single Plant - Single Target: 1") != std::string::npos;
    excluded = excluded || note.find("infra_error, sim_error or cost_cap") != std::string::npos;
  }
  EXPECT_TRUE(unreferenced);
  EXPECT_TRUE(excluded);
}

TEST(ReportsTest, PaperSplReferenceComesFromHumans) {
  std::vector<EpisodeRow> rows = Fixture();
  rows[0].agent = "human";  // now a human ran m0
  ReportOptions options;
  options.spl_reference = metrics::SplReferenceRule::kPaper;
  options.split = metrics::Dimension::kAgent;
  const std::vector<Table> tables = BuildReport(rows, rows, options);
  ASSERT_EQ(tables.size(), 4u);  // expert, human, vlm, all
  EXPECT_EQ(tables[3].caption, "Results, all values of agent");
  const Table& all = tables[3];
  for (const Row& row : all.rows) {
    if (row.kind == RowKind::kCategory && row.category == 0 &&
        row.operator_label == "Zero-Shot VLM") {
      // m0 has its human reference (4 / 8); c0 and c9 have none.
      EXPECT_EQ(row.stats.spl_unreferenced, 2);
      EXPECT_EQ(FormatCell(row, Column::kSpl, " ± "), "16.67");
    }
  }
}

TEST(ReportsTest, VlmOnlyEpisodesTakeTheShippedReferencesAndSayWhere) {
  std::vector<EpisodeRow> rows;
  for (const EpisodeRow& e : Fixture()) {
    if (e.agent == "vlm" && e.env == "mono") rows.push_back(e);
  }
  for (EpisodeRow& e : rows) e.suite_hash = "mono-suite";
  // Without references: the successful row's SPL cannot be told.
  ReportOptions options;
  std::vector<Table> tables = BuildReport(rows, rows, options);
  ASSERT_EQ(tables.size(), 1u);
  const Row* c0 = nullptr;
  for (const Row& row : tables[0].rows) {
    if (row.kind == RowKind::kCategory && row.category == 0) c0 = &row;
  }
  ASSERT_NE(c0, nullptr);
  EXPECT_EQ(FormatCell(*c0, Column::kSpl, " ± "), "n/a");
  bool explained = false;
  for (const std::string& note : tables[0].notes) {
    explained = explained || note.rfind("SPL n/a:", 0) == 0;
  }
  EXPECT_TRUE(explained);
  EXPECT_NE(Render(tables, Format::kMarkdown).find("| n/a |"), std::string::npos);
  // With the suite's shipped references: real values, and the note names the file.
  metrics::ShippedReferences shipped;
  shipped.env = "mono";
  shipped.suite_hash = "mono-suite";
  shipped.lengths = {{"m0", 4.0}, {"m1", 5.0}};
  options.shipped_references = {shipped};
  tables = BuildReport(rows, rows, options);
  for (const Row& row : tables[0].rows) {
    if (row.kind == RowKind::kCategory && row.category == 0) {
      EXPECT_EQ(FormatCell(row, Column::kSpl, " ± "), "50.00");  // 4 m / 8 m
    }
  }
  EXPECT_NE(tables[0].notes[0].find("tasks/suites/mono.references.json 1"), std::string::npos)
      << tables[0].notes[0];
}

TEST(ReportsTest, ShortestSplReferenceIsEachEpisodesOwnAndNamed) {
  std::vector<EpisodeRow> rows = Fixture();
  rows[3].shortest_m = 2.0;  // vlm on m0 drove 8 m: 2 / 8
  rows[5].shortest_m = 6.0;  // vlm on c0 drove 6 m: 1
  // c9 (rows[6]) has no shortest path stored; the expert's own episodes have theirs.
  rows[0].shortest_m = 4.0;
  rows[1].shortest_m = 2.5;
  rows[2].shortest_m = 3.0;
  ReportOptions options;
  options.spl_reference = metrics::SplReferenceRule::kShortest;
  const std::vector<Table> tables = BuildReport(rows, rows, options);
  const Table& complex = tables[0];
  const Table& mono = tables[1];
  for (const Row& row : mono.rows) {
    if (row.kind != RowKind::kCategory || row.category != 0) continue;
    EXPECT_EQ(FormatCell(row, Column::kSpl, " ± "),
              row.operator_label == "Expert" ? "100.00" : "25.00");
  }
  for (const Row& row : complex.rows) {
    if (row.kind == RowKind::kCategory && row.operator_label == "Zero-Shot VLM") {
      EXPECT_EQ(row.stats.spl_unreferenced, 1);  // c9
      EXPECT_EQ(FormatCell(row, Column::kSpl, " ± "), "50.00");
    }
    if (row.kind == RowKind::kCategory && row.operator_label == "Expert") {
      EXPECT_EQ(FormatCell(row, Column::kSpl, " ± "), "50.00")
          << "3 / 6: the expert is measured too";
    }
  }
  // Every table says which reference its SPL used, first.
  for (const Table& t : tables) {
    ASSERT_FALSE(t.notes.empty());
    EXPECT_EQ(t.notes[0].find("SPL reference (shortest)"), 0u) << t.notes[0];
  }
  bool unreferenced = false;
  for (const std::string& note : complex.notes) {
    unreferenced = unreferenced || note.find("without a stored shortest path") != std::string::npos;
  }
  EXPECT_TRUE(unreferenced);
  // The default names the expert's.
  EXPECT_EQ(BuildReport(rows, rows, {})[0].notes[0].find("SPL reference (expert)"), 0u);
}

TEST(ReportsTest, OperatorsAreQualifiedByWhatVaries) {
  std::vector<EpisodeRow> rows = Fixture();
  rows[3].mode = "polar";
  rows[3].few_shot = true;
  std::vector<Table> tables = BuildReport(rows, rows, {});
  const Table& mono = tables[1];
  std::vector<std::string> labels;
  for (const Row& row : mono.rows) {
    if (row.kind == RowKind::kCategory) labels.push_back(row.operator_label);
  }
  EXPECT_EQ(labels,
            (std::vector<std::string>{"Expert (robot_centric)", "Few-Shot VLM (polar)",
                                      "Expert (robot_centric)", "Zero-Shot VLM (robot_centric)"}));
  // Two models: the model tells the VLM rows apart.
  rows[4].model = "gpt-4o";
  tables = BuildReport(rows, rows, {});
  labels.clear();
  for (const Row& row : tables[1].rows) {
    if (row.kind == RowKind::kCategory) labels.push_back(row.operator_label);
  }
  EXPECT_EQ(labels[3], "Zero-Shot VLM (gpt-4o, robot_centric)");
}

TEST(ReportsTest, RenderedFormats) {
  const std::vector<EpisodeRow> rows = Fixture();
  const metrics::PriceTable prices = metrics::DefaultPriceTable();
  ReportOptions options;
  options.prices = &prices;
  options.intervals = true;
  const std::vector<Table> tables = BuildReport(rows, rows, options);

  const std::string md = Render(tables, Format::kMarkdown);
  EXPECT_NE(
      md.find("### Results, env mono\n\n| Task Category | Operator | Number of Trials | Success "
              "Rate (%) | Number of Tool Calls | Task Completion Rate (%) | SPL |"),
      std::string::npos)
      << md;
  EXPECT_NE(md.find("| Single Plant - Single Target | Expert | 1 | 100.00 | 6.00 ± 0.00 | "
                    "100.00 ± 0.00 | 100.00 |"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("|  | Zero-Shot VLM | 1 | 100.00 | 10.00 ± 0.00 | 100.00 ± 0.00 | 50.00 |"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("Cost per Episode (USD)"), std::string::npos);
  // gpt-4.1: 0.4M input at $2 + 0.05M output at $8 = $1.20 for the one VLM episode on m0.
  EXPECT_NE(md.find("| 450000 | 1.2000 |"), std::string::npos) << md;
  EXPECT_NE(md.find("SR 95% CI"), std::string::npos);
  EXPECT_NE(md.find("[100.00, 100.00]"), std::string::npos);

  const std::string latex = Render(tables, Format::kLatex);
  EXPECT_NE(latex.find("\\caption{\\textbf{Results, env complex\\_poly}}"), std::string::npos)
      << latex;
  EXPECT_NE(latex.find("\\multirow{2}{*}{Single Plant - Single Target} & Expert & 1 & 100.00 & "
                       "7.00$\\pm$0.00"),
            std::string::npos)
      << latex;
  EXPECT_NE(latex.find("\\label{tab:env.mono}\n\\end{table*}"), std::string::npos);

  const std::string csv = Render(tables, Format::kCsv);
  EXPECT_EQ(csv.substr(0, csv.find('\n')),
            "table,task_category,operator,trials,excluded,successes,success_rate_pct,"
            "tool_calls_mean,tool_calls_std,tool_calls_all_mean,tool_calls_all_std,"
            "completion_pct_mean,completion_pct_std,spl_pct,spl_unreferenced,tokens_mean,cost_usd,"
            "sr_ci_lo,sr_ci_hi,tcr_ci_lo,tcr_ci_hi,spl_ci_lo,spl_ci_hi");
  EXPECT_NE(csv.find("\ntab:env.mono,Single Plant - Multiple Target,Zero-Shot VLM,1,0,0,0,,,20,0,"
                     "50,0,0,0,0,0,0,0,50,50,0,0\n"),
            std::string::npos)
      << csv;
  EXPECT_EQ(csv, Render(BuildReport(rows, rows, options), Format::kCsv)) << "deterministic";
}

}  // namespace
}  // namespace horti::reports
