#include <cmath>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/text_format.h"
#include "reports/internal/text.h"
#include "reports/report.h"

namespace horti::reports {
namespace {

using internal::CsvField;
using internal::EscapeLatex;
using internal::Fixed;
using internal::Number;

std::string CategoryLabel(const Row& row) {
  switch (row.kind) {
    case RowKind::kCategory:
      return metrics::CategoryName(row.category);
    case RowKind::kCategoryAverage:
      return "Average Over All Categories";
    case RowKind::kPooled:
      return "All Episodes (pooled)";
  }
  HORTI_UNREACHABLE("unknown RowKind");
}

// Rows of one category label are printed as one block (the paper's \multirow).
bool SameBlock(const Row& a, const Row& b) {
  return a.kind == b.kind && (a.kind != RowKind::kCategory || a.category == b.category);
}

std::string IntervalText(const Row& row, metrics::Interval metrics::GroupIntervals::*member) {
  if (!row.stats.intervals) return "-";
  const metrics::Interval& i = (*row.stats.intervals).*member;
  return "[" + Fixed(i.lo, 2) + ", " + Fixed(i.hi, 2) + "]";
}

struct ColumnDef {
  std::string markdown_title;
  std::string latex_title;
  std::function<std::string(const Row&, const std::string& plus_minus)> cell;
};

std::vector<ColumnDef> Columns(const Table& table) {
  std::vector<ColumnDef> columns = {
      {"Number of Trials", "Number of Trials",
       [](const Row& r, const std::string& pm) { return FormatCell(r, Column::kTrials, pm); }},
      {"Success Rate (%)", "Success Rate (\\%) $\\uparrow$",
       [](const Row& r, const std::string& pm) { return FormatCell(r, Column::kSuccessRate, pm); }},
      {"Number of Tool Calls", "Number of Tool Calls $\\downarrow$",
       [](const Row& r, const std::string& pm) { return FormatCell(r, Column::kToolCalls, pm); }},
      {"Task Completion Rate (%)", "Task Completion Rate (\\%) $\\uparrow$",
       [](const Row& r, const std::string& pm) { return FormatCell(r, Column::kCompletion, pm); }},
      {"SPL", "SPL $\\uparrow$",
       [](const Row& r, const std::string& pm) { return FormatCell(r, Column::kSpl, pm); }},
  };
  if (table.tool_calls_all) {
    columns.push_back({"Tool Calls, All Episodes", "Tool Calls, All Episodes",
                       [](const Row& r, const std::string& pm) {
                         const metrics::MeanStd& t = r.stats.tool_calls_all;
                         return t.n == 0 ? std::string("NA")
                                         : Fixed(t.mean, 2) + pm + Fixed(t.std, 2);
                       }});
  }
  if (table.excluded) {
    columns.push_back({"Excluded", "Excluded", [](const Row& r, const std::string&) {
                         return std::to_string(r.stats.excluded);
                       }});
  }
  if (table.tokens) {
    columns.push_back(
        {"Tokens per Episode", "Tokens per Episode",
         [](const Row& r, const std::string&) { return Fixed(r.stats.total_tokens.mean, 0); }});
  }
  if (table.cost) {
    columns.push_back(
        {"Cost per Episode (USD)", "Cost per Episode (USD)", [](const Row& r, const std::string&) {
           return r.stats.cost_usd ? Fixed(*r.stats.cost_usd, 4) : std::string("n/a");
         }});
  }
  if (table.intervals) {
    columns.push_back({"SR 95% CI", "SR 95\\% CI", [](const Row& r, const std::string&) {
                         return IntervalText(r, &metrics::GroupIntervals::success_rate_pct);
                       }});
    columns.push_back({"TCR 95% CI", "TCR 95\\% CI", [](const Row& r, const std::string&) {
                         return IntervalText(r, &metrics::GroupIntervals::completion_pct);
                       }});
    columns.push_back({"SPL 95% CI", "SPL 95\\% CI", [](const Row& r, const std::string&) {
                         if (r.stats.spl_na) return std::string("n/a");
                         return IntervalText(r, &metrics::GroupIntervals::spl_pct);
                       }});
  }
  return columns;
}

std::string EscapeMarkdown(const std::string& text) {
  std::string out;
  for (char c : text) {
    if (c == '|') out += '\\';
    out += c;
  }
  return out;
}

std::string RenderMarkdown(const Table& table) {
  const std::vector<ColumnDef> columns = Columns(table);
  std::string out = "### " + EscapeMarkdown(table.caption) + "\n\n| Task Category | Operator |";
  for (const ColumnDef& c : columns) out += " " + c.markdown_title + " |";
  out += "\n|:--|:--|";
  for (size_t i = 0; i < columns.size(); ++i) out += "--:|";
  out += "\n";
  for (size_t r = 0; r < table.rows.size(); ++r) {
    const Row& row = table.rows[r];
    const bool first = r == 0 || !SameBlock(table.rows[r - 1], row);
    out += "| " + (first ? EscapeMarkdown(CategoryLabel(row)) : std::string()) + " | " +
           EscapeMarkdown(row.operator_label) + " |";
    for (const ColumnDef& c : columns) out += " " + c.cell(row, " ± ") + " |";
    out += "\n";
  }
  if (!table.notes.empty()) {
    out += "\n";
    for (const std::string& note : table.notes) out += "- " + EscapeMarkdown(note) + "\n";
  }
  return out;
}

std::string RenderLatex(const Table& table) {
  const std::vector<ColumnDef> columns = Columns(table);
  std::string out = "\\begin{table*}[htp!]\n\\centering\n\\caption{\\textbf{" +
                    EscapeLatex(table.caption) +
                    "}}\n\\resizebox{\\textwidth}{!}{%\n    \\begin{tabular}{l@{\\hskip 4mm}";
  for (size_t i = 0; i <= columns.size(); ++i) out += " c";
  out += "}\n    \\toprule\nTask Category & Operator";
  for (const ColumnDef& c : columns) out += " & " + c.latex_title;
  out += "\\\\\n";
  for (size_t r = 0; r < table.rows.size(); ++r) {
    const Row& row = table.rows[r];
    const bool first = r == 0 || !SameBlock(table.rows[r - 1], row);
    std::string line = "    ";
    if (first) {
      size_t block = 1;
      while (r + block < table.rows.size() && SameBlock(table.rows[r + block], row)) ++block;
      out += "    \\midrule\n";
      line +=
          "\\multirow{" + std::to_string(block) + "}{*}{" + EscapeLatex(CategoryLabel(row)) + "} ";
    }
    line += "& " + EscapeLatex(row.operator_label);
    for (const ColumnDef& c : columns) line += " & " + c.cell(row, "$\\pm$");
    out += line + "\\\\\n";
  }
  out += "    \\bottomrule\n    \\end{tabular}}\n";
  for (const std::string& note : table.notes) {
    out += "\\par\\smallskip{\\footnotesize " + EscapeLatex(note) + "}\n";
  }
  out += "\\label{" + table.label + "}\n\\end{table*}\n";
  return out;
}

std::string RenderCsv(const std::vector<Table>& tables) {
  std::string out =
      "table,task_category,operator,trials,excluded,successes,success_rate_pct,"
      "tool_calls_mean,tool_calls_std,tool_calls_all_mean,tool_calls_all_std,completion_pct_mean,"
      "completion_pct_std,spl_pct,spl_unreferenced,tokens_mean,cost_usd,sr_ci_lo,sr_ci_hi,"
      "tcr_ci_lo,tcr_ci_hi,spl_ci_lo,spl_ci_hi\n";
  for (const Table& table : tables) {
    for (const Row& row : table.rows) {
      const metrics::GroupStats& s = row.stats;
      const bool scored = s.trials > 0;
      std::vector<std::string> fields = {
          table.label,
          CategoryLabel(row),
          row.operator_label,
          std::to_string(s.trials),
          std::to_string(s.excluded),
          std::to_string(s.successes),
          scored ? Number(s.success_rate_pct) : "",
          Number(s.tool_calls_successful.mean),
          Number(s.tool_calls_successful.std),
          Number(s.tool_calls_all.mean),
          Number(s.tool_calls_all.std),
          Number(s.completion_pct.mean),
          Number(s.completion_pct.std),
          scored && !s.spl_na ? Number(s.spl_pct) : "",
          std::to_string(s.spl_unreferenced),
          Number(s.total_tokens.mean),
          s.cost_usd ? Number(*s.cost_usd) : "",
      };
      for (auto member :
           {&metrics::GroupIntervals::success_rate_pct, &metrics::GroupIntervals::completion_pct,
            &metrics::GroupIntervals::spl_pct}) {
        const bool shown =
            s.intervals && !(s.spl_na && member == &metrics::GroupIntervals::spl_pct);
        fields.push_back(shown ? Number(((*s.intervals).*member).lo) : "");
        fields.push_back(shown ? Number(((*s.intervals).*member).hi) : "");
      }
      for (size_t i = 0; i < fields.size(); ++i) {
        out += (i == 0 ? "" : ",") + CsvField(fields[i]);
      }
      out += "\n";
    }
  }
  return out;
}

}  // namespace

std::string Render(const std::vector<Table>& tables, Format format) {
  if (format == Format::kCsv) return RenderCsv(tables);
  std::string out;
  for (size_t i = 0; i < tables.size(); ++i) {
    if (i > 0) out += "\n";
    out += format == Format::kMarkdown ? RenderMarkdown(tables[i]) : RenderLatex(tables[i]);
  }
  return out;
}

}  // namespace horti::reports
