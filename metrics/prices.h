#pragma once

// A versioned, user-editable table of model prices, used at report time for a cost column.
// Format (YAML, unknown keys are errors):
//   version: 1
//   as_of: "2025-10-01"      # when the prices were taken
//   currency: USD
//   models:
//     gpt-4.1: {input_per_mtok: 2.00, output_per_mtok: 8.00}   # USD per million tokens

#include <map>
#include <optional>
#include <string>

#include "harness/store/store.h"

namespace horti::metrics {

struct ModelPrice {
  double input_usd_per_mtok = 0;
  double output_usd_per_mtok = 0;
};

struct PriceTable {
  int version = 1;
  std::string as_of;
  std::string currency = "USD";
  std::map<std::string, ModelPrice> models;
};

// Parses a price table; `source` names it in errors. Throws InputError naming the source, field
// and value for unknown keys, a missing field, a version other than 1, a currency other than USD
// or a negative price.
PriceTable ParsePriceTable(const std::string& yaml, const std::string& source);
PriceTable LoadPriceTable(const std::string& path);
// metrics/prices.yaml as shipped, built into the binary.
const char* DefaultPricesYaml();
PriceTable DefaultPriceTable();

// The episode's model cost in USD, or nullopt when it cannot be known: its model is not in the
// table, or only the total token count is recorded (the input/output split is needed). Episodes of
// agents without a model cost 0.
std::optional<double> EpisodeCostUsd(const store::EpisodeRow& episode, const PriceTable& prices);

}  // namespace horti::metrics
