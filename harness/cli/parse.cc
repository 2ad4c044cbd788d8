#include "harness/cli/parse.h"

#include <filesystem>
#include <sstream>
#include <stdexcept>

#include "core/error.h"
#include "core/text_format.h"

namespace horti::cli {

std::vector<double> ParseNumbers(const std::string& flag, const std::string& text, size_t count,
                                 const char* what) {
  std::vector<double> v;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    try {
      size_t used = 0;
      v.push_back(std::stod(item, &used));
      if (used != item.size()) throw std::invalid_argument(item);
    } catch (const std::exception&) {
      throw InputError(flag, "",
                       std::string("expected ") + what + " (numbers), got '" + text + "'");
    }
  }
  if (v.size() != count)
    throw InputError(flag, "", std::string("expected ") + what + ", got '" + text + "'");
  return v;
}

sim::BasePose ParsePose(const std::string& text) {
  const std::vector<double> v = ParseNumbers("--pose", text, 3, "x,y,yaw_deg");
  return {v[0], v[1], v[2]};
}

sim::BasePose PoseOrStart(const std::string& text, const scenes::Scene& scene) {
  const auto& start = scene.spec.robot_start;
  const sim::BasePose pose =
      text.empty() ? sim::BasePose{start.x_m, start.y_m, start.yaw_deg} : ParsePose(text);
  if (auto conflict = scenes::PoseConflict(scene, pose.x_m, pose.y_m, pose.yaw_deg)) {
    throw InputError("--pose", "",
                     FormatNumber(pose.x_m) + "," + FormatNumber(pose.y_m) + "," +
                         FormatNumber(pose.yaw_deg) + " is " + *conflict);
  }
  return pose;
}

void CheckOutputPath(const std::string& flag, const std::string& path) {
  if (path.empty()) return;
  const std::filesystem::path p(path);
  const std::filesystem::path dir = p.has_parent_path() ? p.parent_path() : ".";
  if (!std::filesystem::is_directory(dir)) {
    throw InputError(flag, "", "directory of '" + path + "' does not exist");
  }
}

}  // namespace horti::cli
