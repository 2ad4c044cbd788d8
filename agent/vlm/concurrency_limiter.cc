#include "agent/vlm/concurrency_limiter.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cinttypes>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <thread>

#include "core/error.h"
#include "core/rng.h"

namespace horti::agent::vlm {

ConcurrencyLimiter::Slot::Slot(Slot&& other) noexcept : fd_(other.fd_), index_(other.index_) {
  other.fd_ = -1;
}

ConcurrencyLimiter::Slot& ConcurrencyLimiter::Slot::operator=(Slot&& other) noexcept {
  if (this != &other) {
    if (fd_ >= 0) close(fd_);
    fd_ = other.fd_;
    index_ = other.index_;
    other.fd_ = -1;
  }
  return *this;
}

ConcurrencyLimiter::Slot::~Slot() {
  // Closing the descriptor releases the flock.
  if (fd_ >= 0) close(fd_);
}

ConcurrencyLimiter::ConcurrencyLimiter(std::string directory, int slots)
    : directory_(std::move(directory)), slots_(slots) {
  HORTI_CHECK(slots_ >= 1, "a concurrency limit needs at least one slot");
  std::error_code ec;
  std::filesystem::create_directories(directory_, ec);
  if (ec) {
    throw InternalError("cannot create the concurrency lock directory " + directory_ + ": " +
                        ec.message());
  }
}

std::optional<ConcurrencyLimiter::Slot> ConcurrencyLimiter::TryAcquire() const {
  for (int i = 0; i < slots_; ++i) {
    const std::string path = directory_ + "/slot-" + std::to_string(i) + ".lock";
    const int fd = open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0600);
    if (fd < 0) {
      throw InternalError("cannot open the concurrency lock file " + path + ": " +
                          std::strerror(errno));
    }
    if (flock(fd, LOCK_EX | LOCK_NB) == 0) return Slot(fd, i);
    close(fd);
  }
  return std::nullopt;
}

ConcurrencyLimiter::Slot ConcurrencyLimiter::Acquire() const {
  // Polling rather than blocking on one file: a blocked waiter on slot 0 would sit there while
  // slot 1 comes free.
  auto wait = std::chrono::milliseconds(2);
  while (true) {
    if (std::optional<Slot> slot = TryAcquire()) return std::move(*slot);
    std::this_thread::sleep_for(wait);
    wait = std::min(wait * 2, std::chrono::milliseconds(50));
  }
}

std::string ConcurrencyLimiter::EndpointDirectory(const std::string& base_url,
                                                  const std::string& lock_root) {
  std::string root = lock_root;
  if (root.empty()) {
    const char* runtime = std::getenv("XDG_RUNTIME_DIR");
    if (runtime && *runtime && std::filesystem::is_directory(runtime)) {
      root = std::string(runtime) + "/horti-bench";
    } else {
      root = "/tmp/horti-bench-" + std::to_string(getuid());
    }
  }
  char hash[17];
  std::snprintf(hash, sizeof hash, "%016" PRIx64, StableHash(base_url));
  return root + "/endpoints/" + hash;
}

}  // namespace horti::agent::vlm
