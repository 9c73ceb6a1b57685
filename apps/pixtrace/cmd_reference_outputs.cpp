// `pixtrace reference --video` and `--json FILE`: outputs added to the reference command from
// outside cmd_render.cpp, which is being rewritten; fold this into runReference there later.
// They run after the command's own callback, from what it wrote (reference.json, frame PNGs).
#include <cstdio>
#include <filesystem>

#include <nlohmann/json.hpp>

#include "cli_common.h"
#include "pixtrace/core/error.h"
#include "pixtrace/core/files.h"
#include "pixtrace/eval/video.h"

namespace fs = std::filesystem;

namespace pixtrace::cli {
namespace {

struct ReferenceOutputs {
  bool video = false;
  std::string json;
};

CLI::App* findSubcommand(CLI::App& app, const std::string& name) {
  for (CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; }))
    if (sub->get_name() == name) return sub;
  return nullptr;
}

// Writes the video and/or the JSON of the finished reference sequence in `out`.
void writeReferenceOutputs(const ReferenceOutputs& outputs, const std::string& out) {
  std::string infoPath = (fs::path(out) / "reference.json").string();
  nlohmann::json info = nlohmann::json::parse(readTextFile(infoPath), nullptr, false);
  if (info.is_discarded() || !info.contains("fps")) throw Error(infoPath, "is not the reference description it should be");
  info["out"] = out;
  info["video"] = nullptr;
  if (outputs.video) {
    std::string video = (fs::path(out) / "video.mp4").string();
    writeSequenceVideo(out, info["fps"].get<double>(), video);
    info["video"] = video;
    std::printf("reference: video %s\n", video.c_str());
  }
  if (!outputs.json.empty()) writeFileAtomically(outputs.json, info.dump(2) + "\n");
}

}  // namespace

void registerReferenceOutputs(CLI::App& app) {
  CLI::App* reference = findSubcommand(app, "reference");
  if (!reference) throw Error("internal: no `reference` command to add --video and --json to");
  auto outputs = std::make_shared<ReferenceOutputs>();
  reference->add_flag("--video", outputs->video, "Also write OUT/video.mp4 (H.264, the scene's fps; needs ffmpeg)");
  reference->add_option("--json", outputs->json, "Also write the run's description (reference.json and video) here");
  // Before rendering: a missing ffmpeg should not cost a whole render first.
  reference->parse_complete_callback([outputs] {
    if (outputs->video) requireFfmpeg();
  });
  // The application's own callback runs after the subcommand's, i.e. once the frames exist.
  app.final_callback([reference, outputs] {
    if (reference->parsed() && (outputs->video || !outputs->json.empty()))
      writeReferenceOutputs(*outputs, reference->get_option("--out")->as<std::string>());
  });
}

}  // namespace pixtrace::cli
