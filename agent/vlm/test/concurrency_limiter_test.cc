#include "agent/vlm/concurrency_limiter.h"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <thread>
#include <vector>

namespace horti::agent::vlm {
namespace {

std::string TempRoot(const char* name) {
  return (std::filesystem::temp_directory_path() /
          (std::string(name) + "_" + std::to_string(getpid())))
      .string();
}

TEST(ConcurrencyLimiter, SlotsAreExclusiveAndFreedOnRelease) {
  const std::string dir = TempRoot("horti_slots");
  ConcurrencyLimiter limiter(dir, 2);
  std::optional<ConcurrencyLimiter::Slot> a = limiter.TryAcquire();
  std::optional<ConcurrencyLimiter::Slot> b = limiter.TryAcquire();
  ASSERT_TRUE(a && b);
  EXPECT_NE(a->index(), b->index());
  EXPECT_FALSE(limiter.TryAcquire().has_value());
  a.reset();
  EXPECT_TRUE(limiter.TryAcquire().has_value());
  std::filesystem::remove_all(dir);
}

TEST(ConcurrencyLimiter, ThreadsNeverExceedTheLimit) {
  const std::string dir = TempRoot("horti_threads");
  ConcurrencyLimiter limiter(dir, 3);
  std::atomic<int> in_flight{0}, most{0};
  std::vector<std::thread> threads;
  for (int t = 0; t < 8; ++t) {
    threads.emplace_back([&] {
      for (int i = 0; i < 3; ++i) {
        ConcurrencyLimiter::Slot slot = limiter.Acquire();
        const int now = ++in_flight;
        int seen = most.load();
        while (now > seen && !most.compare_exchange_weak(seen, now)) {
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
        --in_flight;
      }
    });
  }
  for (auto& t : threads) t.join();
  EXPECT_EQ(most.load(), 3);
  std::filesystem::remove_all(dir);
}

TEST(ConcurrencyLimiter, HoldsAcrossProcesses) {
  const std::string dir = TempRoot("horti_forks");
  ConcurrencyLimiter limiter(dir, 2);
  int ready[2], release[2];
  ASSERT_EQ(pipe(ready), 0);
  ASSERT_EQ(pipe(release), 0);
  std::vector<pid_t> children;
  for (int c = 0; c < 2; ++c) {
    const pid_t pid = fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      ConcurrencyLimiter::Slot slot = ConcurrencyLimiter(dir, 2).Acquire();
      char byte = 1;
      if (write(ready[1], &byte, 1) != 1) _exit(2);
      if (read(release[0], &byte, 1) != 1) _exit(3);
      _exit(0);
    }
    children.push_back(pid);
  }
  char byte = 0;
  for (int c = 0; c < 2; ++c) ASSERT_EQ(read(ready[0], &byte, 1), 1);
  EXPECT_FALSE(limiter.TryAcquire().has_value());  // both slots held by the children
  for (int c = 0; c < 2; ++c) ASSERT_EQ(write(release[1], &byte, 1), 1);
  for (pid_t pid : children) {
    int status = 0;
    ASSERT_EQ(waitpid(pid, &status, 0), pid);
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
  }
  EXPECT_TRUE(limiter.TryAcquire().has_value());
  std::filesystem::remove_all(dir);
}

TEST(ConcurrencyLimiter, EndpointDirectoriesAreStablePerBaseUrl) {
  const std::string a = ConcurrencyLimiter::EndpointDirectory("http://127.0.0.1:8000/v1", "/r");
  EXPECT_EQ(a, ConcurrencyLimiter::EndpointDirectory("http://127.0.0.1:8000/v1", "/r"));
  EXPECT_NE(a, ConcurrencyLimiter::EndpointDirectory("http://127.0.0.1:8001/v1", "/r"));
  EXPECT_EQ(a.rfind("/r/endpoints/", 0), 0u);
  EXPECT_EQ(a.size(), std::string("/r/endpoints/").size() + 16);
}

}  // namespace
}  // namespace horti::agent::vlm
