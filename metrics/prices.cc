#include "metrics/prices.h"

#include "core/error.h"
#include "core/file_io.h"
#include "core/yaml_reader.h"

namespace horti::metrics {

PriceTable ParsePriceTable(const std::string& yaml, const std::string& source) {
  const YamlNode root = ParseYaml(yaml, source);
  if (!root.IsMap()) root.Fail("must be a mapping with version and models");
  root.ForbidUnknownKeys({"version", "as_of", "currency", "models"});
  PriceTable table;
  const YamlNode version = root.At("version");
  if (version.As<std::string>() != "1") {
    version.Fail("unsupported version '" + version.As<std::string>() +
                 "' (this build reads version 1)");
  }
  table.as_of = root.Get<std::string>("as_of", table.as_of);
  table.currency = root.Get<std::string>("currency", table.currency);
  if (table.currency != "USD") {
    root.FailAt("currency", "only USD is supported, got '" + table.currency + "'");
  }
  const YamlNode models = root.At("models");
  if (!models.IsMap()) models.Fail("must map model names to prices");
  for (const auto& [name, prices] : models.Entries()) {
    if (!prices.IsMap()) prices.Fail("must have input_per_mtok and output_per_mtok");
    prices.ForbidUnknownKeys({"input_per_mtok", "output_per_mtok"});
    table.models[name] = {prices.At("input_per_mtok").AtLeast(0.0),
                          prices.At("output_per_mtok").AtLeast(0.0)};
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
