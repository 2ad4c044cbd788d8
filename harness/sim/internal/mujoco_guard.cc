#include "harness/sim/internal/mujoco_guard.h"

#include <mujoco/mujoco.h>

#include <csetjmp>
#include <cstring>
#include <iterator>
#include <mutex>

#include "core/error.h"

namespace horti::sim::internal {
namespace {

thread_local std::jmp_buf* t_error_jump = nullptr;
thread_local char t_error_message[1024];
thread_local std::vector<std::string> t_warnings;

void OnMujocoError(const char* msg) {
  std::strncpy(t_error_message, msg, sizeof(t_error_message) - 1);
  t_error_message[sizeof(t_error_message) - 1] = '\0';
  if (t_error_jump != nullptr) std::longjmp(*t_error_jump, 1);
  // Outside a guarded call there is nothing to unwind to: report and abort rather than let MuJoCo
  // call exit() silently.
  HORTI_UNREACHABLE(std::string("MuJoCo error outside a guarded call: ") + msg);
}

void OnMujocoWarning(const char* msg) { t_warnings.emplace_back(msg); }

}  // namespace

void InstallMujocoHooks() {
  static std::once_flag once;
  std::call_once(once, [] {
    mju_user_error = OnMujocoError;
    mju_user_warning = OnMujocoWarning;
  });
}

void GuardedMujocoCall(void (*fn)(void*), void* arg, const char* what) {
  InstallMujocoHooks();
  std::jmp_buf jump;
  std::jmp_buf* previous = t_error_jump;
  t_error_jump = &jump;
  if (setjmp(jump) != 0) {
    t_error_jump = previous;
    throw InternalError(std::string(what) + ": MuJoCo error: " + t_error_message);
  }
  fn(arg);
  t_error_jump = previous;
}

std::vector<std::string> TakeThreadWarnings() {
  std::vector<std::string> out;
  out.swap(t_warnings);
  return out;
}

size_t ThreadWarningCount() { return t_warnings.size(); }

std::vector<std::string> TakeThreadWarningsAfter(size_t count) {
  if (count >= t_warnings.size()) return {};
  std::vector<std::string> out(std::make_move_iterator(t_warnings.begin() + count),
                               std::make_move_iterator(t_warnings.end()));
  t_warnings.resize(count);
  return out;
}

}  // namespace horti::sim::internal
