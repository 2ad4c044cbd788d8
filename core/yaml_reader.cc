#include "core/yaml_reader.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <type_traits>

#include "core/error.h"
#include "core/file_io.h"
#include "core/text_format.h"

namespace horti {
namespace {

std::string Join(const std::string& path, std::string_view key) {
  return path.empty() ? std::string(key) : path + "." + std::string(key);
}

std::string LineSuffix(int line) { return line > 0 ? " (line " + std::to_string(line) + ")" : ""; }

int LineOf(const YAML::Node& node) {
  const int line = node.Mark().line;
  return line >= 0 ? line + 1 : 0;
}

// A mapping's entries as (key, value) pairs, in document order.
std::vector<std::pair<YAML::Node, YAML::Node>> MapEntries(const YAML::Node& map) {
  std::vector<std::pair<YAML::Node, YAML::Node>> out;
  for (const auto& kv : map) out.emplace_back(kv.first, kv.second);
  return out;
}

// What each As<T> accepts, for its error message.
template <typename T>
constexpr const char* kExpected = "a number";
template <>
constexpr const char* kExpected<bool> = "true or false";
template <>
constexpr const char* kExpected<int> = "an integer";
template <>
constexpr const char* kExpected<int64_t> = "an integer";
template <>
constexpr const char* kExpected<uint64_t> = "a non-negative integer";

template <typename T>
std::string Print(T value) {
  if constexpr (std::is_floating_point_v<T>) {
    return FormatNumber(value);
  } else {
    return std::to_string(value);
  }
}

}  // namespace

struct YamlNode::Impl {
  YAML::Node node;
  std::string source;
  std::string path;
  // The line of the node's key when it has one (an empty value's own mark is the next token's),
  // else the node's own.
  int line = 0;

  YamlNode Child(const YAML::Node& child, std::string child_path, int child_line) const {
    return YamlNode(std::make_unique<Impl>(Impl{child, source, std::move(child_path), child_line}));
  }
  YamlNode Child(const YAML::Node& child, std::string child_path) const {
    return Child(child, std::move(child_path), LineOf(child));
  }

  // Throws for a key that is not a scalar (null reads as "null", as yaml-cpp spells it).
  std::string KeyText(const YAML::Node& key) const {
    if (key.IsNull()) return "null";
    if (!key.IsScalar()) Child(key, path).Fail("a key must be a string");
    return key.Scalar();
  }

  void RequireMap(const YamlNode& self) const {
    if (!node.IsMap()) self.Fail("must be a mapping, got " + self.Quoted());
  }

  // The entry with `key`, or nullopt; throws when the key appears twice.
  std::optional<std::pair<YAML::Node, YAML::Node>> FindEntry(const YamlNode& self,
                                                             std::string_view key) const {
    RequireMap(self);
    std::optional<std::pair<YAML::Node, YAML::Node>> found;
    for (const auto& [k, v] : MapEntries(node)) {
      if (KeyText(k) != key) continue;
      if (found) Child(k, Join(path, key)).Fail("duplicate key");
      found.emplace(k, v);
    }
    return found;
  }
};

YamlNode::YamlNode(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
YamlNode::YamlNode(const YamlNode& other) : impl_(std::make_unique<Impl>(*other.impl_)) {}
YamlNode& YamlNode::operator=(const YamlNode& other) {
  if (this != &other) impl_ = std::make_unique<Impl>(*other.impl_);
  return *this;
}
YamlNode::YamlNode(YamlNode&& other) noexcept = default;
YamlNode& YamlNode::operator=(YamlNode&& other) noexcept = default;
YamlNode::~YamlNode() = default;

const std::string& YamlNode::source() const { return impl_->source; }
const std::string& YamlNode::path() const { return impl_->path; }
int YamlNode::line() const { return impl_->line; }

bool YamlNode::IsNull() const { return impl_->node.IsNull(); }
bool YamlNode::IsScalar() const { return impl_->node.IsScalar(); }
bool YamlNode::IsMap() const { return impl_->node.IsMap(); }
bool YamlNode::IsSequence() const { return impl_->node.IsSequence(); }
bool YamlNode::IsQuoted() const { return IsScalar() && impl_->node.Tag() == "!"; }

void YamlNode::Fail(std::string_view problem) const {
  throw InputError(impl_->source, impl_->path, std::string(problem) + LineSuffix(line()));
}

void YamlNode::FailAt(std::string_view field, std::string_view problem) const {
  // Walks "key", "[i]" and "." parts as far as the document has them. reset() rebinds a
  // yaml-cpp handle; its operator= would rewrite the document.
  YAML::Node at(impl_->node);
  int line = impl_->line;
  std::string_view rest = field;
  auto step_key = [&](std::string_view key) {
    if (!at.IsMap()) return false;
    for (const auto& [k, v] : MapEntries(at)) {
      if (k.IsScalar() && k.Scalar() == key) {
        at.reset(v);
        line = LineOf(k);
        return true;
      }
    }
    return false;
  };
  auto step_index = [&]() {
    const size_t close = rest.find(']');
    if (close == std::string_view::npos || close == 1) return false;
    const std::string_view digits = rest.substr(1, close - 1);
    if (!std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '0' && c <= '9'; })) {
      return false;
    }
    const size_t index = std::stoul(std::string(digits));
    if (!at.IsSequence() || index >= at.size()) return false;
    const YAML::Node& seq = at;  // the const operator[] never adds a node
    at.reset(seq[index]);
    line = LineOf(at);
    rest.remove_prefix(close + 1);
    return true;
  };
  while (!rest.empty()) {
    const size_t end = std::min(rest.find_first_of(".["), rest.size());
    if (end > 0 && !step_key(rest.substr(0, end))) break;
    rest.remove_prefix(end);
    bool indexed = true;
    while (indexed && !rest.empty() && rest.front() == '[') indexed = step_index();
    if (!indexed || rest.empty() || rest.front() != '.') break;
    rest.remove_prefix(1);
  }
  throw InputError(impl_->source, Join(impl_->path, field),
                   std::string(problem) + LineSuffix(line));
}

std::string YamlNode::Quoted() const {
  if (IsScalar()) return "'" + impl_->node.Scalar() + "'";
  if (IsSequence()) return "a list";
  if (IsMap()) return "a mapping";
  return "null";
}

template <typename T>
T YamlNode::As() const {
  const YAML::Node& node = impl_->node;
  if constexpr (std::is_same_v<T, std::string>) {
    if (!node.IsScalar()) Fail("must be a string, got " + Quoted());
    return node.Scalar();
  } else {
    // yaml-cpp's own conversions, so that numbers and booleans read as they always have.
    T value{};
    bool ok = node.IsScalar();
    if (ok) {
      try {
        value = node.as<T>();
      } catch (const YAML::BadConversion&) {
        ok = false;
      }
    }
    if (!ok) Fail(std::string("must be ") + kExpected<T> + ", got " + Quoted());
    if constexpr (std::is_floating_point_v<T>) {
      if (!std::isfinite(value)) Fail("must be a finite number, got " + Quoted());
    }
    return value;
  }
}

template <typename T>
T YamlNode::AtLeast(T lo) const {
  const T value = As<T>();
  if (!(value >= lo)) Fail("must be >= " + Print(lo) + ", got " + impl_->node.Scalar());
  return value;
}

template <typename T>
T YamlNode::InRange(T lo, T hi) const {
  const T value = As<T>();
  if (!(value >= lo && value <= hi)) {
    Fail("must be in [" + Print(lo) + ", " + Print(hi) + "], got " + impl_->node.Scalar());
  }
  return value;
}

template std::string YamlNode::As<std::string>() const;
template bool YamlNode::As<bool>() const;
template int YamlNode::As<int>() const;
template int64_t YamlNode::As<int64_t>() const;
template uint64_t YamlNode::As<uint64_t>() const;
template double YamlNode::As<double>() const;
template int YamlNode::AtLeast<int>(int) const;
template int64_t YamlNode::AtLeast<int64_t>(int64_t) const;
template double YamlNode::AtLeast<double>(double) const;
template int YamlNode::InRange<int>(int, int) const;
template int64_t YamlNode::InRange<int64_t>(int64_t, int64_t) const;
template double YamlNode::InRange<double>(double, double) const;

void YamlNode::ForbidUnknownKeys(const std::vector<std::string>& known) const {
  impl_->RequireMap(*this);
  std::set<std::string> seen;
  for (const auto& [k, v] : MapEntries(impl_->node)) {
    const std::string key = impl_->KeyText(k);
    if (!seen.insert(key).second) impl_->Child(k, Join(impl_->path, key)).Fail("duplicate key");
    if (std::find(known.begin(), known.end(), key) != known.end()) continue;
    std::vector<std::string> sorted = known;
    std::sort(sorted.begin(), sorted.end());
    std::string list;
    for (const std::string& name : sorted) list += (list.empty() ? "" : ", ") + name;
    impl_->Child(k, Join(impl_->path, key)).Fail("unknown key (known: " + list + ")");
  }
}

bool YamlNode::Has(std::string_view key) const { return impl_->FindEntry(*this, key).has_value(); }

std::optional<YamlNode> YamlNode::Find(std::string_view key) const {
  const auto entry = impl_->FindEntry(*this, key);
  if (!entry) return std::nullopt;
  return impl_->Child(entry->second, Join(impl_->path, key), LineOf(entry->first));
}

YamlNode YamlNode::At(std::string_view key) const {
  std::optional<YamlNode> value = Find(key);
  if (!value) {
    throw InputError(impl_->source, Join(impl_->path, key),
                     "missing required key" + LineSuffix(line()));
  }
  return std::move(*value);
}

std::vector<std::pair<std::string, YamlNode>> YamlNode::Entries() const {
  impl_->RequireMap(*this);
  std::vector<std::pair<std::string, YamlNode>> out;
  std::set<std::string> seen;
  for (const auto& [k, v] : MapEntries(impl_->node)) {
    std::string key = impl_->KeyText(k);
    if (!seen.insert(key).second) impl_->Child(k, Join(impl_->path, key)).Fail("duplicate key");
    YamlNode value = impl_->Child(v, Join(impl_->path, key), LineOf(k));
    out.emplace_back(std::move(key), std::move(value));
  }
  return out;
}

std::vector<YamlNode> YamlNode::Items() const {
  if (!IsSequence()) Fail("must be a list, got " + Quoted());
  const YAML::Node& seq = impl_->node;
  std::vector<YamlNode> out;
  for (size_t i = 0; i < seq.size(); ++i) {
    out.push_back(impl_->Child(seq[i], impl_->path + "[" + std::to_string(i) + "]"));
  }
  return out;
}

YamlNode ParseYaml(const std::string& text, const std::string& source) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw InputError(source, "",
                     "malformed YAML at line " + std::to_string(e.mark.line + 1) + ": " + e.msg);
  }
  return YamlNode(std::make_unique<YamlNode::Impl>(YamlNode::Impl{root, source, "", LineOf(root)}));
}

YamlNode LoadYamlFile(const std::filesystem::path& path, const std::string& what) {
  return ParseYaml(ReadFileOrThrow(path, what), path.string());
}

}  // namespace horti
