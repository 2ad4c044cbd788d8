# The scripted expert (privileged reference operator): the policy, its route ordering and its arm
# planning, all on a scratch copy of the episode's world. Its tests run whole episodes, so they are
# registered in test/CMakeLists.txt, after the episode runner.
horti_library(NAME expert
  SRCS expert_agent.cc internal/arm_planner.cc internal/grid_distance.cc internal/route.cc
       internal/site.cc internal/targets.cc
  DEPS core scenes tasks tools sim perception control agent
  PRIVATE_DEPS nlohmann_json::nlohmann_json
  UNITY_BATCH_SIZE 0)
