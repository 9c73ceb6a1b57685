#include "pixtrace/eval/video.h"

#include <filesystem>
#include <regex>
#include <set>

#include <fmt/format.h>
#include <stb_image.h>

#include "pixtrace/core/error.h"
#include "pixtrace/core/files.h"
#include "pixtrace/core/process.h"

namespace fs = std::filesystem;

namespace pixtrace {
namespace {

// The PNG frames of one directory: numbers first..first+count-1 and the image height.
struct PngSequence {
  std::string dir;
  int first = 0, count = 0, height = 0;
};

PngSequence readPngSequence(const std::string& dir) {
  if (!fs::is_directory(dir)) throw Error(dir, "is not a directory");
  static const std::regex pattern(R"(frame_(\d{6})\.png)");
  std::set<int> frames;
  for (const auto& entry : fs::directory_iterator(dir)) {
    std::string name = entry.path().filename().string();
    if (std::regex_match(name, pattern)) frames.insert(std::stoi(name.substr(6, 6)));
  }
  if (frames.empty()) throw Error(dir, "no frame_NNNNNN.png files to make a video of");
  int first = *frames.begin(), last = *frames.rbegin();
  for (int f = first; f <= last; ++f)
    if (!frames.count(f)) throw Error(dir, sequenceFileName(f, "png") + " is missing (video frames must be consecutive)");
  std::string firstPath = sequenceFilePath(dir, first, "png");
  int width = 0, height = 0, channels = 0;
  if (!stbi_info(firstPath.c_str(), &width, &height, &channels)) throw Error(firstPath, "is not a readable PNG");
  return {dir, first, last - first + 1, height};
}

std::vector<std::string> inputArguments(const PngSequence& sequence, double fps) {
  return {"-framerate", fmt::format("{}", fps), "-start_number", std::to_string(sequence.first),
          "-i", sequenceFilePattern(sequence.dir, "png")};
}

// Runs ffmpeg with the inputs and the video filter chain `filter` that ends in stream [v].
void encode(const std::vector<PngSequence>& inputs, double fps, const std::string& filter, const std::string& outPath) {
  if (!(fps > 0)) throw Error(outPath, fmt::format("video frame rate must be positive, got {}", fps));
  requireFfmpeg();
  writeAtomically(outPath, [&](const std::string& tmp) {
    // -xerror: a frame that cannot be decoded fails the video instead of silently going missing.
    std::vector<std::string> argv = {"ffmpeg", "-nostdin", "-hide_banner", "-loglevel", "error", "-xerror", "-y"};
    for (const PngSequence& input : inputs)
      for (std::string& a : inputArguments(input, fps)) argv.push_back(std::move(a));
    // libx264 with yuv420p plays everywhere; even sizes are what 4:2:0 chroma needs.
    argv.push_back("-filter_complex");
    argv.push_back(filter + ",pad=ceil(iw/2)*2:ceil(ih/2)*2,format=yuv420p[v]");
    for (const char* a : {"-map", "[v]", "-an", "-c:v", "libx264", "-crf", "18", "-preset", "medium",
                          "-movflags", "+faststart", "-f", "mp4"})
      argv.push_back(a);
    argv.push_back(tmp);
    ProgramResult result = runProgram(argv);
    if (result.exitCode != 0) throw Error(outPath, "ffmpeg failed: " + lastLine(result.output));
  });
}

}  // namespace

void requireFfmpeg() {
  if (!programAvailable("ffmpeg"))
    throw Error("ffmpeg", "not found on PATH; videos need it (Debian: apt-get install ffmpeg)");
}

void writeSequenceVideo(const std::string& dir, double fps, const std::string& outPath) {
  encode({readPngSequence(dir)}, fps, "[0:v]null", outPath);
}

void writeComparisonVideo(const std::vector<std::string>& dirs, double fps, const std::string& outPath) {
  if (dirs.size() < 2) throw Error(outPath, "a comparison video needs at least two sequences");
  std::vector<PngSequence> inputs;
  for (const std::string& dir : dirs) inputs.push_back(readPngSequence(dir));
  for (const PngSequence& s : inputs) {
    if (s.first != inputs[0].first || s.count != inputs[0].count)
      throw Error(s.dir, fmt::format("has frames {}:{} but {} has {}:{}; compared sequences must match", s.first,
                                     s.first + s.count, inputs[0].dir, inputs[0].first, inputs[0].first + inputs[0].count));
    if (s.height != inputs[0].height)
      throw Error(s.dir, fmt::format("frames are {} pixels high but {}'s are {}; side by side needs one height", s.height,
                                     inputs[0].dir, inputs[0].height));
  }
  std::string streams;
  for (size_t i = 0; i < inputs.size(); ++i) streams += fmt::format("[{}:v]", i);
  encode(inputs, fps, fmt::format("{}hstack=inputs={}", streams, inputs.size()), outPath);
}

}  // namespace pixtrace
