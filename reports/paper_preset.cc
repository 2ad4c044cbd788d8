// The paper's simulation tables (Tables II-VII of the paper's text), recomputed from the database.

#include <algorithm>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "core/vocabulary.h"
#include "reports/internal/builder.h"
#include "reports/report.h"

namespace horti::reports {
namespace {

using store::EpisodeRow;

struct PaperTable {
  const char* caption;
  const char* label;
  std::function<bool(const EpisodeRow&)> selects;
  bool category_average;
};

bool MainStudy(const EpisodeRow& e) {
  return e.map == ToString(MapKind::kGroundTruth) && !e.few_shot;
}

std::vector<PaperTable> PaperTables() {
  return {
      {"Main Results Across All Environments", "tab:main.results", MainStudy, true},
      {"Main Results Complex Polyculture Environment", "tab:complex.polyculture",
       [](const EpisodeRow& e) { return MainStudy(e) && e.env == "complex_poly"; }, false},
      {"Main Results Simple Polyculture Environment", "tab:simple.polyculture",
       [](const EpisodeRow& e) { return MainStudy(e) && e.env == "simple_poly"; }, false},
      {"Main Results Monoculture Environment", "tab:monoculture.results",
       [](const EpisodeRow& e) { return MainStudy(e) && e.env == "mono"; }, false},
      {"Noisy Map Study Results (Complex Polyculture Environment, Noisy Map, Polar Actions)",
       "tab:ablation.polar.actions",
       [](const EpisodeRow& e) {
         return e.env == "complex_poly" && e.map == ToString(MapKind::kNoisy) &&
                e.mode == ToString(Mode::kPolar);
       },
       true},
      {"Noisy Map Study Results (Complex Polyculture Environment, Noisy Map, Robot-Centric Map)",
       "tab:ablation.robotcentric",
       [](const EpisodeRow& e) {
         return e.env == "complex_poly" && e.map == ToString(MapKind::kNoisy) &&
                e.mode == ToString(Mode::kRobotCentric);
       },
       true},
  };
}

// A cell where the authors' released data give another number than the paper prints, with the
// reason found. A note is printed only while the computed cell still differs from `paper`.
struct KnownDeviation {
  const char* label;
  int category;  // -1: the "Average Over All Categories" row
  const char* operator_label;
  Column column;
  const char* paper;  // the paper's cell, with " ± "
  const char* reason;
};

constexpr const char* kTypoReason =
    "a typo in the paper: its own average row (97.14 = mean of 96.27, 97.67, 98.58 and 96.06) "
    "uses 96.06, the value of the released data.";
constexpr const char* kPolarReason =
    "the released vlm_tasks_summary.yaml records task 20250922_131528's two polar-action runs "
    "(zero-shot and few-shot) with completeness_score 0 and reset_cause 1, where the paper counts "
    "both complete (6 of 7 successes with 11 and 13 tool calls); the average rows follow from the "
    "category rows.";
constexpr const char* kPolarRoundingReason =
    "as above; besides, the paper's 35.72 is the mean of its rounded cells (85.71, 42.86, 14.29, "
    "0.00) rounded half up: the unrounded mean of its values is 35.71.";

constexpr const char* kAverageRoundingReason =
    "the paper's averages were taken from its rounded cells, and no single rule (the mean of the "
    "unrounded values, printed here; the mean of the rounded cells; the same rounded half up) "
    "reproduces all of its average rows: each rule misses four or five of them by 0.01.";

const std::vector<KnownDeviation>& KnownDeviations() {
  static const std::vector<KnownDeviation> deviations = {
      {"tab:main.results", 3, "Human", Column::kCompletion, "90.06 ± 17.16", kTypoReason},
      {"tab:main.results", -1, "Human", Column::kToolCalls, "19.91 ± 4.38", kAverageRoundingReason},
      {"tab:main.results", -1, "Human", Column::kCompletion, "97.14 ± 11.67",
       kAverageRoundingReason},
      {"tab:ablation.robotcentric", -1, "Human", Column::kToolCalls, "23.08 ± 3.48",
       kAverageRoundingReason},
      {"tab:ablation.robotcentric", -1, "Zero-Shot VLM", Column::kSpl, "30.28",
       kAverageRoundingReason},
      {"tab:ablation.polar.actions", 0, "Zero-Shot VLM", Column::kSuccessRate, "85.71",
       kPolarReason},
      {"tab:ablation.polar.actions", 0, "Zero-Shot VLM", Column::kToolCalls, "10.17 ± 1.46",
       kPolarReason},
      {"tab:ablation.polar.actions", 0, "Zero-Shot VLM", Column::kCompletion, "85.71 ± 34.99",
       kPolarReason},
      {"tab:ablation.polar.actions", 0, "Zero-Shot VLM", Column::kSpl, "83.90", kPolarReason},
      {"tab:ablation.polar.actions", 0, "Few-Shot VLM", Column::kSuccessRate, "85.71",
       kPolarReason},
      {"tab:ablation.polar.actions", 0, "Few-Shot VLM", Column::kToolCalls, "10.17 ± 1.34",
       kPolarReason},
      {"tab:ablation.polar.actions", 0, "Few-Shot VLM", Column::kCompletion, "85.71 ± 34.99",
       kPolarReason},
      {"tab:ablation.polar.actions", 0, "Few-Shot VLM", Column::kSpl, "79.30", kPolarReason},
      {"tab:ablation.polar.actions", -1, "Zero-Shot VLM", Column::kSuccessRate, "46.43",
       kPolarReason},
      {"tab:ablation.polar.actions", -1, "Zero-Shot VLM", Column::kToolCalls, "25.04 ± 4.78",
       kPolarReason},
      {"tab:ablation.polar.actions", -1, "Zero-Shot VLM", Column::kCompletion, "68.07 ± 31.64",
       kPolarReason},
      {"tab:ablation.polar.actions", -1, "Zero-Shot VLM", Column::kSpl, "41.03", kPolarReason},
      {"tab:ablation.polar.actions", -1, "Few-Shot VLM", Column::kSuccessRate, "35.72",
       kPolarRoundingReason},
      {"tab:ablation.polar.actions", -1, "Few-Shot VLM", Column::kToolCalls, "20.06 ± 1.26",
       kPolarReason},
      {"tab:ablation.polar.actions", -1, "Few-Shot VLM", Column::kCompletion, "64.75 ± 31.94",
       kPolarReason},
      {"tab:ablation.polar.actions", -1, "Few-Shot VLM", Column::kSpl, "33.79", kPolarReason},
  };
  return deviations;
}

const char* ColumnTitle(Column column) {
  switch (column) {
    case Column::kTrials:
      return "Number of Trials";
    case Column::kSuccessRate:
      return "Success Rate (%)";
    case Column::kToolCalls:
      return "Number of Tool Calls";
    case Column::kCompletion:
      return "Task Completion Rate (%)";
    case Column::kSpl:
      return "SPL";
  }
  return "";
}

const Row* FindRow(const Table& table, int category, const std::string& operator_label) {
  for (const Row& row : table.rows) {
    const bool kind_matches = category < 0
                                  ? row.kind == RowKind::kCategoryAverage
                                  : row.kind == RowKind::kCategory && row.category == category;
    if (kind_matches && row.operator_label == operator_label) return &row;
  }
  return nullptr;
}

// One note per reason, listing the cells that still differ.
void AddDeviationNotes(Table& table) {
  std::vector<std::string> reasons;
  std::map<std::string, std::string> cells_by_reason;
  for (const KnownDeviation& d : KnownDeviations()) {
    if (table.label != d.label) continue;
    const Row* row = FindRow(table, d.category, d.operator_label);
    if (row == nullptr) continue;
    const std::string ours = FormatCell(*row, d.column, " ± ");
    if (ours == d.paper) continue;
    std::string& cells = cells_by_reason[d.reason];
    if (cells.empty()) reasons.push_back(d.reason);
    cells += std::string(cells.empty() ? "" : "; ") + d.operator_label + " / " +
             (d.category < 0 ? "Average Over All Categories" : metrics::CategoryName(d.category)) +
             " / " + ColumnTitle(d.column) + ": the paper prints " + d.paper + ", the data give " +
             ours;
  }
  for (const std::string& reason : reasons) {
    table.notes.push_back("Differs from the paper: " + cells_by_reason[reason] +
                          ". Reason: " + reason);
  }
}

}  // namespace

std::vector<Table> BuildPaperReport(const std::vector<EpisodeRow>& episodes,
                                    const ReportOptions& options) {
  ReportOptions paper_options = options;
  paper_options.spl_reference = metrics::SplReferenceRule::kPaper;
  paper_options.intervals = false;
  paper_options.prices = nullptr;
  std::vector<Table> tables;
  std::vector<bool> used(episodes.size(), false);
  for (const PaperTable& t : PaperTables()) {
    std::vector<EpisodeRow> rows;
    for (size_t i = 0; i < episodes.size(); ++i) {
      if (!t.selects(episodes[i])) continue;
      rows.push_back(episodes[i]);
      used[i] = true;
    }
    internal::TableSpec spec;
    spec.caption = t.caption;
    spec.label = t.label;
    spec.qualify_operators = false;
    spec.category_average = t.category_average;
    spec.pooled = false;
    spec.extra_columns = false;
    // The paper's reference operator is a person. A table without human runs (a sweep's, where
    // the expert stands in for the operators) takes the expert's run of the task instead, from
    // the table or the suite's shipped references, and says so.
    const bool human = std::any_of(rows.begin(), rows.end(), [](const EpisodeRow& e) {
      return e.agent == ToString(AgentKind::kHuman);
    });
    ReportOptions table_options = paper_options;
    if (!human) table_options.spl_reference = metrics::SplReferenceRule::kExpert;
    const metrics::SplReference reference =
        human ? metrics::SplReference::Build(rows, metrics::SplReferenceRule::kPaper)
              : metrics::SplReference::Build(rows, metrics::SplReferenceRule::kExpert,
                                             options.shipped_references);
    Table table = internal::BuildTable(rows, reference, spec, table_options);
    if (!human && !rows.empty()) {
      table.notes.push_back(
          "No human run in this table: SPL's reference operator is the expert (the paper's is a "
          "person).");
    }
    AddDeviationNotes(table);
    tables.push_back(std::move(table));
  }
  std::map<std::string, int> unused;
  for (size_t i = 0; i < episodes.size(); ++i) {
    if (used[i]) continue;
    const EpisodeRow& e = episodes[i];
    ++unused[internal::AgentLabel(e.agent, e.few_shot) + " on " + e.env + " with the " + e.map +
             " map in mode " + e.mode];
  }
  if (!unused.empty() && !tables.empty()) {
    std::string text;
    int total = 0;
    for (const auto& [what, count] : unused) {
      text += std::string(text.empty() ? "" : "; ") + std::to_string(count) + " " + what;
      total += count;
    }
    tables.back().notes.push_back(std::to_string(total) +
                                  " episodes of the database are in none of these tables: " + text +
                                  ".");
  }
  return tables;
}

}  // namespace horti::reports
