#include "harness/episode/expert_factory.h"

#include <memory>

namespace horti::episode {

expert::ExpertView ExpertViewOf(const EpisodeView& view) {
  return {view.task, view.judge, view.tools};
}

AgentFactory MakeExpertFactory(expert::ExpertOptions options) {
  // Shared by the factory's copies and the agents it makes, which the runner destroys at the end
  // of each episode; the workspace lives as long as the last of them.
  auto workspace = std::make_shared<expert::ExpertWorkspace>();
  return [workspace, options](const EpisodeView& view) {
    return expert::MakeExpertAgent(ExpertViewOf(view), options, workspace);
  };
}

}  // namespace horti::episode
