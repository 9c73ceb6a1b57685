// Float RGBA images and their files: linear OpenEXR and sRGB PNG.
#pragma once

#include <cstdint>
#include <string>
#include <variant>
#include <vector>

#include "pixtrace/core/math.h"
#include "pixtrace/core/version.h"

namespace pixtrace {

/// A linear-light RGBA float image, row-major, origin at the top-left.
struct Image {
  int width = 0, height = 0;
  std::vector<float> rgba;  ///< 4 floats per pixel.

  Image() = default;
  Image(int w, int h) : width(w), height(h), rgba(static_cast<size_t>(w) * h * 4, 0.f) {}
  /// Makes the image w x h, keeping its storage when the size is the same (contents unspecified then).
  void resize(int w, int h) {
    if (w == width && h == height) return;
    width = w;
    height = h;
    rgba.assign(static_cast<size_t>(w) * h * 4, 0.f);
  }
  Vec3 rgb(int x, int y) const {
    const float* p = &rgba[4 * (static_cast<size_t>(y) * width + x)];
    return {p[0], p[1], p[2]};
  }
  void set(int x, int y, Vec3 c, float a = 1.f) {
    float* p = &rgba[4 * (static_cast<size_t>(y) * width + x)];
    p[0] = c.x; p[1] = c.y; p[2] = c.z; p[3] = a;
  }
  size_t pixelCount() const { return static_cast<size_t>(width) * height; }
};

/// Linear to sRGB transfer function on one channel, clamped to [0,1].
float linearToSrgb(float v);
/// lround(255 linearToSrgb(v)) by table lookup: the 8-bit display code of a linear value.
uint8_t linearToSrgb8(float v);
/// sRGB to linear on one channel.
float srgbToLinear(float v);

/// One extra EXR header attribute, stored with its own type (EXR string, int or float).
struct ExrAttribute {
  std::string name;
  std::variant<std::string, int, float> value;
};

/// How an output EXR stores its channels: 32-bit float, or 16-bit half (relative error below
/// 2^-11, about 70 dB of PSNR headroom; a quarter of float's write time and a ninth of its size
/// at 720p: docs/RESULTS.md, issue 8).
enum class ExrPixels { Float, Half };
/// Lets OpenEXR compress and decompress the line blocks of every EXR read or written on
/// `threads` threads of its own pool (0: none, each file on its caller's thread). The
/// commands set it to their --threads (all cores by default).
void setExrThreads(int threads);

/// Writes an RGBA EXR (temporary name, then rename). Besides `attributes` every file carries
/// `software` (kSoftwareName), Rec. 709/sRGB `chromaticities` and, when framesPerSecond > 0, the
/// rational `framesPerSecond` (docs/FORMAT.md, "Output images").
void writeExr(const std::string& path, const Image& image, const std::vector<ExrAttribute>& attributes = {},
              double framesPerSecond = 0, ExrPixels pixels = ExrPixels::Float);
/// The same with string-valued attributes only, for callers that have not typed theirs yet. A
/// template only so that a braced list of pairs picks the typed overload above instead.
template <typename = void>
void writeExr(const std::string& path, const Image& image,
              const std::vector<std::pair<std::string, std::string>>& attributes, double framesPerSecond = 0) {
  std::vector<ExrAttribute> typed;
  for (const auto& [name, value] : attributes) typed.push_back({name, value});
  writeExr(path, image, typed, framesPerSecond);
}
/// `image` as an EXR written with `pixels` stores it: each value rounded to the nearest half
/// for Half, unchanged for Float (what readImage gives back; for tests that compare files
/// with results in memory).
Image roundedTo(ExrPixels pixels, const Image& image);
/// Writes an 8-bit sRGB PNG (temporary name, then rename).
void writePng(const std::string& path, const Image& image);
/// Reads an EXR (RGB[A]) or PNG/JPEG (sRGB, converted to linear). Throws Error naming the file.
Image readImage(const std::string& path);

}  // namespace pixtrace
