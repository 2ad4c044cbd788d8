#include "harness/episode/expert_mock_process.h"

#include <pthread.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstring>
#include <exception>

#include "agent/vlm/mock_server.h"
#include "core/error.h"
#include "harness/episode/expert_policy.h"

namespace horti::episode {
namespace {

// Raises `max` to `value` when it is larger.
void RaiseTo(std::atomic<int>& max, int value) {
  int seen = max.load();
  while (value > seen && !max.compare_exchange_weak(seen, value)) {
  }
}

// The child: serves until SIGTERM or SIGINT, writing "port N" once it listens and "stats
// REQUESTS MAX_IN_FLIGHT" when it stops ("error MESSAGE" when it cannot start) on `fd`.
[[noreturn]] void Serve(const MockModelSpec& spec, int fd, pid_t parent) {
  prctl(PR_SET_PDEATHSIG, SIGKILL);
  if (getppid() != parent) _exit(1);
  // Only sigwait below receives the stop signals: block them before the server's threads start
  // (they inherit the mask).
  sigset_t stop;
  sigemptyset(&stop);
  sigaddset(&stop, SIGTERM);
  sigaddset(&stop, SIGINT);
  pthread_sigmask(SIG_BLOCK, &stop, nullptr);
  int code = 0;
  try {
    ExpertPolicy policy(spec.suite, spec.map, spec.completion_marker, spec.model, spec.flaws);
    std::atomic<int> in_flight{0}, max_in_flight{0};
    std::atomic<int64_t> requests{0};
    agent::vlm::MockServer server(
        [&](const std::string& body) {
          RaiseTo(max_in_flight, ++in_flight);
          ++requests;
          agent::vlm::MockReply reply;
          try {
            reply = policy.Respond(body);
          } catch (const std::exception& e) {
            reply.status = 500;
            reply.body = std::string("{\"error\": {\"message\": \"mock model failed\"}}");
            std::fprintf(stderr, "mock model: %s\n", e.what());
          }
          --in_flight;
          return reply;
        },
        agent::vlm::MockServerOptions{"127.0.0.1", 0, spec.model});
    dprintf(fd, "port %d\n", server.port());
    int signal_number = 0;
    sigwait(&stop, &signal_number);
    server.Stop();
    dprintf(fd, "stats %lld %d\n", static_cast<long long>(requests.load()), max_in_flight.load());
  } catch (const std::exception& e) {
    std::string message = e.what();
    std::replace(message.begin(), message.end(), '\n', ' ');
    dprintf(fd, "error %s\n", message.c_str());
    code = 1;
  }
  close(fd);
  _exit(code);
}

}  // namespace

MockModelProcess::MockModelProcess(const MockModelSpec& spec) {
  int fds[2];
  if (pipe(fds) != 0) throw InternalError("pipe failed for a mock model");
  std::fflush(nullptr);
  const pid_t parent = getpid();
  pid_ = fork();
  if (pid_ < 0) throw InternalError("fork failed for a mock model");
  if (pid_ == 0) {
    close(fds[0]);
    Serve(spec, fds[1], parent);
  }
  close(fds[1]);
  from_child_ = fdopen(fds[0], "r");
  char line[1024] = {0};
  if (from_child_ && std::fgets(line, sizeof(line), from_child_) &&
      std::sscanf(line, "port %d", &port_) == 1) {
    return;
  }
  Stop();
  std::string why = std::strncmp(line, "error ", 6) == 0 ? line + 6 : "it exited";
  if (!why.empty() && why.back() == '\n') why.pop_back();
  throw InternalError("the mock model " + spec.model + " did not start: " + why);
}

MockModelProcess::~MockModelProcess() { Stop(); }

std::string MockModelProcess::base_url() const {
  return "http://127.0.0.1:" + std::to_string(port_) + "/v1";
}

MockModelStats MockModelProcess::Stop() {
  if (stats_) return *stats_;
  stats_ = MockModelStats{};
  if (pid_ > 0) {
    kill(pid_, SIGTERM);
    char line[256];
    long long requests = 0;
    int max_in_flight = 0;
    while (from_child_ && std::fgets(line, sizeof(line), from_child_)) {
      if (std::sscanf(line, "stats %lld %d", &requests, &max_in_flight) == 2) {
        stats_->requests = requests;
        stats_->max_in_flight = max_in_flight;
      }
    }
    int status = 0;
    waitpid(pid_, &status, 0);
    pid_ = -1;
  }
  if (from_child_) std::fclose(from_child_);
  from_child_ = nullptr;
  return *stats_;
}

}  // namespace horti::episode
