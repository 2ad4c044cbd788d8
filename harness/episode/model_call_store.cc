#include "harness/episode/model_call_store.h"

namespace horti::episode {

std::optional<std::string> StoreModelCallCache::Find(const std::string& key) {
  // The canonical request already holds the episode's repeat index, so one answer per key.
  auto call = store_.FindModelCall(key, 0);
  if (!call) return std::nullopt;
  return call->response_json;
}

void StoreModelCallCache::Put(const std::string& key, const std::string& canonical_request_json,
                              const std::string& response_json,
                              const agent::vlm::ModelCallMeta& meta) {
  store::ModelCallRecord r;
  r.request_hash = key;
  r.repeat = 0;
  r.model = meta.model;
  r.request_json = canonical_request_json;
  r.response_json = response_json;
  r.http_status = meta.http_status;
  r.latency_ms = meta.latency_s * 1000.0;
  r.prompt_tokens = meta.prompt_tokens;
  r.completion_tokens = meta.completion_tokens;
  store_.PutModelCall(r);
}

}  // namespace horti::episode
