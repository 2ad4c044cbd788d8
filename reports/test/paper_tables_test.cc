// Recomputes the paper's simulation tables from the authors' released episode summaries and
// compares every printed number with the LaTeX tables in the paper's text.

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

#include "core/file_io.h"
#include "harness/store/authors_import.h"
#include "harness/store/store.h"
#include "reports/report.h"

namespace horti::reports {
namespace {

namespace fs = std::filesystem;

struct LatexRow {
  std::string category;
  std::string operator_label;
  std::vector<std::string> cells;  // Number of Trials, SR, tool calls, TCR, SPL
};

struct LatexTable {
  std::string caption;
  bool results = false;  // has the header "Task Category & Operator & ..."

  std::vector<LatexRow> rows;
};

std::string Trim(const std::string& text) {
  const size_t begin = text.find_first_not_of(" \t");
  if (begin == std::string::npos) return "";
  const size_t end = text.find_last_not_of(" \t");
  return text.substr(begin, end - begin + 1);
}

// The argument of the first `command{...}` in `line` (no nested braces), or "".
std::string Argument(const std::string& line, const std::string& command) {
  const size_t at = line.find(command + "{");
  if (at == std::string::npos) return "";
  const size_t begin = at + command.size() + 1;
  return line.substr(begin, line.find('}', begin) - begin);
}

// "Single Plant - Single Target" of "\multirow{2}{*}{Single Plant - Single Target}", or "".
std::string MultirowText(const std::string& line) {
  const size_t at = line.find("\\multirow{");
  if (at == std::string::npos) return "";
  const size_t begin = line.find("}{*}{", at);
  if (begin == std::string::npos) return "";
  return line.substr(begin + 5, line.find('}', begin + 5) - begin - 5);
}

// Every table* in a LaTeX text, by label: caption and body rows.
std::map<std::string, LatexTable> ParseLatexTables(const std::string& text) {
  std::map<std::string, LatexTable> tables;
  std::istringstream in(text);
  std::string line;
  LatexTable current;
  bool inside = false;
  std::string category;
  while (std::getline(in, line)) {
    if (line.find("\\begin{table*}") != std::string::npos) {
      current = {};
      inside = true;
      category.clear();
      continue;
    }
    if (!inside) continue;
    if (line.find("\\caption{") != std::string::npos) current.caption = Argument(line, "\\textbf");
    if (line.find("\\label{") != std::string::npos) {
      tables[Argument(line, "\\label")] = current;
      inside = false;
      continue;
    }
    if (const std::string name = MultirowText(line); !name.empty()) category = name;
    const size_t end = line.rfind("\\\\");
    if (line.find('&') == std::string::npos || end == std::string::npos) continue;
    std::vector<std::string> cells;
    std::string body = line.substr(0, end);
    size_t start = 0;
    while (true) {
      const size_t amp = body.find('&', start);
      cells.push_back(Trim(body.substr(start, amp - start)));
      if (amp == std::string::npos) break;
      start = amp + 1;
    }
    if (cells[0] == "Task Category") {  // the header
      current.results = true;
      continue;
    }
    LatexRow row;
    row.category = category;
    row.operator_label = cells[1];
    for (size_t i = 2; i < cells.size(); ++i) row.cells.push_back(cells[i]);
    current.rows.push_back(row);
  }
  return tables;
}

// "9.53$\pm$3.15" -> {"9.53", "3.15"}; "86.67" -> {"86.67"}.
std::vector<std::string> Numbers(const std::string& cell) {
  const std::string pm = "$\\pm$";
  const size_t at = cell.find(pm);
  if (at == std::string::npos) return {cell};
  return {cell.substr(0, at), cell.substr(at + pm.size())};
}

int Decimals(const std::string& number) {
  const size_t dot = number.find('.');
  return dot == std::string::npos ? 0 : static_cast<int>(number.size() - dot - 1);
}

// Our cell printed with the paper cell's decimals (the paper writes 100.0 in some tables).
std::string AsPrinted(const std::string& ours, const std::string& paper) {
  const std::vector<std::string> a = Numbers(ours), b = Numbers(paper);
  if (a.size() != b.size() || ours == "NA" || paper == "NA") return ours;
  std::string out;
  for (size_t i = 0; i < a.size(); ++i) {
    char text[64];
    std::snprintf(text, sizeof(text), "%.*f", Decimals(b[i]), std::stod(a[i]));
    out += (i == 0 ? "" : "$\\pm$") + std::string(text);
  }
  return out;
}

using CellKey = std::tuple<std::string, std::string, std::string, int>;  // label, category, op, col

// The cells where the released data cannot reproduce the paper, and why (README, "The paper's
// numbers from the authors' release").
const std::map<CellKey, std::string>& KnownDeviations() {
  static const std::string typo = "typo in the paper: its average row uses 96.06";
  static const std::string polar =
      "task 20250922_131528's polar runs are released with completeness_score 0; the paper counts "
      "them complete";
  static const std::map<CellKey, std::string> deviations = [] {
    std::map<CellKey, std::string> d;
    d[{"tab:main.results", "Multiple Plant - Multiple Target", "Human", 3}] = typo;
    // Average rows whose last digit no single averaging rule reproduces: we print the mean of the
    // unrounded category values.
    static const std::string rounding = "the paper's average rounds its rounded cells";
    d[{"tab:main.results", "Average Over All Categories", "Human", 2}] = rounding;
    d[{"tab:main.results", "Average Over All Categories", "Human", 3}] = rounding;
    d[{"tab:ablation.robotcentric", "Average Over All Categories", "Human", 2}] = rounding;
    d[{"tab:ablation.robotcentric", "Average Over All Categories", "Zero-Shot VLM", 4}] = rounding;
    for (const char* op : {"Zero-Shot VLM", "Few-Shot VLM"}) {
      for (const char* category : {"Single Plant - Single Target", "Average Over All Categories"}) {
        for (int column : {1, 2, 3, 4})
          d[{"tab:ablation.polar.actions", category, op, column}] = polar;
      }
    }
    return d;
  }();
  return deviations;
}

class PaperTablesTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    const fs::path seed = fs::path(HORTI_SHARED_DIR) / "seed";
    const fs::path release = seed / "authors-release";
    const fs::path paper = seed / "paper" / "000_2efddda421577d90.txt";
    if (!fs::exists(release / "vlm_tasks_summary.yaml") || !fs::exists(paper)) return;
    tables_ = new std::vector<Table>(ImportAndBuild(release, "a"));
    second_ = new std::vector<Table>(ImportAndBuild(release, "b"));
    paper_ = new std::map<std::string, LatexTable>(
        ParseLatexTables(ReadFileOrThrow(paper, "paper text")));
  }
  // Imports the release into a new database and builds the paper's tables from it.
  static std::vector<Table> ImportAndBuild(const fs::path& release, const std::string& name) {
    const fs::path db =
        fs::temp_directory_path() / ("paper_tables_" + std::to_string(getpid()) + name);
    fs::remove(db);
    std::vector<Table> tables;
    {
      store::Store store = store::Store::Open(db.string());
      store::ImportAuthorsRelease(store, (release / "human_tasks_summary.yaml").string(),
                                  (release / "vlm_tasks_summary.yaml").string());
      tables = BuildPaperReport(store.LoadEpisodes(), {});
    }
    fs::remove(db);
    return tables;
  }
  static void TearDownTestSuite() {
    delete tables_;
    delete second_;
    delete paper_;
  }
  void SetUp() override {
    if (tables_ == nullptr) GTEST_SKIP() << "the authors' release or the paper text is absent";
  }

  static std::vector<Table>* tables_;
  static std::vector<Table>* second_;  // from a second import
  static std::map<std::string, LatexTable>* paper_;
};

std::vector<Table>* PaperTablesTest::tables_ = nullptr;
std::vector<Table>* PaperTablesTest::second_ = nullptr;
std::map<std::string, LatexTable>* PaperTablesTest::paper_ = nullptr;

TEST_F(PaperTablesTest, SameTablesInThePapersOrder) {
  const std::vector<std::string> expected = {
      "tab:main.results",        "tab:complex.polyculture",    "tab:simple.polyculture",
      "tab:monoculture.results", "tab:ablation.polar.actions", "tab:ablation.robotcentric"};
  ASSERT_EQ(tables_->size(), expected.size());
  for (size_t i = 0; i < expected.size(); ++i) {
    EXPECT_EQ((*tables_)[i].label, expected[i]);
    ASSERT_EQ(paper_->count(expected[i]), 1u) << expected[i];
    EXPECT_EQ((*tables_)[i].caption, paper_->at(expected[i]).caption);
  }
  // The paper's other result table is the real-world one, which no released data cover.
  for (const auto& [label, table] : *paper_) {
    if (!table.results || label == "tab:real-world-results") continue;
    EXPECT_NE(std::find(expected.begin(), expected.end(), label), expected.end()) << label;
  }
  EXPECT_EQ(paper_->count("tab:real-world-results"), 1u);
}

TEST_F(PaperTablesTest, EveryPrintedNumberMatchesOrIsAKnownDeviation) {
  const std::map<std::string, LatexTable> ours = ParseLatexTables(Render(*tables_, Format::kLatex));
  int compared = 0;
  std::set<CellKey> deviating;
  for (const Table& table : *tables_) {
    const LatexTable& paper = paper_->at(table.label);
    const LatexTable& mine = ours.at(table.label);
    ASSERT_EQ(mine.rows.size(), paper.rows.size()) << table.label;
    for (size_t r = 0; r < paper.rows.size(); ++r) {
      const LatexRow& p = paper.rows[r];
      const LatexRow& m = mine.rows[r];
      EXPECT_EQ(m.category, p.category) << table.label << " row " << r;
      EXPECT_EQ(m.operator_label, p.operator_label) << table.label << " row " << r;
      ASSERT_EQ(m.cells.size(), p.cells.size()) << table.label << " row " << r;
      for (size_t c = 0; c < p.cells.size(); ++c) {
        ++compared;
        const CellKey key{table.label, p.category, p.operator_label, static_cast<int>(c)};
        const bool known = KnownDeviations().count(key) != 0;
        const std::string printed = AsPrinted(m.cells[c], p.cells[c]);
        if (printed != p.cells[c]) deviating.insert(key);
        if (known) {
          EXPECT_NE(printed, p.cells[c])
              << "listed as a deviation but matches: " << table.label << " / " << p.category
              << " / " << p.operator_label << " / column " << c;
        } else {
          EXPECT_EQ(printed, p.cells[c]) << table.label << " / " << p.category << " / "
                                         << p.operator_label << " / column " << c;
        }
      }
    }
  }
  EXPECT_EQ(compared, 5 * (8 + 8 + 8 + 8 + 15 + 15) + 5 * 2) << "every cell of six tables";
  EXPECT_EQ(deviating.size(), KnownDeviations().size());
}

// Each deviating cell is named in a note under its table, with the paper's value.
TEST_F(PaperTablesTest, TheReportExplainsEachDeviation) {
  for (const auto& [key, reason] : KnownDeviations()) {
    const auto& [label, category, op, column] = key;
    const LatexTable& paper = paper_->at(label);
    std::string paper_cell;
    for (const LatexRow& row : paper.rows) {
      if (row.category == category && row.operator_label == op) paper_cell = row.cells[column];
    }
    ASSERT_FALSE(paper_cell.empty());
    std::string plain = paper_cell;
    if (const size_t at = plain.find("$\\pm$"); at != std::string::npos) {
      plain.replace(at, 5, " ± ");
    }
    const std::string needle = op + " / " + category + " / ";
    bool found = false;
    for (const Table& table : *tables_) {
      if (table.label != label) continue;
      for (const std::string& note : table.notes) {
        const size_t at = note.find(needle);
        found = found || (at != std::string::npos &&
                          note.find("the paper prints " + plain, at) != std::string::npos);
      }
    }
    EXPECT_TRUE(found) << "no note for " << label << " / " << category << " / " << op
                       << " / column " << column << " (" << reason << ")";
  }
}

TEST_F(PaperTablesTest, UnreferencedSplTermsAreReported) {
  // Three zero-shot single-plant single-target successes have no successful human run of their
  // task (Table II's 60.84 counts them 0).
  const Table& main = tables_->front();
  bool found = false;
  for (const std::string& note : main.notes) {
    found =
        found || note.find("Zero-Shot VLM, Single Plant - Single Target: 3") != std::string::npos;
  }
  EXPECT_TRUE(found);
  bool unused = false;
  for (const std::string& note : tables_->back().notes) {
    unused = unused || note.find("20 episodes of the database are in none of these tables") !=
                           std::string::npos;
  }
  EXPECT_TRUE(unused) << "the 20 few-shot runs on the ground-truth map are in no table";
}

TEST_F(PaperTablesTest, OutputIsDeterministic) {
  for (Format format : {Format::kMarkdown, Format::kLatex, Format::kCsv}) {
    EXPECT_EQ(Render(*tables_, format), Render(*second_, format));
  }
}

}  // namespace
}  // namespace horti::reports
