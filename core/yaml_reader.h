#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace horti {

// One node of a parsed YAML document, with where it came from: the document's source (a file
// path, "builtin:few_shot"), the node's field path from the root ("rows[3].spacing_m"; "" for the
// root, "[2]" for an item of a root list) and its line. Every YAML file kind (scenes, prompt
// packs, price tables, detector settings, mock scripts, the authors' summaries) is read through
// it, so every bad value is reported the same way: one InputError
//   <source>: <path>: <problem> (line N)
// that names the file, the field, the offending value and the 1-based line, e.g.
//   scenes/mono.yaml: rows[3].spacing_m: must be a number, got 'wide' (line 12)
// A node is a small read-only handle that keeps its document alive; copies are cheap.
class YamlNode {
 public:
  YamlNode(const YamlNode& other);
  YamlNode& operator=(const YamlNode& other);
  YamlNode(YamlNode&& other) noexcept;
  YamlNode& operator=(YamlNode&& other) noexcept;
  ~YamlNode();

  const std::string& source() const;
  const std::string& path() const;
  // 1-based line where the node starts; 0 when unknown.
  int line() const;

  bool IsNull() const;  // `~`, `null`, or nothing after `key:`
  bool IsScalar() const;
  bool IsMap() const;
  bool IsSequence() const;
  // A scalar written in quotes ('30', "true") or as a block scalar (| or >): YAML's string
  // whatever its text, where a plain 30 or true may be read as a number or a boolean.
  bool IsQuoted() const;

  // Throws InputError "<source>: <path>: <problem> (line N)".
  [[noreturn]] void Fail(std::string_view problem) const;
  // The same for a field below this node, e.g. FailAt("rows[0].count", ...) on the root: names
  // "<path>.<field>" and the line of the deepest node of that path present in the document
  // (text after the last resolvable part, as in "rows[0] plant 2", keeps rows[0]'s line).
  [[noreturn]] void FailAt(std::string_view field, std::string_view problem) const;

  // The value for messages: 'text' for a scalar (quoted), null, a list or a mapping.
  std::string Quoted() const;

  // ---- Scalars.
  // The scalar converted to T, one of: std::string (the text as written, not null), bool (true,
  // false, yes, no, on, off in YAML's spellings), int, int64_t, uint64_t (decimal, 0x.. hex or
  // 0.. octal; no sign for uint64_t), double (finite: .inf and .nan are errors). Anything else
  // throws, e.g. "must be a number, got 'wide'" or "must be an integer, got a list".
  template <typename T>
  T As() const;
  // As<T>(), then "must be >= lo, got <value>" unless lo <= value (T: int, int64_t, double).
  template <typename T>
  T AtLeast(T lo) const;
  // As<T>(), then "must be in [lo, hi], got <value>" unless lo <= value <= hi.
  template <typename T>
  T InRange(T lo, T hi) const;

  // ---- Mappings. Each throws "must be a mapping, got ..." when this node is not one, and
  // "duplicate key" when a key it looks at appears twice.
  // Throws "unknown key (known: a, b, c)", at the key's line, for a key not in `known`.
  void ForbidUnknownKeys(const std::vector<std::string>& known) const;
  bool Has(std::string_view key) const;  // also when the value is null
  // The value at `key`; throws "missing required key" (at this mapping's line) when absent.
  YamlNode At(std::string_view key) const;
  std::optional<YamlNode> Find(std::string_view key) const;
  // At(key).As<T>().
  template <typename T>
  T Get(std::string_view key) const {
    return At(key).As<T>();
  }
  // At(key).As<T>(), or `fallback` when the key is absent.
  template <typename T>
  T Get(std::string_view key, T fallback) const {
    const std::optional<YamlNode> value = Find(key);
    return value ? value->As<T>() : std::move(fallback);
  }
  template <typename T>
  std::optional<T> Optional(std::string_view key) const {
    const std::optional<YamlNode> value = Find(key);
    if (!value) return std::nullopt;
    return value->As<T>();
  }
  // Keys (as text) and values in document order, for mappings whose keys are data (model
  // names, crops, header names). Throws on a key that is not a scalar or appears twice.
  std::vector<std::pair<std::string, YamlNode>> Entries() const;

  // ---- Sequences. Throws "must be a list, got ..." when this node is not one.
  std::vector<YamlNode> Items() const;

 private:
  struct Impl;
  explicit YamlNode(std::unique_ptr<Impl> impl);
  friend YamlNode ParseYaml(const std::string& text, const std::string& source);

  std::unique_ptr<Impl> impl_;
};

// Parses one YAML document; `source` names it in every error. A syntax error throws InputError
// "<source>: malformed YAML at line N: <reason>". An empty document is a null root.
YamlNode ParseYaml(const std::string& text, const std::string& source);

// Reads the file (InputError "<path>: cannot read <what>") and parses it with its path as source.
YamlNode LoadYamlFile(const std::filesystem::path& path, const std::string& what);

}  // namespace horti
