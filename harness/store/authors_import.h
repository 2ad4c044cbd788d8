#pragma once

// Loads the per-episode summaries the paper's authors released (human_tasks_summary.yaml,
// vlm_tasks_summary.yaml) into a results database, so that the paper's tables can be recomputed
// from the same store as horti-bench's own runs.

#include <string>
#include <vector>

#include "harness/store/store.h"

namespace horti::store {

// Our mode name for an authors' agent_mode: navigation_manipulation_mode_v2 -> "polar",
// navigation_manipulation_mode_v3 -> "robot_centric", navigation_manipulation_mode_v1 -> "v1"
// (not among the released tools.json modes; used with the ground-truth map only, see the README);
// empty for any other value.
std::string ModeForAuthorsAgentMode(const std::string& agent_mode);

// One released record, mapped onto the store's records (run_id and repeat are set on import).
struct AuthorsEpisode {
  RunRecord run;
  EpisodeRecord episode;
  OutcomeRecord outcome;
};

struct AuthorsImportSummary {
  int episodes_read = 0;
  int episodes_added = 0;  // fewer than read when the same files were imported before
  int runs = 0;            // runs the episodes belong to
};

// Reads and checks both files (either path may be empty to skip it), in file order, human file
// first. Every record must have exactly the
// fields of the release (agent_mode, completeness_score, environment_name, load_gt_objects,
// reset_cause, robot_orientation, robot_position, task_category, task_id, task_prompt,
// tool_calls_count, total_tokens, traveled_distance, use_demonstrations, user_name); a missing or
// unknown field or a bad value throws InputError naming the file, record and field.
//
// Mapping: one run per (file, agent, mode, map, few-shot) with source "authors-release"; human
// file -> agent "human", VLM file -> agent "vlm", model "gpt-4.1"; load_gt_objects -> map "gt" or
// "noisy"; use_demonstrations -> few_shot; user_name -> operator; completeness_score / 100 ->
// completion; success = (completeness_score == 100); termination "success" for successes and
// "operator_stopped" otherwise (the supervisor reset the episode: reset_cause 1 or 2);
// tool_calls_count, traveled_distance, total_tokens as they are. Records repeating a task within
// a run get repeat 1, 2, ... in file order. The original record is kept in episodes.extra_json.
std::vector<AuthorsEpisode> ReadAuthorsRelease(const std::string& human_yaml,
                                               const std::string& vlm_yaml);

// Writes the episodes; episodes already in the store (same run and key) are skipped, so importing
// the same files again adds nothing.
AuthorsImportSummary ImportAuthorsEpisodes(Store& store, std::vector<AuthorsEpisode> episodes);

// ReadAuthorsRelease, then ImportAuthorsEpisodes: nothing is written when a file is bad.
AuthorsImportSummary ImportAuthorsRelease(Store& store, const std::string& human_yaml,
                                          const std::string& vlm_yaml);

}  // namespace horti::store
