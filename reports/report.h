#pragma once

// Result tables in the layout of the paper's (Task Category | Operator | Number of Trials | Success
// Rate (%) | Number of Tool Calls | Task Completion Rate (%) | SPL), built from episodes of the
// results database and rendered as Markdown, LaTeX or CSV. The output is a pure function of the
// episodes and options: the same database gives the same bytes.

#include <optional>
#include <string>
#include <vector>

#include "harness/store/store.h"
#include "metrics/aggregate.h"
#include "metrics/prices.h"
#include "metrics/spl.h"

namespace horti::reports {

enum class Format { kMarkdown, kLatex, kCsv };
std::optional<Format> ParseFormat(const std::string& name);  // "md", "latex", "csv"

// Row kinds: one per task category, the paper's average over categories, and the mean over all
// episodes of the table (pooled, each episode weighing the same).
enum class RowKind { kCategory, kCategoryAverage, kPooled };

struct Row {
  RowKind kind = RowKind::kCategory;
  int category = 0;  // kCategory only
  std::string operator_label;
  metrics::GroupStats stats;
};

// The columns that can hold a number the paper prints.
enum class Column { kTrials, kSuccessRate, kToolCalls, kCompletion, kSpl };

struct Table {
  std::string caption;
  std::string label;      // LaTeX label, e.g. "tab:main.results"
  std::vector<Row> rows;  // by category (then averages), operators in a fixed order within each
  std::vector<std::string> notes;  // printed under the table
  // Extra columns beyond the paper's seven.
  bool tool_calls_all =
      false;               // tool calls over all episodes (the paper's column counts successes)
  bool tokens = false;     // mean total tokens per episode
  bool cost = false;       // mean cost per episode (USD)
  bool excluded = false;   // episodes excluded (infra_error, sim_error, cost_cap)
  bool intervals = false;  // bootstrap 95% intervals of SR, TCR and SPL
};

struct ReportOptions {
  // Tables: one per value of this dimension, plus one over all values.
  metrics::Dimension split = metrics::Dimension::kEnv;
  metrics::SplReferenceRule spl_reference = metrics::SplReferenceRule::kExpert;
  bool intervals = false;
  metrics::BootstrapOptions bootstrap;
  const metrics::PriceTable* prices = nullptr;  // for the cost column; none: no cost column
  // Under SplReferenceRule::kExpert, the references of tasks the reference pool has no expert
  // run of (the default suites' shipped files; see metrics::SplReference::Build).
  std::vector<metrics::ShippedReferences> shipped_references;
};

// The general report: tables split by `options.split`, rows per category and operator, where an
// operator is the agent (Human, Expert, Zero-Shot VLM, Few-Shot VLM, ...) qualified by whichever
// of model, prompt pack, mode and map vary within the table. `reference_pool` holds the
// episodes SPL references are taken from under SplReferenceRule::kExpert (the same database, or
// --reference-db); under kPaper they come from each table's own episodes, under kShortest from
// each episode itself. The first note under every table names the SPL reference.
std::vector<Table> BuildReport(const std::vector<store::EpisodeRow>& episodes,
                               const std::vector<store::EpisodeRow>& reference_pool,
                               const ReportOptions& options);

// The paper's simulation tables, in its order and with its captions: main results across all
// environments (ground-truth map, zero-shot), one per environment (complex polyculture, simple
// polyculture, monoculture), and the two noisy-map studies in complex polyculture (polar actions;
// robot-centric map). SPL references follow the paper (first successful human run of the task in
// the table's episodes). Where the authors' released data do not reproduce a number the paper
// prints, and the reason is known, a note under the table names the cell, both values and the
// reason. Episodes in none of the tables are counted in a note of the last table.
std::vector<Table> BuildPaperReport(const std::vector<store::EpisodeRow>& episodes,
                                    const ReportOptions& options);

// The text of a cell as the table prints it (Markdown and LaTeX use the same numbers), e.g.
// "9.53 ± 3.15" (`plus_minus` = " ± ") or "NA" for the tool calls of a row without successes.
std::string FormatCell(const Row& row, Column column, const std::string& plus_minus);

std::string Render(const std::vector<Table>& tables, Format format);

}  // namespace horti::reports
