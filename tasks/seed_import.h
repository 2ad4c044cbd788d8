#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "tasks/suite.h"

namespace horti::tasks {

// Turns the authors' released prompts (unique_tasks_prompts.json: world -> category_N -> tasks)
// and episode summaries (human_tasks_summary.yaml: one entry per episode, with the start pose)
// into one suite per env, keeping their task ids, prompts and categories. Tasks that appear only
// in the summaries (their category 3) are included too. Subgoals come from ParsePrompt; prompts it
// cannot annotate are listed in Suite::unannotated. Start poses come from the first summary of
// each task (position and quaternion, yaw = rotation about z); a pose our robot cannot stand at is
// moved to the nearest free one and the task notes by how much. Attributes our greenhouse lacks
// but the authors' world named differently (their "yellow pepper" rows are our orange peppers)
// are mapped, with a note. Throws InputError naming the file and field for malformed input.
std::vector<Suite> ImportAuthorsSuites(const std::filesystem::path& prompts_json,
                                       const std::filesystem::path& summaries_yaml);

}  // namespace horti::tasks
