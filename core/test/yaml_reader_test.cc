#include "core/yaml_reader.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "core/error.h"

namespace horti {
namespace {

constexpr const char* kDoc = R"(name: tiny
seed: 7
rows:
  - name: r1
    spacing_m: 0.5
    yaws_deg: [0, 90, 180]
  - name: r2
    spacing_m: wide
    yaws_deg: [0, 90, east]
limits: {low: -1, high: 1.5, count: 12}
)";

// The message of the InputError that `read` throws, or "" when it throws none.
template <typename F>
std::string ErrorOf(F read) {
  try {
    read();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(YamlReaderTest, ReadsScalarsMappingsAndLists) {
  const YamlNode root = ParseYaml(kDoc, "cfg.yaml");
  EXPECT_EQ(root.Get<std::string>("name"), "tiny");
  EXPECT_EQ(root.Get<uint64_t>("seed"), 7u);
  EXPECT_EQ(root.Get<int>("absent", 3), 3);
  EXPECT_FALSE(root.Optional<double>("absent").has_value());
  const std::vector<YamlNode> rows = root.At("rows").Items();
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[1].path(), "rows[1]");
  EXPECT_EQ(rows[1].line(), 7);
  EXPECT_DOUBLE_EQ(rows[0].Get<double>("spacing_m"), 0.5);
  EXPECT_EQ(rows[0].At("yaws_deg").Items()[2].As<int>(), 180);
  std::vector<std::string> keys;
  for (const auto& [key, value] : root.At("limits").Entries()) keys.push_back(key);
  EXPECT_EQ(keys, (std::vector<std::string>{"low", "high", "count"}));
}

TEST(YamlReaderTest, UnknownKeyNamesFileLineFieldAndTheKnownKeys) {
  const YamlNode root = ParseYaml(kDoc, "cfg.yaml");
  EXPECT_EQ(ErrorOf([&] {
              root.At("limits").ForbidUnknownKeys({"low", "high"});
            }),
            "cfg.yaml: limits.count: unknown key (known: high, low) (line 10)");
  EXPECT_EQ(ErrorOf([&] { root.ForbidUnknownKeys({"name", "seed", "rows", "limits"}); }), "");
}

TEST(YamlReaderTest, WrongTypeNamesFileLineFieldAndValue) {
  const YamlNode root = ParseYaml(kDoc, "cfg.yaml");
  const YamlNode r2 = root.At("rows").Items()[1];
  EXPECT_EQ(ErrorOf([&] { r2.Get<double>("spacing_m"); }),
            "cfg.yaml: rows[1].spacing_m: must be a number, got 'wide' (line 8)");
  EXPECT_EQ(ErrorOf([&] { root.Get<int>("name"); }),
            "cfg.yaml: name: must be an integer, got 'tiny' (line 1)");
  EXPECT_EQ(ErrorOf([&] { root.Get<std::string>("rows"); }),
            "cfg.yaml: rows: must be a string, got a list (line 3)");
  EXPECT_EQ(ErrorOf([&] { root.At("limits").Get<bool>("count"); }),
            "cfg.yaml: limits.count: must be true or false, got '12' (line 10)");
  EXPECT_EQ(ErrorOf([&] { root.At("name").Items(); }),
            "cfg.yaml: name: must be a list, got 'tiny' (line 1)");
  EXPECT_EQ(ErrorOf([&] { root.At("rows").At("x"); }),
            "cfg.yaml: rows: must be a mapping, got a list (line 3)");
}

TEST(YamlReaderTest, NestedSequencePathIsNamed) {
  const YamlNode root = ParseYaml(kDoc, "cfg.yaml");
  const YamlNode yaws = root.At("rows").Items()[1].At("yaws_deg");
  EXPECT_EQ(ErrorOf([&] {
              for (const YamlNode& yaw : yaws.Items()) yaw.As<double>();
            }),
            "cfg.yaml: rows[1].yaws_deg[2]: must be a number, got 'east' (line 9)");
}

TEST(YamlReaderTest, OutOfRangeNamesFileLineFieldAndValue) {
  const YamlNode limits = ParseYaml(kDoc, "cfg.yaml").At("limits");
  EXPECT_EQ(ErrorOf([&] { limits.At("low").AtLeast(0.0); }),
            "cfg.yaml: limits.low: must be >= 0, got -1 (line 10)");
  EXPECT_EQ(ErrorOf([&] { limits.At("high").InRange(0.0, 1.0); }),
            "cfg.yaml: limits.high: must be in [0, 1], got 1.5 (line 10)");
  EXPECT_EQ(ErrorOf([&] { limits.At("count").InRange<int64_t>(0, 10); }),
            "cfg.yaml: limits.count: must be in [0, 10], got 12 (line 10)");
  EXPECT_EQ(limits.At("count").AtLeast(1), 12);
  EXPECT_EQ(ErrorOf([] { ParseYaml("x: .inf\n", "a.yaml").Get<double>("x"); }),
            "a.yaml: x: must be a finite number, got '.inf' (line 1)");
  EXPECT_EQ(ErrorOf([] { ParseYaml("x: -3\n", "a.yaml").Get<uint64_t>("x"); }),
            "a.yaml: x: must be a non-negative integer, got '-3' (line 1)");
}

TEST(YamlReaderTest, MissingKeyNamesTheMappingsLine) {
  const YamlNode root = ParseYaml(kDoc, "cfg.yaml");
  EXPECT_EQ(ErrorOf([&] { root.At("rows").Items()[1].Get<int>("count"); }),
            "cfg.yaml: rows[1].count: missing required key (line 7)");
  EXPECT_EQ(ErrorOf([&] { root.At("walls"); }), "cfg.yaml: walls: missing required key (line 1)");
}

TEST(YamlReaderTest, BadSyntaxNamesFileAndLine) {
  EXPECT_EQ(ErrorOf([] {
              ParseYaml("name: x\nwalls: [\n  {name: a", "bad.yaml");
            }).rfind("bad.yaml: malformed YAML at line 3: ", 0),
            0u);
  EXPECT_TRUE(ParseYaml("", "empty.yaml").IsNull());
}

TEST(YamlReaderTest, DuplicateKeyIsAnError) {
  const YamlNode root = ParseYaml("a: 1\nb: 2\na: 3\n", "d.yaml");
  EXPECT_EQ(ErrorOf([&] { root.Get<int>("a"); }), "d.yaml: a: duplicate key (line 3)");
  EXPECT_EQ(ErrorOf([&] {
              root.ForbidUnknownKeys({"a", "b"});
            }),
            "d.yaml: a: duplicate key (line 3)");
  EXPECT_EQ(ErrorOf([&] { root.Entries(); }), "d.yaml: a: duplicate key (line 3)");
}

TEST(YamlReaderTest, ScalarsReadAsYamlCppReadsThem) {
  const YamlNode root =
      ParseYaml("hex: 0x10\nyes: on\nquoted: '30'\nplain: 30\nblock: |\n  x\nnothing:\n", "s");
  EXPECT_EQ(root.Get<int>("hex"), 16);
  EXPECT_TRUE(root.Get<bool>("yes"));
  EXPECT_TRUE(root.At("quoted").IsQuoted());
  EXPECT_FALSE(root.At("plain").IsQuoted());
  EXPECT_TRUE(root.At("block").IsQuoted());
  EXPECT_EQ(root.Get<std::string>("block"), "x\n");
  EXPECT_TRUE(root.Has("nothing"));
  EXPECT_TRUE(root.At("nothing").IsNull());
  EXPECT_EQ(ErrorOf([&] { root.Get<std::string>("nothing"); }),
            "s: nothing: must be a string, got null (line 7)");
}

TEST(YamlReaderTest, FailAtNamesTheDeepestLineOfAPath) {
  const YamlNode root = ParseYaml(kDoc, "cfg.yaml");
  EXPECT_EQ(ErrorOf([&] { root.FailAt("rows[1].spacing_m", "must be > 0, got -1"); }),
            "cfg.yaml: rows[1].spacing_m: must be > 0, got -1 (line 8)");
  EXPECT_EQ(ErrorOf([&] { root.FailAt("rows[1] plant 2", "overlaps"); }),
            "cfg.yaml: rows[1] plant 2: overlaps (line 7)");
  EXPECT_EQ(ErrorOf([&] { root.FailAt("rows[5].name", "no such row"); }),
            "cfg.yaml: rows[5].name: no such row (line 3)");
}

TEST(YamlReaderTest, NodesOutliveTheirParentsAndFilesNameTheirPath) {
  std::vector<YamlNode> rows = ParseYaml(kDoc, "cfg.yaml").At("rows").Items();
  const YamlNode copy = rows[0];
  rows.clear();
  EXPECT_EQ(copy.Get<std::string>("name"), "r1");

  const auto path = std::filesystem::temp_directory_path() / "horti_yaml_reader_test.yaml";
  { std::ofstream(path) << "a: [1, 2]\n"; }
  const YamlNode file = LoadYamlFile(path, "test file");
  EXPECT_EQ(file.source(), path.string());
  EXPECT_EQ(file.At("a").Items()[1].As<int>(), 2);
  std::filesystem::remove(path);
  EXPECT_NE(ErrorOf([&] { LoadYamlFile(path, "test file"); }).find("cannot read test file"),
            std::string::npos);
}

}  // namespace
}  // namespace horti
