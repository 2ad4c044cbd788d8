#pragma once

#include <optional>
#include <string>

#include "agent/vlm/model_call_cache.h"
#include "harness/store/store.h"

namespace horti::episode {

// The VLM's record/replay cache on the results database (table model_calls): a replay run reads
// the exchanges a record run wrote, keyed by the SHA-256 of the canonical request.
class StoreModelCallCache final : public agent::vlm::ModelCallCache {
 public:
  explicit StoreModelCallCache(store::Store& store) : store_(store) {}
  std::optional<std::string> Find(const std::string& key) override;
  void Put(const std::string& key, const std::string& canonical_request_json,
           const std::string& response_json, const agent::vlm::ModelCallMeta& meta) override;

 private:
  store::Store& store_;
};

}  // namespace horti::episode
