#pragma once

#include "agent/expert/expert_agent.h"
#include "harness/episode/episode_runner.h"

namespace horti::episode {

// The scripted expert as the runner's agent. The agents one factory makes share one
// expert::ExpertWorkspace (its scratch world and arm controller), so a factory serves the episodes
// of one worker: the world and map of every episode it is used for must outlive it.
AgentFactory MakeExpertFactory(expert::ExpertOptions options = {});

// The expert's view of a runner's episode.
expert::ExpertView ExpertViewOf(const EpisodeView& view);

}  // namespace horti::episode
