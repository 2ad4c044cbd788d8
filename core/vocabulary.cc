#include "core/vocabulary.h"

#include <array>
#include <string>
#include <utility>

#include "core/error.h"

namespace horti {
namespace {

template <typename Enum, size_t N>
using Names = std::array<std::pair<Enum, const char*>, N>;

template <typename Enum, size_t N>
const char* NameIn(const Names<Enum, N>& names, Enum value) {
  for (const auto& [v, name] : names) {
    if (v == value) return name;
  }
  HORTI_UNREACHABLE("an enum value without a name");
}

template <typename Enum, size_t N>
Enum ParseIn(const Names<Enum, N>& names, std::string_view what, std::string_view text,
             std::string_view source, std::string_view field) {
  std::string known;
  for (const auto& [v, name] : names) {
    if (text == name) return v;
    known += (known.empty() ? "" : ", ") + std::string(name);
  }
  throw InputError(
      source, field,
      "unknown " + std::string(what) + " '" + std::string(text) + "' (known: " + known + ")");
}

constexpr Names<Mode, 2> kModes = {{
    {Mode::kPolar, "polar"},
    {Mode::kRobotCentric, "robot_centric"},
}};

constexpr Names<MapKind, 2> kMapKinds = {{
    {MapKind::kGroundTruth, "gt"},
    {MapKind::kNoisy, "noisy"},
}};

constexpr Names<AgentKind, 4> kAgentKinds = {{
    {AgentKind::kExpert, "expert"},
    {AgentKind::kRandom, "random"},
    {AgentKind::kVlm, "vlm"},
    {AgentKind::kHuman, "human"},
}};

constexpr Names<SupervisorKind, 2> kSupervisorKinds = {{
    {SupervisorKind::kJudge, "judge"},
    {SupervisorKind::kAcknowledge, "acknowledge"},
}};

constexpr Names<Termination, 9> kTerminations = {{
    {Termination::kSuccess, "success"},
    {Termination::kAgentDeclaredDone, "agent_declared_done"},
    {Termination::kStepCap, "step_cap"},
    {Termination::kAllSkipped, "all_skipped"},
    {Termination::kBudgetExhausted, "budget_exhausted"},
    {Termination::kOperatorStopped, "operator_stopped"},
    {Termination::kInfraError, "infra_error"},
    {Termination::kSimError, "sim_error"},
    {Termination::kCostCap, "cost_cap"},
}};

constexpr Names<StepStatus, 6> kStepStatuses = {{
    {StepStatus::kOk, "ok"},
    {StepStatus::kFailed, "failed"},
    {StepStatus::kInvalidArguments, "invalid_arguments"},
    {StepStatus::kUnknownTool, "unknown_tool"},
    {StepStatus::kInternalError, "internal_error"},
    {StepStatus::kNoToolCall, "no_tool_call"},
}};

constexpr Names<SubgoalStatus, 3> kSubgoalStatuses = {{
    {SubgoalStatus::kPending, "pending"},
    {SubgoalStatus::kAchieved, "achieved"},
    {SubgoalStatus::kSkipped, "skipped"},
}};

constexpr Names<ImageFormat, 2> kImageFormats = {{
    {ImageFormat::kJpeg, "jpeg"},
    {ImageFormat::kPng, "png"},
}};

}  // namespace

const char* ToString(Mode mode) { return NameIn(kModes, mode); }
Mode ParseMode(std::string_view text, std::string_view source, std::string_view field) {
  return ParseIn(kModes, "mode", text, source, field);
}

const char* ToString(MapKind kind) { return NameIn(kMapKinds, kind); }
MapKind ParseMapKind(std::string_view text, std::string_view source, std::string_view field) {
  return ParseIn(kMapKinds, "map kind", text, source, field);
}

const char* ToString(AgentKind kind) { return NameIn(kAgentKinds, kind); }
AgentKind ParseAgentKind(std::string_view text, std::string_view source, std::string_view field) {
  return ParseIn(kAgentKinds, "agent", text, source, field);
}

const char* ToString(SupervisorKind kind) { return NameIn(kSupervisorKinds, kind); }
SupervisorKind ParseSupervisorKind(std::string_view text, std::string_view source,
                                   std::string_view field) {
  return ParseIn(kSupervisorKinds, "supervisor", text, source, field);
}

const char* ToString(Termination termination) { return NameIn(kTerminations, termination); }
Termination ParseTermination(std::string_view text, std::string_view source,
                             std::string_view field) {
  return ParseIn(kTerminations, "termination", text, source, field);
}
bool IsScored(Termination termination) {
  return termination != Termination::kInfraError && termination != Termination::kSimError &&
         termination != Termination::kCostCap;
}

const char* ToString(StepStatus status) { return NameIn(kStepStatuses, status); }
StepStatus ParseStepStatus(std::string_view text, std::string_view source, std::string_view field) {
  return ParseIn(kStepStatuses, "step status", text, source, field);
}

const char* ToString(SubgoalStatus status) { return NameIn(kSubgoalStatuses, status); }
SubgoalStatus ParseSubgoalStatus(std::string_view text, std::string_view source,
                                 std::string_view field) {
  return ParseIn(kSubgoalStatuses, "subgoal status", text, source, field);
}

const char* ToString(ImageFormat format) { return NameIn(kImageFormats, format); }
ImageFormat ParseImageFormat(std::string_view text, std::string_view source,
                             std::string_view field) {
  return ParseIn(kImageFormats, "image format", text, source, field);
}
const char* MimeType(ImageFormat format) {
  return format == ImageFormat::kPng ? "image/png" : "image/jpeg";
}

}  // namespace horti
