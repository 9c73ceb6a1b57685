// `pixtrace montage`: images side by side (optionally cropped and enlarged), for comparing
// methods by eye; with --reference, a second row shows each image's signed error.
#include <cmath>
#include <sstream>

#include <fmt/format.h>

#include "cli_common.h"
#include "pixtrace/core/error.h"
#include "pixtrace/gbuffer/gbuffer_io.h"
#include "pixtrace/core/image.h"

namespace pixtrace::cli {

namespace {

struct MontageOptions {
  CommonOptions common;
  std::vector<std::string> inputs;
  std::string output, crop, reference;
  int scale = 4;
  float errorGain = 4;
};

struct Rect {
  int x = 0, y = 0, width = 0, height = 0;
};

Rect parseCrop(const std::string& text, const Image& image) {
  if (text.empty()) return {0, 0, image.width, image.height};
  Rect r;
  char comma;
  std::istringstream in(text);
  if (!(in >> r.x >> comma >> r.y >> comma >> r.width >> comma >> r.height) || r.width <= 0 || r.height <= 0 ||
      r.x < 0 || r.y < 0 || r.x + r.width > image.width || r.y + r.height > image.height)
    throw Error(fmt::format("--crop '{}': expected x,y,w,h inside the {}x{} image", text, image.width, image.height));
  return r;
}

// Copies `crop` of `image`, enlarged `scale` times, to (ox, oy) of `canvas`.
template <typename Pixel>
void paste(Image& canvas, int ox, int oy, const Rect& crop, int scale, Pixel&& pixel) {
  for (int y = 0; y < crop.height * scale; ++y)
    for (int x = 0; x < crop.width * scale; ++x) canvas.set(ox + x, oy + y, pixel(crop.x + x / scale, crop.y + y / scale));
}

void runMontage(const MontageOptions& o) {
  std::vector<Image> images;
  for (const std::string& path : o.inputs) images.push_back(readFrameImage(path));
  for (size_t i = 1; i < images.size(); ++i)
    if (images[i].width != images[0].width || images[i].height != images[0].height)
      throw Error(o.inputs[i], fmt::format("is {}x{} but {} is {}x{}", images[i].width, images[i].height, o.inputs[0],
                                           images[0].width, images[0].height));
  Rect crop = parseCrop(o.crop, images[0]);
  Image reference = o.reference.empty() ? Image() : readImage(o.reference);
  if (!o.reference.empty() && (reference.width != images[0].width || reference.height != images[0].height))
    throw Error(o.reference, "differs in size from the images");
  const int gap = 2, cellW = crop.width * o.scale, cellH = crop.height * o.scale;
  int rows = o.reference.empty() ? 1 : 2;
  Image canvas(static_cast<int>(images.size()) * (cellW + gap) - gap, rows * (cellH + gap) - gap);
  for (size_t i = 0; i < images.size(); ++i) {
    int ox = static_cast<int>(i) * (cellW + gap);
    paste(canvas, ox, 0, crop, o.scale, [&](int x, int y) { return images[i].rgb(x, y); });
    if (rows == 1) continue;
    // Red where the image is brighter than the reference, blue where darker.
    paste(canvas, ox, cellH + gap, crop, o.scale, [&](int x, int y) {
      float d = (luminance(images[i].rgb(x, y)) - luminance(reference.rgb(x, y))) * o.errorGain;
      return d > 0 ? Vec3{d, 0, 0} : Vec3{0, 0, -d};
    });
  }
  writePng(o.output, canvas);
  if (!o.common.quiet) fmt::print("montage of {} images -> {}\n", images.size(), o.output);
}

}  // namespace

void registerMontageCommand(CLI::App& app) {
  auto options = std::make_shared<MontageOptions>();
  CLI::App* cmd = app.add_subcommand("montage", "Put images side by side (cropped, enlarged), with their errors");
  cmd->add_option("IMAGES", options->inputs, "Images (EXR or PNG), left to right")->required();
  cmd->add_option("-o,--out", options->output, "Output PNG")->required();
  cmd->add_option("--crop", options->crop, "Region x,y,w,h of every image (default: all)");
  cmd->add_option("--scale", options->scale, "Enlargement (nearest pixel)")->capture_default_str()->check(CLI::Range(1, 64));
  cmd->add_option("--reference", options->reference, "Add a row of signed luminance errors against this image");
  cmd->add_option("--error-gain", options->errorGain, "Gain of the error row")->capture_default_str();
  addCommonOptions(cmd, options->common);
  cmd->callback([options] { runMontage(*options); });
}

}  // namespace pixtrace::cli
