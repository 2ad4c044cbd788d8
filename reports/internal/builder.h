#pragma once

// Shared by the general report and the paper preset.

#include <string>
#include <vector>

#include "reports/report.h"

namespace horti::reports::internal {

struct TableSpec {
  std::string caption;
  std::string label;
  metrics::Dimension split = metrics::Dimension::kEnv;  // left out of the operator qualifiers
  bool qualify_operators = true;  // tell operators apart by model, prompt pack, mode and map
  bool category_average = true;   // the paper's "Average Over All Categories" rows
  bool pooled = true;             // "All Episodes (pooled)" rows
  bool extra_columns = true;      // tokens, cost, excluded, tool calls over all, intervals
};

// "Human", "Expert", "Random", "Zero-Shot VLM", "Few-Shot VLM", or the agent's own name.
std::string AgentLabel(const std::string& agent, bool few_shot);

// One table of `episodes`: a row per category and operator, then the average and pooled rows.
Table BuildTable(const std::vector<store::EpisodeRow>& episodes,
                 const metrics::SplReference& reference, const TableSpec& spec,
                 const ReportOptions& options);

// Notes on the SPL reference (where each successful episode's came from), unreferenced SPL
// terms, exclusions, intervals and cost.
void AddStandardNotes(Table& table, const std::vector<store::EpisodeRow>& episodes,
                      const metrics::SplReference& reference, const ReportOptions& options);

}  // namespace horti::reports::internal
