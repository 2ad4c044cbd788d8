#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "scenes/scene.h"
#include "tasks/judge_rules.h"  // PlantTargets, TargetInventory
#include "tasks/suite.h"

namespace horti::tasks {

struct GeneratorOptions {
  uint64_t seed = 1;
  std::array<int, 4> counts{20, 20, 10, 10};  // tasks per category, as in the paper
  double selector_probability = 0.3;          // chance that a task names a row or an extreme plant
  // Throws InputError (source "--counts"/"--seed") for negative counts or more than 500 tasks.
  void Validate() const;
};

// Can the task be done at all: are there distinct plants, one per navigation subgoal, that its
// selectors accept (rows distinct where asked) and that carry enough distinct targets of every
// requested part and attribute? Returns the plants of one such assignment, or an empty vector.
std::vector<int> FeasibleAssignment(const Task& task, const scenes::SceneMetadata& scene);

// Random feasible tasks for the scene's env: category counts as asked, plant types, parts,
// attributes, numbers of plants (1-3) and targets (1-3), optional spatial selectors, and a start
// pose on free floor in an aisle with a random heading, from which no navigation subgoal is
// already reached (by the judge's default rule). Prompts come from a paraphrase grammar
// (at least 12 sentence frames per category, synonyms for verbs and parts, number words,
// ordinals) and are checked to parse back to exactly the task's subgoals. Unlike the paper, which
// kept infeasible picks and scored them as failures, every generated task is feasible.
// Deterministic: the same scene and options give the same suite, byte for byte.
Suite GenerateSuite(const scenes::Scene& scene, const GeneratorOptions& options);

}  // namespace horti::tasks
