#include "harness/sim/image_io.h"

#include <stb/stb_image_write.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <system_error>

#include "core/error.h"
#include "core/rng.h"

// Defined by stb_image_write's implementation (internal/stb_impl.c) but not declared by its header.
extern "C" unsigned char* stbi_zlib_compress(unsigned char* data, int data_len, int* out_len,
                                             int quality);

namespace horti::sim {
namespace {

void AppendBytes(void* context, void* data, int size) {
  auto* out = static_cast<std::vector<uint8_t>*>(context);
  const auto* bytes = static_cast<const uint8_t*>(data);
  out->insert(out->end(), bytes, bytes + size);
}

std::vector<uint8_t> Encode(const void* pixels, int width, int height, int channels, int stride) {
  std::vector<uint8_t> out;
  const int ok = stbi_write_png_to_func(AppendBytes, &out, width, height, channels, pixels, stride);
  HORTI_CHECK(ok != 0, "PNG encoding failed");
  return out;
}

}  // namespace

std::vector<uint8_t> EncodePngRgb(const std::vector<uint8_t>& rgb, int width, int height) {
  HORTI_CHECK(rgb.size() == static_cast<size_t>(width) * height * 3, "RGB buffer size mismatch");
  return Encode(rgb.data(), width, height, 3, 3 * width);
}

std::vector<uint8_t> EncodePngDepthMm(const std::vector<float>& depth_m, int width, int height) {
  HORTI_CHECK(depth_m.size() == static_cast<size_t>(width) * height, "depth buffer size mismatch");
  // stb's PNG writer handles 8-bit channels only, so the 16-bit grayscale PNG is assembled here
  // (signature, IHDR, one IDAT from stb's deflate, IEND) from big-endian samples.
  std::vector<uint8_t> raw;
  raw.reserve(static_cast<size_t>(height) * (1 + 2 * width));
  for (int y = 0; y < height; ++y) {
    raw.push_back(0);  // filter type: none
    for (int x = 0; x < width; ++x) {
      const double mm = std::round(depth_m[static_cast<size_t>(y) * width + x] * 1000.0);
      const uint16_t v = mm <= 0 ? 0 : mm >= 65535 ? 65535 : static_cast<uint16_t>(mm);
      raw.push_back(static_cast<uint8_t>(v >> 8));
      raw.push_back(static_cast<uint8_t>(v & 0xFF));
    }
  }
  int zlen = 0;
  unsigned char* z = stbi_zlib_compress(raw.data(), static_cast<int>(raw.size()), &zlen, 6);
  HORTI_CHECK(z != nullptr, "zlib compression failed");
  std::vector<uint8_t> png = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  auto u32 = [](std::vector<uint8_t>& v, uint32_t x) {
    for (int s = 24; s >= 0; s -= 8) v.push_back(static_cast<uint8_t>(x >> s));
  };
  auto chunk = [&](const char* type, const uint8_t* data, size_t len) {
    u32(png, static_cast<uint32_t>(len));
    const size_t start = png.size();
    png.insert(png.end(), type, type + 4);
    png.insert(png.end(), data, data + len);
    uint32_t crc = 0xFFFFFFFFu;
    for (size_t i = start; i < png.size(); ++i) {
      crc ^= png[i];
      for (int k = 0; k < 8; ++k) crc = (crc >> 1) ^ (0xEDB88320u & (0u - (crc & 1u)));
    }
    u32(png, ~crc);
  };
  std::vector<uint8_t> ihdr;
  u32(ihdr, static_cast<uint32_t>(width));
  u32(ihdr, static_cast<uint32_t>(height));
  ihdr.insert(ihdr.end(),
              {16, 0, 0, 0, 0});  // 16-bit grayscale, deflate, no filter set, no interlace
  chunk("IHDR", ihdr.data(), ihdr.size());
  chunk("IDAT", z, static_cast<size_t>(zlen));
  chunk("IEND", nullptr, 0);
  std::free(z);
  return png;
}

std::vector<uint8_t> EncodePngSegmentation(const World& world, const std::vector<int32_t>& geom_ids,
                                           int width, int height) {
  HORTI_CHECK(geom_ids.size() == static_cast<size_t>(width) * height,
              "segmentation buffer size mismatch");
  std::vector<uint8_t> rgb(geom_ids.size() * 3, 0);
  for (size_t i = 0; i < geom_ids.size(); ++i) {
    if (geom_ids[i] < 0) continue;
    const int object = world.GeomSemantics(geom_ids[i]).object_id;
    const uint64_t h = StableHash("object/" + std::to_string(object));
    rgb[3 * i] = static_cast<uint8_t>(64 + (h & 0xBF));
    rgb[3 * i + 1] = static_cast<uint8_t>(64 + ((h >> 8) & 0xBF));
    rgb[3 * i + 2] = static_cast<uint8_t>(64 + ((h >> 16) & 0xBF));
  }
  return EncodePngRgb(rgb, width, height);
}

void WriteFileAtomically(const std::filesystem::path& path, const std::string& bytes) {
  const std::filesystem::path tmp = path.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw InputError(path.string(), "", "cannot write file");
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    out.flush();
    if (!out) {
      std::error_code ec;
      std::filesystem::remove(tmp, ec);
      throw InputError(path.string(), "", "write failed");
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    throw InputError(path.string(), "", "cannot write file");
  }
}

void WriteFileAtomically(const std::filesystem::path& path, const std::vector<uint8_t>& bytes) {
  WriteFileAtomically(path, std::string(bytes.begin(), bytes.end()));
}

}  // namespace horti::sim
