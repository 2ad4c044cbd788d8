// Markdown, LaTeX, CSV and JSON of a Comparison (reports/compare.h).

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/error.h"
#include "reports/chart.h"
#include "reports/compare.h"
#include "reports/internal/text.h"

namespace horti::reports {
namespace {

using internal::CsvField;
using internal::EscapeLatex;
using internal::Fixed;
using internal::Number;

int Decimals(CompareMetric metric) {
  switch (metric) {
    case CompareMetric::kCost:
      return 4;
    case CompareMetric::kTokens:
      return 0;
    default:
      return 2;
  }
}

std::string Signed(double value, int decimals) {
  if (std::isnan(value)) return "NA";
  char text[64];
  std::snprintf(text, sizeof(text), "%+.*f", decimals, value);
  return text;
}

std::string PValue(double p) {
  if (std::isnan(p)) return "NA";
  if (p < 0.0001) return "<0.0001";
  char text[32];
  std::snprintf(text, sizeof(text), "%.4f", p);
  return text;
}

// The cells of one metric row: baseline, candidate, difference, interval, p, p (Holm),
// detectable.
std::vector<std::string> MetricCells(const MetricDifference& d, const std::string& dash) {
  if (!d.available) return {"n/a", "n/a", "n/a", d.unavailable_reason, dash, dash, dash};
  const int k = Decimals(d.metric);
  const metrics::PairedResult& r = d.paired;
  return {Fixed(r.mean_a, k),
          Fixed(r.mean_b, k),
          Signed(r.difference, k) + (d.significant ? " *" : ""),
          "[" + Signed(r.interval.lo, k) + ", " + Signed(r.interval.hi, k) + "]",
          PValue(d.p_value),
          PValue(d.p_holm),
          Fixed(r.min_detectable, k)};
}

std::string LeaderboardInterval(const metrics::GroupStats& s,
                                metrics::Interval metrics::GroupIntervals::*member) {
  if (!s.intervals) return "-";
  const metrics::Interval& i = (*s.intervals).*member;
  return "[" + Fixed(i.lo, 2) + ", " + Fixed(i.hi, 2) + "]";
}

std::vector<std::string> LeaderboardCells(const Comparison& c, const LeaderboardRow& row,
                                          size_t rank) {
  const metrics::GroupStats& s = row.stats;
  return {std::to_string(rank),
          c.variants[row.variant].name + (row.variant == 0 ? " (baseline)" : ""),
          std::to_string(s.trials),
          Fixed(s.success_rate_pct, 2),
          LeaderboardInterval(s, &metrics::GroupIntervals::success_rate_pct),
          Fixed(s.completion_pct.mean, 2),
          LeaderboardInterval(s, &metrics::GroupIntervals::completion_pct),
          s.spl_na ? "n/a" : Fixed(s.spl_pct, 2),
          Fixed(s.tool_calls_all.mean, 2),
          Fixed(s.total_tokens.mean, 0),
          s.cost_usd ? Fixed(*s.cost_usd, 4) : "n/a",
          Fixed(row.wall_s.mean, 1)};
}

const std::vector<std::string> kLeaderboardTitles = {
    "Rank",       "Variant", "Episodes",   "SR (%)", "SR 95% CI",  "TCR (%)",
    "TCR 95% CI", "SPL (%)", "Tool calls", "Tokens", "Cost (USD)", "Wall time (s)"};
const std::vector<std::string> kSliceTitles = {
    "Candidate",  "Metric", "Pairs", "Baseline", "Candidate value",
    "Difference", "95% CI", "p",     "p (Holm)", "Detectable"};

std::string MarkdownRow(const std::vector<std::string>& cells) {
  std::string out = "|";
  for (const std::string& cell : cells) out += " " + cell + " |";
  return out + "\n";
}

std::string MarkdownHeader(const std::vector<std::string>& titles, size_t left_columns) {
  std::string out = MarkdownRow(titles) + "|";
  for (size_t i = 0; i < titles.size(); ++i) out += i < left_columns ? ":--|" : "--:|";
  return out + "\n";
}

std::string Markdown(const Comparison& c) {
  std::string out = "## Comparison\n\n";
  for (size_t v = 0; v < c.variants.size(); ++v) {
    out += "- **" + c.variants[v].name + "**" + (v == 0 ? " (baseline)" : "") + ": " +
           c.variants[v].description + "\n";
  }
  out += "\n### Leaderboard\n\n" + MarkdownHeader(kLeaderboardTitles, 2);
  for (size_t i = 0; i < c.leaderboard.size(); ++i) {
    out += MarkdownRow(LeaderboardCells(c, c.leaderboard[i], i + 1));
  }
  std::string current;
  for (const SliceComparison& s : c.slices) {
    if (s.slice != current) {
      current = s.slice;
      out += "\n### Paired differences, " + s.slice + "\n\n" + MarkdownHeader(kSliceTitles, 2);
    }
    for (const MetricDifference& d : s.metrics) {
      std::vector<std::string> cells = {c.variants[s.candidate].name, CompareMetricTitle(d.metric),
                                        std::to_string(s.pairs - d.left_out)};
      for (std::string& cell : MetricCells(d, "-")) cells.push_back(std::move(cell));
      out += MarkdownRow(cells);
    }
  }
  out += "\n";
  for (const std::string& note : c.notes) out += "- " + note + "\n";
  return out;
}

std::string LatexRow(const std::vector<std::string>& cells) {
  std::string out;
  for (size_t i = 0; i < cells.size(); ++i) out += (i ? " & " : "") + EscapeLatex(cells[i]);
  return out + " \\\\\n";
}

std::string Latex(const Comparison& c) {
  std::string out = "\\begin{table}[t]\n\\centering\n\\caption{Leaderboard}\n\\begin{tabular}{rl" +
                    std::string(kLeaderboardTitles.size() - 2, 'r') + "}\n\\toprule\n" +
                    LatexRow(kLeaderboardTitles) + "\\midrule\n";
  for (size_t i = 0; i < c.leaderboard.size(); ++i) {
    out += LatexRow(LeaderboardCells(c, c.leaderboard[i], i + 1));
  }
  out += "\\bottomrule\n\\end{tabular}\n\\end{table}\n";
  std::string current;
  for (const SliceComparison& s : c.slices) {
    if (s.slice != current) {
      if (!current.empty()) out += "\\bottomrule\n\\end{tabular}\n\\end{table}\n";
      current = s.slice;
      out += "\n\\begin{table}[t]\n\\centering\n\\caption{Paired differences, " +
             EscapeLatex(s.slice) + "}\n\\begin{tabular}{ll" +
             std::string(kSliceTitles.size() - 2, 'r') + "}\n\\toprule\n" + LatexRow(kSliceTitles) +
             "\\midrule\n";
    }
    for (const MetricDifference& d : s.metrics) {
      std::vector<std::string> cells = {c.variants[s.candidate].name, CompareMetricTitle(d.metric),
                                        std::to_string(s.pairs - d.left_out)};
      for (std::string& cell : MetricCells(d, "--")) cells.push_back(std::move(cell));
      out += LatexRow(cells);
    }
  }
  if (!current.empty()) out += "\\bottomrule\n\\end{tabular}\n\\end{table}\n";
  return out;
}

std::string Csv(const Comparison& c) {
  std::string out =
      "slice,baseline,candidate,metric,available,pairs,clusters,baseline_value,candidate_value,"
      "difference,ci_lo,ci_hi,p_value,p_holm,significant,min_detectable,mcnemar_only_baseline,"
      "mcnemar_only_candidate\n";
  for (const SliceComparison& s : c.slices) {
    for (const MetricDifference& d : s.metrics) {
      const metrics::PairedResult& r = d.paired;
      const std::vector<std::string> fields = {s.slice,
                                               c.variants[0].name,
                                               c.variants[s.candidate].name,
                                               CompareMetricKey(d.metric),
                                               d.available ? "1" : "0",
                                               std::to_string(d.available ? r.pairs : 0),
                                               std::to_string(d.available ? r.clusters : 0),
                                               d.available ? Number(r.mean_a) : "",
                                               d.available ? Number(r.mean_b) : "",
                                               d.available ? Number(r.difference) : "",
                                               d.available ? Number(r.interval.lo) : "",
                                               d.available ? Number(r.interval.hi) : "",
                                               d.available ? Number(d.p_value) : "",
                                               d.available ? Number(d.p_holm) : "",
                                               d.available ? (d.significant ? "1" : "0") : "",
                                               d.available ? Number(r.min_detectable) : "",
                                               d.mcnemar ? std::to_string(d.mcnemar->only_a) : "",
                                               d.mcnemar ? std::to_string(d.mcnemar->only_b) : ""};
      for (size_t i = 0; i < fields.size(); ++i) out += (i ? "," : "") + CsvField(fields[i]);
      out += "\n";
    }
  }
  return out;
}

nlohmann::ordered_json JsonNumber(double value) {
  if (std::isnan(value) || std::isinf(value)) return nullptr;
  return value;
}

nlohmann::ordered_json JsonInterval(const metrics::GroupStats& s,
                                    metrics::Interval metrics::GroupIntervals::*member) {
  if (!s.intervals) return nullptr;
  const metrics::Interval& i = (*s.intervals).*member;
  return {JsonNumber(i.lo), JsonNumber(i.hi)};
}

std::string Json(const Comparison& c) {
  nlohmann::ordered_json j;
  j["format"] = "horti-bench comparison";
  j["version"] = 1;
  j["options"] = {{"resamples", c.options.paired.resamples},
                  {"level", c.options.paired.level},
                  {"seed", c.options.paired.seed},
                  {"alpha", c.options.paired.alpha},
                  {"power", c.options.paired.power},
                  {"spl_reference", metrics::SplReferenceRuleName(c.options.spl_reference)}};
  for (size_t v = 0; v < c.variants.size(); ++v) {
    const Variant& variant = c.variants[v];
    j["variants"].push_back({{"name", variant.name},
                             {"baseline", v == 0},
                             {"description", variant.description},
                             {"other_simulator", variant.other_simulator},
                             {"episodes", variant.episodes.size()}});
  }
  for (const LeaderboardRow& row : c.leaderboard) {
    const metrics::GroupStats& s = row.stats;
    j["leaderboard"].push_back(
        {{"variant", c.variants[row.variant].name},
         {"trials", s.trials},
         {"excluded", s.excluded},
         {"sr", JsonNumber(s.success_rate_pct)},
         {"sr_ci", JsonInterval(s, &metrics::GroupIntervals::success_rate_pct)},
         {"tcr", JsonNumber(s.completion_pct.mean)},
         {"tcr_ci", JsonInterval(s, &metrics::GroupIntervals::completion_pct)},
         {"spl", s.spl_na ? nlohmann::ordered_json(nullptr) : JsonNumber(s.spl_pct)},
         {"tool_calls", JsonNumber(s.tool_calls_all.mean)},
         {"tokens", JsonNumber(s.total_tokens.mean)},
         {"cost_usd", s.cost_usd ? JsonNumber(*s.cost_usd) : nlohmann::ordered_json(nullptr)},
         {"wall_s", JsonNumber(row.wall_s.mean)}});
  }
  for (const SliceComparison& s : c.slices) {
    nlohmann::ordered_json slice = {
        {"slice", s.slice}, {"candidate", c.variants[s.candidate].name}, {"pairs", s.pairs}};
    for (const MetricDifference& d : s.metrics) {
      nlohmann::ordered_json m = {{"available", d.available}};
      if (!d.available) {
        m["reason"] = d.unavailable_reason;
      } else {
        const metrics::PairedResult& r = d.paired;
        m["pairs"] = r.pairs;
        m["clusters"] = r.clusters;
        m["baseline"] = JsonNumber(r.mean_a);
        m["candidate"] = JsonNumber(r.mean_b);
        m["difference"] = JsonNumber(r.difference);
        m["ci"] = {JsonNumber(r.interval.lo), JsonNumber(r.interval.hi)};
        m["p_value"] = JsonNumber(d.p_value);
        m["p_holm"] = JsonNumber(d.p_holm);
        m["significant"] = d.significant;
        m["min_detectable"] = JsonNumber(r.min_detectable);
        if (d.mcnemar) {
          m["mcnemar"] = {{"only_baseline", d.mcnemar->only_a},
                          {"only_candidate", d.mcnemar->only_b},
                          {"p_value", JsonNumber(d.mcnemar->p_value)}};
        }
      }
      m["left_out"] = d.left_out;
      slice["metrics"][CompareMetricKey(d.metric)] = m;
    }
    j["slices"].push_back(slice);
  }
  for (const Unpaired& u : c.unpaired) {
    j["unpaired"].push_back({{"candidate", c.variants[u.candidate].name},
                             {"only_baseline", u.only_baseline},
                             {"only_candidate", u.only_candidate},
                             {"unscored", u.unscored}});
  }
  j["notes"] = c.notes;
  return j.dump(2) + "\n";
}

}  // namespace

ChartFormat ChartFormatForPath(const std::string& path, const std::string& flag) {
  const std::string ext = std::filesystem::path(path).extension().string();
  if (ext == ".png") return ChartFormat::kPng;
  if (ext == ".svg") return ChartFormat::kSvg;
  throw InputError(flag, "", "must name a .png or .svg file, got '" + path + "'");
}

std::string RenderComparison(const Comparison& comparison, CompareFormat format) {
  switch (format) {
    case CompareFormat::kMarkdown:
      return Markdown(comparison);
    case CompareFormat::kLatex:
      return Latex(comparison);
    case CompareFormat::kCsv:
      return Csv(comparison);
    case CompareFormat::kJson:
      return Json(comparison);
  }
  HORTI_UNREACHABLE("unknown CompareFormat");
}

}  // namespace horti::reports
