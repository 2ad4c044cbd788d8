#include "metrics/prices.h"

#include <yaml-cpp/yaml.h>

#include <set>

#include "core/error.h"
#include "core/file_io.h"

namespace horti::metrics {
namespace {

void CheckKeys(const YAML::Node& node, const std::set<std::string>& allowed,
               const std::string& source, const std::string& where) {
  for (const auto& item : node) {
    const std::string key = item.first.as<std::string>();
    if (allowed.count(key) == 0) {
      throw InputError(source, where.empty() ? key : where + "." + key, "unknown key");
    }
  }
}

YAML::Node Required(const YAML::Node& node, const char* key, const std::string& source,
                    const std::string& where) {
  const YAML::Node value = node[key];
  if (!value) throw InputError(source, where.empty() ? key : where + "." + key, "missing");
  return value;
}

double Price(const YAML::Node& node, const char* key, const std::string& source,
             const std::string& where) {
  const YAML::Node value = Required(node, key, source, where);
  const std::string field = where + "." + key;
  double price = 0;
  try {
    price = value.as<double>();
  } catch (const YAML::Exception&) {
    throw InputError(source, field, "must be a number, got '" + value.as<std::string>() + "'");
  }
  if (!(price >= 0))
    throw InputError(source, field, "must be >= 0, got " + value.as<std::string>());
  return price;
}

}  // namespace

PriceTable ParsePriceTable(const std::string& yaml, const std::string& source) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml);
  } catch (const YAML::Exception& e) {
    throw InputError(source, "", std::string("not valid YAML: ") + e.what());
  }
  if (!root.IsMap()) throw InputError(source, "", "must be a mapping with version and models");
  CheckKeys(root, {"version", "as_of", "currency", "models"}, source, "");
  PriceTable table;
  const YAML::Node version = Required(root, "version", source, "");
  if (version.as<std::string>() != "1") {
    throw InputError(
        source, "version",
        "unsupported version '" + version.as<std::string>() + "' (this build reads version 1)");
  }
  if (root["as_of"]) table.as_of = root["as_of"].as<std::string>();
  if (root["currency"]) table.currency = root["currency"].as<std::string>();
  if (table.currency != "USD") {
    throw InputError(source, "currency", "only USD is supported, got '" + table.currency + "'");
  }
  const YAML::Node models = Required(root, "models", source, "");
  if (!models.IsMap()) throw InputError(source, "models", "must map model names to prices");
  for (const auto& item : models) {
    const std::string name = item.first.as<std::string>();
    const std::string where = "models." + name;
    if (!item.second.IsMap()) {
      throw InputError(source, where, "must have input_per_mtok and output_per_mtok");
    }
    CheckKeys(item.second, {"input_per_mtok", "output_per_mtok"}, source, where);
    table.models[name] = {Price(item.second, "input_per_mtok", source, where),
                          Price(item.second, "output_per_mtok", source, where)};
  }
  return table;
}

PriceTable LoadPriceTable(const std::string& path) {
  return ParsePriceTable(ReadFileOrThrow(path, "price table"), path);
}

PriceTable DefaultPriceTable() {
  return ParsePriceTable(DefaultPricesYaml(), "metrics/prices.yaml");
}

std::optional<double> EpisodeCostUsd(const store::EpisodeRow& episode, const PriceTable& prices) {
  if (episode.model.empty()) return 0.0;
  const auto it = prices.models.find(episode.model);
  if (it == prices.models.end()) return std::nullopt;
  if (episode.total_tokens > episode.prompt_tokens + episode.completion_tokens) return std::nullopt;
  return (static_cast<double>(episode.prompt_tokens) * it->second.input_usd_per_mtok +
          static_cast<double>(episode.completion_tokens) * it->second.output_usd_per_mtok) /
         1e6;
}

}  // namespace horti::metrics
