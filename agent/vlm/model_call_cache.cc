#include "agent/vlm/model_call_cache.h"

#include "core/error.h"

namespace horti::agent::vlm {
namespace {

class RecordReplayClient final : public ModelClient {
 public:
  RecordReplayClient(LlmMode mode, ModelCallCache* cache, std::unique_ptr<ModelClient> live)
      : mode_(mode), cache_(cache), live_(std::move(live)) {
    HORTI_CHECK(mode_ == LlmMode::kLive || cache_ != nullptr, "record/replay needs a cache");
    HORTI_CHECK(mode_ == LlmMode::kReplay || live_ != nullptr, "this mode needs a live client");
  }

  ChatResponse Complete(const ChatRequest& request) override {
    const std::string key = RequestKey(request);
    if (mode_ == LlmMode::kReplay || mode_ == LlmMode::kRecordMissing) {
      if (std::optional<std::string> body = cache_->Find(key)) return FromRecord(key, *body);
      if (mode_ == LlmMode::kReplay) {
        ChatResponse miss;
        miss.status = ChatResponse::Status::kReplayMiss;
        miss.key = key;
        miss.error = "replay: no recorded response for request key " + key;
        return miss;
      }
    }
    ChatResponse response = live_->Complete(request);
    response.key = key;
    if (mode_ != LlmMode::kLive && response.status == ChatResponse::Status::kOk) {
      cache_->Put(key, CanonicalRequestJson(request), response.raw_json,
                  {request.model, response.http_status, response.latency_s, response.attempts,
                   response.prompt_tokens, response.completion_tokens});
    }
    return response;
  }

 private:
  static ChatResponse FromRecord(const std::string& key, const std::string& body) {
    ChatResponse r;
    r.key = key;
    r.from_record = true;
    r.raw_json = body;
    r.http_status = 200;
    const std::string problem = ParseChatCompletion(body, r);
    if (!problem.empty()) {
      r.status = ChatResponse::Status::kFatal;
      r.error = "recorded response for key " + key + " is unusable: " + problem;
    }
    return r;
  }

  LlmMode mode_;
  ModelCallCache* cache_;
  std::unique_ptr<ModelClient> live_;
};

}  // namespace

const char* LlmModeName(LlmMode mode) {
  switch (mode) {
    case LlmMode::kLive:
      return "live";
    case LlmMode::kRecord:
      return "record";
    case LlmMode::kReplay:
      return "replay";
    case LlmMode::kRecordMissing:
      return "record-missing";
  }
  HORTI_UNREACHABLE("bad mode");
}

LlmMode ParseLlmMode(const std::string& text, const std::string& source) {
  for (LlmMode m : {LlmMode::kLive, LlmMode::kRecord, LlmMode::kReplay, LlmMode::kRecordMissing}) {
    if (text == LlmModeName(m)) return m;
  }
  throw InputError(source, "",
                   "unknown mode '" + text + "' (known: live, record, replay, record-missing)");
}

std::optional<std::string> InMemoryModelCallCache::Find(const std::string& key) {
  auto it = entries_.find(key);
  if (it == entries_.end()) return std::nullopt;
  return it->second.response_json;
}

void InMemoryModelCallCache::Put(const std::string& key, const std::string& canonical_request_json,
                                 const std::string& response_json, const ModelCallMeta& meta) {
  entries_[key] = {canonical_request_json, response_json, meta};
}

std::unique_ptr<ModelClient> MakeRecordReplayClient(LlmMode mode, ModelCallCache* cache,
                                                    std::unique_ptr<ModelClient> live) {
  return std::make_unique<RecordReplayClient>(mode, cache, std::move(live));
}

}  // namespace horti::agent::vlm
