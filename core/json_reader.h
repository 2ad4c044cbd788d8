#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

#include "core/error.h"

namespace horti {

// Strict reader of one JSON object in a user's file: every accessor names the file and the field
// path in its InputError, and Finish() rejects keys nobody asked for. Header-only on purpose: it
// is the one place where modules that read JSON files share nlohmann's types.
class JsonObjectReader {
 public:
  // `path` is the object's field path in the file ("tasks[3].start"; "" for the root).
  JsonObjectReader(const nlohmann::json& j, std::string source, std::string path)
      : j_(j), source_(std::move(source)), path_(std::move(path)) {
    if (!j_.is_object()) Fail(path_, "must be an object, got " + Shorten(j_.dump()));
  }

  [[noreturn]] void Fail(const std::string& field, const std::string& problem) const {
    throw InputError(source_, field, problem);
  }
  std::string Field(const std::string& key) const {
    return path_.empty() ? key : path_ + "." + key;
  }
  const std::string& source() const { return source_; }
  bool Has(const std::string& key) const { return j_.contains(key); }

  const nlohmann::json& Get(const std::string& key) {
    seen_.insert(key);
    auto it = j_.find(key);
    if (it == j_.end()) Fail(Field(key), "missing required key");
    return *it;
  }
  double Number(const std::string& key) {
    const nlohmann::json& v = Get(key);
    if (!v.is_number()) Fail(Field(key), "must be a number, got " + Shorten(v.dump()));
    return v.get<double>();
  }
  int64_t Integer(const std::string& key) {
    const nlohmann::json& v = Get(key);
    if (!v.is_number_integer()) Fail(Field(key), "must be an integer, got " + Shorten(v.dump()));
    return v.get<int64_t>();
  }
  bool Bool(const std::string& key) {
    const nlohmann::json& v = Get(key);
    if (!v.is_boolean()) Fail(Field(key), "must be true or false, got " + Shorten(v.dump()));
    return v.get<bool>();
  }
  std::string String(const std::string& key) {
    const nlohmann::json& v = Get(key);
    if (!v.is_string()) Fail(Field(key), "must be a string, got " + Shorten(v.dump()));
    return v.get<std::string>();
  }
  const nlohmann::json& Array(const std::string& key) {
    const nlohmann::json& v = Get(key);
    if (!v.is_array()) Fail(Field(key), "must be a list, got " + Shorten(v.dump()));
    return v;
  }
  std::vector<std::string> Strings(const std::string& key) {
    const nlohmann::json& v = Array(key);
    std::vector<std::string> out;
    for (size_t i = 0; i < v.size(); ++i) {
      if (!v[i].is_string()) {
        Fail(Field(key) + "[" + std::to_string(i) + "]",
             "must be a string, got " + Shorten(v[i].dump()));
      }
      out.push_back(v[i].get<std::string>());
    }
    return out;
  }
  void Finish() const {
    for (auto it = j_.begin(); it != j_.end(); ++it) {
      if (!seen_.count(it.key())) Fail(Field(it.key()), "unknown key");
    }
  }

 private:
  static std::string Shorten(std::string text) {
    if (text.size() > 60) text = text.substr(0, 57) + "...";
    return text;
  }
  const nlohmann::json& j_;
  std::string source_, path_;
  std::set<std::string> seen_;
};

}  // namespace horti
