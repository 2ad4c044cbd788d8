#include "harness/episode/store_sink.h"

#include <nlohmann/json.hpp>

#include "core/text_format.h"

namespace horti::episode {
namespace {

double Round(double v, int decimals) { return std::stod(FormatNumber(v, decimals)); }

// A target drawn alone (the judge's outline): areas and box in image pixels.
nlohmann::ordered_json SilhouetteJson(const sim::Silhouette& s) {
  return {{"full_px", Round(s.full_px, 1)},
          {"in_frame_px", Round(s.in_frame_px, 1)},
          {"box", {Round(s.x0, 1), Round(s.y0, 1), Round(s.x1, 1), Round(s.y1, 1)}},
          {"clipped", s.clipped}};
}

}  // namespace

std::string CaptureTruthJson(const tools::TipCapture& capture) {
  nlohmann::ordered_json j;
  j["width"] = capture.width;
  j["height"] = capture.height;
  j["base"] = {Round(capture.base.x_m, 4), Round(capture.base.y_m, 4),
               Round(capture.base.yaw_deg, 3)};
  // The arm's joints with the base say where the photo was taken from (the judge counts an image
  // once: tasks::SameCapturePose).
  nlohmann::ordered_json joints = nlohmann::ordered_json::array();
  for (double q : capture.arm_joints) joints.push_back(Round(q, 5));
  j["arm_joints_rad"] = joints;
  nlohmann::ordered_json objects = nlohmann::ordered_json::array();
  for (const auto& o : capture.objects) {
    objects.push_back({{"object_id", o.object_id},
                       {"plant_id", o.plant_id},
                       {"plant_type", o.plant_type},
                       {"part", o.part},
                       {"color", o.color},
                       {"ripeness", o.ripeness},
                       {"cluster_id", o.cluster_id},
                       {"pixels", o.pixels},
                       {"centroid_dx_px", Round(o.centroid_dx_px, 2)},
                       {"centroid_dy_px", Round(o.centroid_dy_px, 2)},
                       {"distance_m", Round(o.distance_m, 4)}});
    if (!o.silhouette.empty()) objects.back()["alone"] = SilhouetteJson(o.silhouette);
  }
  j["objects"] = objects;
  nlohmann::ordered_json clusters = nlohmann::ordered_json::array();
  for (const auto& c : capture.clusters) {
    clusters.push_back({{"cluster_id", c.cluster_id},
                        {"plant_id", c.plant_id},
                        {"alone", SilhouetteJson(c.silhouette)}});
  }
  j["clusters"] = clusters;
  return j.dump();
}

StoreSink::StoreSink(store::Store& store, int64_t run_id, const tasks::Task& task, int repeat,
                     uint64_t seed, const std::string& suite_hash)
    : store_(store) {
  store::EpisodeRecord record;
  record.run_id = run_id;
  record.task_id = task.id;
  record.env = task.env;
  record.category = static_cast<int>(task.category);
  record.repeat = repeat;
  record.seed = seed;
  record.prompt = task.prompt;
  record.subgoals_json = tasks::TaskToJson(task, -1);
  record.suite_hash = suite_hash;
  episode_id_ = store_.BeginEpisode(record);
  std::vector<store::SubgoalRecord> subgoals;
  const auto order = tasks::SubgoalOrder(task);
  for (size_t i = 0; i < order.size(); ++i) {
    subgoals.push_back(
        {static_cast<int>(i),
         order[i].kind == tasks::SubgoalRef::Kind::kNavigation ? "navigation" : "inspection",
         tasks::Describe(task, order[i])});
  }
  store_.RecordSubgoals(episode_id_, subgoals);
}

void StoreSink::OnStep(const StepRecord& step) {
  store::StepRow r;
  r.episode_id = episode_id_;
  r.index = step.index - 1;  // the store counts steps from 0
  r.tool = step.kind == StepRecord::Kind::kToolCall ? step.call.name : "";
  r.arguments_json = step.call.arguments_json;
  r.reasoning = step.call.reasoning;
  r.status = step.status;
  r.result_text = step.result_text;
  r.ok = step.ok;
  r.latency_ms = step.tool_ms;
  r.x_m = step.pose.x_m;
  r.y_m = step.pose.y_m;
  r.yaw_deg = step.pose.yaw_deg;
  r.traveled_m = step.traveled_m;
  r.prompt_tokens = step.usage.prompt_tokens;
  r.completion_tokens = step.usage.completion_tokens;
  store_.AppendStep(r);
  for (int index : step.achieved) {
    store_.MarkSubgoal(episode_id_, index, SubgoalStatus::kAchieved, r.index);
  }
  if (step.skipped) {
    store_.MarkSubgoal(episode_id_, *step.skipped, SubgoalStatus::kSkipped, r.index);
  }
  if (step.capture) {
    std::string blob;
    if (step.image) blob = store_.PutBlob(step.image->bytes, step.image->mime);
    store_.AddCapture(episode_id_, r.index, blob, CaptureTruthJson(*step.capture));
  }
}

void StoreSink::OnFinish(const EpisodeOutcome& outcome) {
  store::OutcomeRecord o;
  o.termination = outcome.termination;
  o.success = outcome.success;
  o.completion = outcome.completion;
  o.tool_calls = outcome.tool_calls;
  o.traveled_m = outcome.traveled_m;
  o.shortest_m = outcome.shortest_m;
  o.prompt_tokens = outcome.usage.prompt_tokens;
  o.completion_tokens = outcome.usage.completion_tokens;
  o.wall_s = outcome.wall_s;
  if (!IsScored(outcome.termination)) o.error = outcome.message;
  store_.FinishEpisode(episode_id_, o);
}

}  // namespace horti::episode
