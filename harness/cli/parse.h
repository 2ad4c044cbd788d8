#pragma once

#include <string>
#include <vector>

#include "harness/sim/world.h"
#include "scenes/scene.h"

namespace horti::cli {

// Parses `count` comma-separated numbers given to `flag`; `what` names them in the message of the
// InputError thrown for anything else (e.g. "x,y,yaw_deg").
std::vector<double> ParseNumbers(const std::string& flag, const std::string& text, size_t count,
                                 const char* what);

// Parses --pose "x,y,yaw_deg" (metres, degrees); InputError naming --pose when malformed.
sim::BasePose ParsePose(const std::string& text);

// The robot pose of --pose `text`, or the scene's robot_start when `text` is empty. Throws
// InputError naming --pose when it is malformed or the robot cannot stand there (outside the
// greenhouse, overlapping a wall, a table or a plant).
sim::BasePose PoseOrStart(const std::string& text, const scenes::Scene& scene);

// Throws InputError naming `flag` when the directory that would hold `path` does not exist, so
// that a command fails before doing any work. An empty path is accepted (the output is optional).
void CheckOutputPath(const std::string& flag, const std::string& path);

}  // namespace horti::cli
