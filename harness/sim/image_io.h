#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "harness/sim/renderer.h"

namespace horti::sim {

// Encodes 8-bit RGB (top row first) as PNG in memory.
std::vector<uint8_t> EncodePngRgb(const std::vector<uint8_t>& rgb, int width, int height);

// Depth as a 16-bit grayscale PNG in millimetres (0 = no return), the usual RGB-D convention.
std::vector<uint8_t> EncodePngDepthMm(const std::vector<float>& depth_m, int width, int height);

// Segmentation as a colour PNG: each object gets a stable distinct colour, background black.
std::vector<uint8_t> EncodePngSegmentation(const World& world, const std::vector<int32_t>& geom_ids,
                                           int width, int height);

// Writes bytes to `path` atomically (temporary file, then rename), so a failed run never leaves a
// half-written file. Throws InputError naming the path when it cannot be written.
void WriteFileAtomically(const std::filesystem::path& path, const std::string& bytes);
void WriteFileAtomically(const std::filesystem::path& path, const std::vector<uint8_t>& bytes);

}  // namespace horti::sim
