#pragma once

#include <string>
#include <vector>

#include "tasks/task.h"

namespace horti::tasks {

// Subgoals read from a natural-language task prompt.
struct ParsedPrompt {
  bool annotated = false;  // false: `problem` says why no confident annotation exists
  std::string problem;
  std::vector<NavigationSubgoal> navigation;
  std::vector<InspectionSubgoal> inspection;
  bool ordered = false;  // the prompt orders the plants (Task::ordered)
  Category category = Category::kSinglePlantSingleTarget;  // implied by the subgoals
};

// A rule-based reader of monitoring prompts such as "Go to two tomato plants and photograph a ripe
// tomato on each" or "Move to three tomato plants and capture a ripe tomato on the first plant, a
// leaf on the second plant, and a stem on the third plant". It knows the crops (with plurals and
// synonyms: "bell-pepper", "peppers", "lettuces"), parts ("leaf"/"leaves", "stem", "tomato
// cluster", "cluster of strawberries", "lettuce head"), attributes ("ripe", "unripe", colours),
// number words, ordinals, "another", distribution phrases ("from each", "per plant", "one ... from
// each", groups separated by semicolons, "at the first tomato plant, ...", "a leaf on the second
// tomato") and spatial selectors ("in the northernmost row", "the easternmost tomato plant", "in
// different rows"). A lettuce "plant" is a planter of heads: "three close-up views of different
// lettuce plants" means three heads on one planter, "two clusters of lettuce plants" two planters.
// Whenever a prompt leaves the plant of a target, the number of plants or a target itself open,
// the result is not annotated and says why; it never guesses. Deterministic; never throws.
ParsedPrompt ParsePrompt(const std::string& prompt);

}  // namespace horti::tasks
