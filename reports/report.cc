#include "reports/report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>
#include <tuple>

#include "core/error.h"
#include "core/vocabulary.h"
#include "reports/internal/builder.h"

namespace horti::reports {
namespace {

using metrics::Dimension;
using store::EpisodeRow;

int AgentRank(const std::string& agent) {
  if (agent == ToString(AgentKind::kHuman)) return 0;
  if (agent == ToString(AgentKind::kExpert)) return 1;
  if (agent == ToString(AgentKind::kVlm)) return 2;
  return 3;
}

// An operator: the agent and the dimensions that tell operators apart within a table.
struct OperatorKey {
  int rank = 0;
  std::string agent;
  bool few_shot = false;
  std::vector<std::string> qualifiers;  // values of the qualifying dimensions, in their order
  bool operator<(const OperatorKey& o) const {
    return std::tie(rank, agent, few_shot, qualifiers) <
           std::tie(o.rank, o.agent, o.few_shot, o.qualifiers);
  }
};

// Label, model, prompt pack, mode and map, less the table split.
std::vector<Dimension> QualifyingDimensions(Dimension split) {
  std::vector<Dimension> out;
  for (Dimension d : {Dimension::kLabel, Dimension::kModel, Dimension::kPromptPack,
                      Dimension::kMode, Dimension::kMap}) {
    if (d != split) out.push_back(d);
  }
  return out;
}

std::string OperatorLabel(const OperatorKey& key, const std::vector<bool>& shown) {
  std::string label = internal::AgentLabel(key.agent, key.few_shot);
  std::string details;
  for (size_t i = 0; i < key.qualifiers.size(); ++i) {
    if (!shown[i] || key.qualifiers[i].empty()) continue;
    details += (details.empty() ? "" : ", ") + key.qualifiers[i];
  }
  return details.empty() ? label : label + " (" + details + ")";
}

std::string Caption(Dimension split, const std::string& value) {
  const std::string name = metrics::DimensionName(split);
  if (value.empty()) return "Results, all values of " + name;
  return "Results, " + name + " " + value;
}

}  // namespace

namespace internal {

std::string AgentLabel(const std::string& agent, bool few_shot) {
  if (agent == ToString(AgentKind::kHuman)) return "Human";
  if (agent == ToString(AgentKind::kExpert)) return "Expert";
  if (agent == ToString(AgentKind::kRandom)) return "Random";
  if (agent == ToString(AgentKind::kVlm)) return few_shot ? "Few-Shot VLM" : "Zero-Shot VLM";
  return few_shot ? agent + " (few-shot)" : agent;
}

Table BuildTable(const std::vector<EpisodeRow>& episodes, const metrics::SplReference& reference,
                 const TableSpec& spec, const ReportOptions& options) {
  Table table;
  table.caption = spec.caption;
  table.label = spec.label;
  table.intervals = options.intervals && spec.extra_columns;
  table.cost = options.prices != nullptr && spec.extra_columns;
  table.tool_calls_all = spec.extra_columns;
  const std::vector<Dimension> qualifying = QualifyingDimensions(spec.split);
  std::vector<std::set<std::string>> seen(qualifying.size());
  std::map<OperatorKey, std::map<int, std::vector<EpisodeRow>>> by_operator;
  for (const EpisodeRow& e : episodes) {
    OperatorKey key{AgentRank(e.agent), e.agent, e.few_shot, {}};
    for (size_t i = 0; spec.qualify_operators && i < qualifying.size(); ++i) {
      key.qualifiers.push_back(metrics::DimensionValue(e, qualifying[i]));
      // An agent without a model (or prompt pack) does not make the model vary.
      if (!key.qualifiers.back().empty()) seen[i].insert(key.qualifiers.back());
    }
    by_operator[key][e.category].push_back(e);
    table.tokens = table.tokens || (spec.extra_columns && e.total_tokens > 0);
    table.excluded = table.excluded || (spec.extra_columns && !IsScored(e.termination));
  }
  std::vector<bool> shown;
  for (const auto& values : seen) shown.push_back(spec.qualify_operators && values.size() > 1);

  metrics::StatsOptions stats_options;
  stats_options.prices = options.prices;
  stats_options.bootstrap = table.intervals;
  stats_options.bootstrap_options = options.bootstrap;
  std::map<OperatorKey, std::vector<metrics::GroupStats>> category_stats;
  for (int category = 0; category < 4; ++category) {
    for (const auto& [key, categories] : by_operator) {
      const auto it = categories.find(category);
      if (it == categories.end()) continue;
      Row row;
      row.kind = RowKind::kCategory;
      row.category = category;
      row.operator_label = OperatorLabel(key, shown);
      row.stats = metrics::ComputeGroupStats(it->second, reference, stats_options);
      category_stats[key].push_back(row.stats);
      table.rows.push_back(std::move(row));
    }
  }
  if (spec.category_average) {
    for (const auto& [key, stats] : category_stats) {
      table.rows.push_back({RowKind::kCategoryAverage, 0, OperatorLabel(key, shown),
                            metrics::AverageOverCategories(stats)});
    }
  }
  if (spec.pooled) {
    for (const auto& [key, categories] : by_operator) {
      std::vector<EpisodeRow> all;
      for (const auto& [category, rows] : categories)
        all.insert(all.end(), rows.begin(), rows.end());
      std::sort(all.begin(), all.end(), [](const EpisodeRow& a, const EpisodeRow& b) {
        return a.episode_id < b.episode_id;
      });
      table.rows.push_back({RowKind::kPooled, 0, OperatorLabel(key, shown),
                            metrics::ComputeGroupStats(all, reference, stats_options)});
    }
  }
  AddStandardNotes(table, episodes, reference, options);
  return table;
}

// "N from this database, M from tasks/suites/mono.references.json": where the successful
// episodes' references come from (kExpert).
std::string ExpertReferenceSources(const std::vector<EpisodeRow>& episodes,
                                   const metrics::SplReference& reference) {
  int from_database = 0;
  std::map<std::string, int> from_files;
  for (const EpisodeRow& e : episodes) {
    if (!e.success || !IsScored(e.termination)) continue;
    switch (reference.SourceOf(e)) {
      case metrics::ReferenceSource::kDatabase:
        ++from_database;
        break;
      case metrics::ReferenceSource::kShipped:
        ++from_files["tasks/suites/" + e.env + ".references.json"];
        break;
      default:
        break;
    }
  }
  if (from_files.empty()) return "";
  std::string text =
      " Successful episodes referenced from this database: " + std::to_string(from_database) +
      "; from the expert's shipped references (ground-truth map), where the "
      "database has no expert run of the task: ";
  bool first = true;
  for (const auto& [file, count] : from_files) {
    text += (first ? "" : ", ") + file + " " + std::to_string(count);
    first = false;
  }
  return text + ".";
}

void AddStandardNotes(Table& table, const std::vector<EpisodeRow>& episodes,
                      const metrics::SplReference& reference, const ReportOptions& options) {
  switch (options.spl_reference) {
    case metrics::SplReferenceRule::kExpert:
      table.notes.push_back(
          "SPL reference (expert): the distance the expert agent drove in its first successful "
          "run of the same task." +
          ExpertReferenceSources(episodes, reference));
      break;
    case metrics::SplReferenceRule::kPaper:
      table.notes.push_back(
          "SPL reference (paper): the distance of the first successful human run of the same "
          "task in this table, the paper's rule.");
      break;
    case metrics::SplReferenceRule::kShortest:
      table.notes.push_back(
          "SPL reference (shortest): each episode's shortest path from its start that achieves "
          "its navigation subgoals, over the best order and choice of plants, on its map's "
          "planning grid.");
      break;
  }
  const std::string without =
      options.spl_reference == metrics::SplReferenceRule::kShortest
          ? "SPL: successful episodes without a stored shortest path (imported episodes, runs "
            "before schema 3) or with one of length 0 (the start reached every plant) have no "
            "reference path and count 0: "
          : std::string("SPL: successful episodes without ") +
                (options.spl_reference == metrics::SplReferenceRule::kExpert
                     ? "the expert agent's successful run of the same task (in the database or "
                       "its suite's shipped references)"
                     : "a human operator's successful run of the same task") +
                " (or with one of length 0) have no reference "
                "path and count 0: ";
  std::string unreferenced;
  for (const Row& row : table.rows) {
    if (row.kind != RowKind::kCategory || row.stats.spl_unreferenced == 0) continue;
    unreferenced += std::string(unreferenced.empty() ? "" : "; ") + row.operator_label + ", " +
                    metrics::CategoryName(row.category) + ": " +
                    std::to_string(row.stats.spl_unreferenced);
  }
  if (!unreferenced.empty()) table.notes.push_back(without + unreferenced + ".");
  for (const Row& row : table.rows) {
    if (!row.stats.spl_na) continue;
    table.notes.push_back(
        "SPL n/a: no successful episode of the row has a reference path, so SPL cannot be told "
        "(it is not 0).");
    break;
  }
  if (table.excluded) {
    table.notes.push_back(
        "Episodes that ended in infra_error, sim_error or cost_cap are not trials; Excluded counts "
        "them.");
  }
  if (table.intervals) {
    char text[200];
    std::snprintf(text, sizeof(text),
                  "Intervals: %.0f%% percentile bootstrap over the row's episodes, %d resamples, "
                  "seed %llu; none for the category average.",
                  100 * options.bootstrap.level, options.bootstrap.resamples,
                  static_cast<unsigned long long>(options.bootstrap.seed));
    table.notes.push_back(text);
  }
  if (table.cost) {
    table.notes.push_back("Cost: mean USD per episode at the price table's prices (as of " +
                          options.prices->as_of +
                          "); n/a where a model has no price or only total tokens are recorded.");
  }
}

}  // namespace internal

std::optional<Format> ParseFormat(const std::string& name) {
  if (name == "md") return Format::kMarkdown;
  if (name == "latex") return Format::kLatex;
  if (name == "csv") return Format::kCsv;
  return std::nullopt;
}

std::vector<Table> BuildReport(const std::vector<EpisodeRow>& episodes,
                               const std::vector<EpisodeRow>& reference_pool,
                               const ReportOptions& options) {
  std::map<std::string, std::vector<EpisodeRow>> by_value;
  for (const EpisodeRow& e : episodes) {
    // An empty value (no label, no model) is a group of its own, not "all values".
    const std::string value = metrics::DimensionValue(e, options.split);
    by_value[value.empty() ? "(none)" : value].push_back(e);
  }
  std::vector<std::pair<std::string, const std::vector<EpisodeRow>*>> scopes;
  for (const auto& [value, rows] : by_value) scopes.emplace_back(value, &rows);
  if (by_value.size() != 1) scopes.emplace_back("", &episodes);

  const metrics::SplReference expert_reference = metrics::SplReference::Build(
      reference_pool, metrics::SplReferenceRule::kExpert, options.shipped_references);
  std::vector<Table> tables;
  for (const auto& [value, rows] : scopes) {
    internal::TableSpec spec;
    spec.caption = Caption(options.split, value);
    spec.label = std::string("tab:") + metrics::DimensionName(options.split) + "." +
                 (value.empty() ? "all" : value);
    spec.split = options.split;
    const metrics::SplReference reference =
        options.spl_reference == metrics::SplReferenceRule::kExpert
            ? expert_reference
            : metrics::SplReference::Build(*rows, options.spl_reference);
    tables.push_back(internal::BuildTable(*rows, reference, spec, options));
  }
  return tables;
}

std::string FormatCell(const Row& row, Column column, const std::string& plus_minus) {
  const metrics::GroupStats& s = row.stats;
  if (column == Column::kTrials) return std::to_string(s.trials);
  if (s.trials == 0) return "NA";  // every episode was excluded
  char text[96];
  switch (column) {
    case Column::kTrials:
      break;
    case Column::kSuccessRate:
      std::snprintf(text, sizeof(text), "%.2f", s.success_rate_pct);
      return text;
    case Column::kToolCalls:
      if (s.tool_calls_successful.n == 0) return "NA";
      std::snprintf(text, sizeof(text), "%.2f%s%.2f", s.tool_calls_successful.mean,
                    plus_minus.c_str(), s.tool_calls_successful.std);
      return text;
    case Column::kCompletion:
      std::snprintf(text, sizeof(text), "%.2f%s%.2f", s.completion_pct.mean, plus_minus.c_str(),
                    s.completion_pct.std);
      return text;
    case Column::kSpl:
      if (s.spl_na) return "n/a";
      std::snprintf(text, sizeof(text), "%.2f", s.spl_pct);
      return text;
  }
  return std::to_string(s.trials);
}

}  // namespace horti::reports
