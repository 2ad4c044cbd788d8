#pragma once

#include <cstddef>
#include <string>
#include <vector>

namespace horti::sim::internal {

// MuJoCo reports fatal errors through the global mju_user_error hook and warnings through
// mju_user_warning. The sim adapter installs both once per process. Errors must not unwind through
// MuJoCo's C frames with a C++ exception, so the hook longjmps back to the innermost
// GuardedMujocoCall on this thread, which then throws InternalError with MuJoCo's message.
// `fn` must only call MuJoCo functions and must not own objects with destructors.
void GuardedMujocoCall(void (*fn)(void*), void* arg, const char* what);

// Installs the hooks (idempotent, thread-safe).
void InstallMujocoHooks();

// Warnings raised on this thread since the last call.
std::vector<std::string> TakeThreadWarnings();

// How many warnings this thread holds, and those after the first `count` of them (taken; the first
// `count` stay): so that a caller can claim the warnings one call raised.
size_t ThreadWarningCount();
std::vector<std::string> TakeThreadWarningsAfter(size_t count);

}  // namespace horti::sim::internal
