#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>

#include "agent/vlm/model_client.h"

namespace horti::agent::vlm {

// How model calls meet the record of earlier calls:
//   live            always ask the server; record nothing
//   record          always ask the server; store every successful exchange (replacing any earlier)
//   replay          never touch the network; answer from the record; a miss is an infra error
//   record-missing  answer from the record when it has the request, otherwise ask and store
enum class LlmMode { kLive, kRecord, kReplay, kRecordMissing };

const char* LlmModeName(LlmMode mode);
// Parses "live" | "record" | "replay" | "record-missing"; InputError naming `source` otherwise.
LlmMode ParseLlmMode(const std::string& text, const std::string& source);

// What is known about a recorded exchange besides its bodies.
struct ModelCallMeta {
  std::string model;
  int http_status = 0;
  double latency_s = 0;
  int attempts = 0;
  int64_t prompt_tokens = 0;
  int64_t completion_tokens = 0;
};

// Storage of model exchanges keyed by RequestKey (SHA-256 of the canonical request). The results
// database implements it in production; InMemoryModelCallCache serves tests.
class ModelCallCache {
 public:
  virtual ~ModelCallCache() = default;
  // The recorded response body for `key`, if any.
  virtual std::optional<std::string> Find(const std::string& key) = 0;
  // Stores (or replaces) the exchange under `key`.
  virtual void Put(const std::string& key, const std::string& canonical_request_json,
                   const std::string& response_json, const ModelCallMeta& meta) = 0;
};

class InMemoryModelCallCache final : public ModelCallCache {
 public:
  struct Entry {
    std::string canonical_request_json;
    std::string response_json;
    ModelCallMeta meta;
  };
  std::optional<std::string> Find(const std::string& key) override;
  void Put(const std::string& key, const std::string& canonical_request_json,
           const std::string& response_json, const ModelCallMeta& meta) override;
  const std::map<std::string, Entry>& entries() const { return entries_; }

 private:
  std::map<std::string, Entry> entries_;
};

// Wraps `live` (which may be null in replay mode) with the record/replay behaviour of `mode`.
// `cache` must outlive the client and is required unless mode is kLive. Every response carries
// its key; a response answered from the record has from_record = true and attempts = 0.
std::unique_ptr<ModelClient> MakeRecordReplayClient(LlmMode mode, ModelCallCache* cache,
                                                    std::unique_ptr<ModelClient> live);

}  // namespace horti::agent::vlm
