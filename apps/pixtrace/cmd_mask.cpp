// `pixtrace mask`: evaluation masks from a G-buffer frame (silhouette band, shadow region).
#include <fmt/format.h>

#include "cli_common.h"
#include "pixtrace/core/error.h"
#include "pixtrace/eval/masks.h"
#include "pixtrace/gbuffer/gbuffer_io.h"

namespace pixtrace::cli {

namespace {

struct MaskOptions {
  CommonOptions common;
  std::string input, output, kind = "shadow", object;
  int frame = 0;
};

// The index of the scene's object called `name`; throws naming the choices otherwise.
uint32_t objectNamed(const Scene& scene, const std::string& name) {
  std::string names;
  for (uint32_t o = 0; o < scene.objects.size(); ++o) {
    if (scene.objects[o].name == name) return o;
    names += (o ? ", " : "") + scene.objects[o].name;
  }
  throw Error("--object '" + name + "': the scene's objects are " + names);
}

void runMask(const MaskOptions& o) {
  Manifest manifest = readManifest(o.input);
  if (manifest.indexOf(o.frame) < 0) throw Error(o.input, fmt::format("frame {} is not in the sequence", o.frame));
  GBufferFrame frame = readGBufferFrame(frameFilePath(o.input, o.frame));
  PixelMask mask;
  if (o.kind == "shadow") mask = shadowMask(frame, static_cast<uint32_t>(manifest.scene.lights.size()));
  else if (o.kind == "silhouette") mask = silhouetteMask(frame);
  else if (o.kind == "reflection") mask = reflectionMask(frame, objectNamed(manifest.scene, o.object));
  else throw Error("--kind '" + o.kind + "': expected shadow, silhouette or reflection");
  writePng(o.output, maskImage(mask));
  if (!o.common.quiet)
    fmt::print("{} mask of frame {}: {} of {} pixels -> {}\n", o.kind, o.frame, mask.countSelected(frame.pixelCount()),
               frame.pixelCount(), o.output);
}

}  // namespace

void registerMaskCommand(CLI::App& app) {
  auto options = std::make_shared<MaskOptions>();
  CLI::App* cmd = app.add_subcommand("mask", "Write an evaluation mask (PNG) from a G-buffer frame");
  cmd->add_option("DIR", options->input, "G-buffer sequence directory")->required();
  cmd->add_option("--frame", options->frame, "Frame number")->required();
  cmd->add_option("--kind", options->kind,
                  "shadow (shadowed pixels and their border), silhouette, or reflection (where --object shows in a mirror, "
                  "and its border)")
      ->capture_default_str();
  cmd->add_option("--object", options->object, "The object of --kind reflection, by name");
  cmd->add_option("-o,--out", options->output, "Output PNG (white = selected)")->required();
  addCommonOptions(cmd, options->common);
  cmd->callback([options] { runMask(*options); });
}

}  // namespace pixtrace::cli
