#pragma once

#include <optional>
#include <string>

namespace horti::agent::vlm {

// A limit on in-flight requests to one endpoint that holds across processes (episodes run in
// separate processes with --jobs) and threads: `slots` lock files slot-<i>.lock in one directory,
// each held with flock(2) while a request is in flight. A process that dies releases its slots.
class ConcurrencyLimiter {
 public:
  // An acquired slot; releases it when destroyed.
  class Slot {
   public:
    Slot(Slot&& other) noexcept;
    Slot& operator=(Slot&& other) noexcept;
    Slot(const Slot&) = delete;
    Slot& operator=(const Slot&) = delete;
    ~Slot();
    int index() const { return index_; }

   private:
    friend class ConcurrencyLimiter;
    Slot(int fd, int index) : fd_(fd), index_(index) {}
    int fd_ = -1;
    int index_ = -1;
  };

  // Creates `directory` when missing; throws InternalError when it cannot. Requires slots >= 1.
  ConcurrencyLimiter(std::string directory, int slots);

  // Blocks (polling every few milliseconds) until a slot is free.
  Slot Acquire() const;
  // A free slot, or nullopt when all are held.
  std::optional<Slot> TryAcquire() const;

  const std::string& directory() const { return directory_; }

  // The lock directory of an endpoint: <root>/endpoints/<16 hex digits of a stable hash of
  // base_url>, where root is `lock_root` when not empty, else $XDG_RUNTIME_DIR/horti-bench, else
  // /tmp/horti-bench-<uid>.
  static std::string EndpointDirectory(const std::string& base_url, const std::string& lock_root);

 private:
  std::string directory_;
  int slots_;
};

}  // namespace horti::agent::vlm
