// `pixtrace eval`, `pixtrace taa` and `pixtrace flicker-stimulus`: measuring quality, the TAA
// baseline, and the flicker-threshold stimulus (docs/EVAL.md).
#include <chrono>
#include <climits>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "cli_common.h"
#include "pixtrace/core/error.h"
#include "pixtrace/core/files.h"
#include "pixtrace/core/progress.h"
#include "pixtrace/eval/experiments.h"
#include "pixtrace/eval/flicker_stimulus.h"
#include "pixtrace/eval/metrics.h"
#include "pixtrace/eval/taa.h"
#include "pixtrace/eval/video.h"
#include "pixtrace/gbuffer/gbuffer_io.h"

namespace fs = std::filesystem;

namespace pixtrace::cli {
namespace {

// ---------------------------------------------------------------------------------------------
// eval

struct EvalArgs {
  CommonOptions common;
  std::string out, ref, mask, frames, json;
  double fps = 0;  ///< 0 = not given.
};

std::string formatPsnr(double psnr) { return std::isfinite(psnr) ? fmt::format("{:9.3f}", psnr) : "      inf"; }

std::string formatOptional(const std::optional<double>& value, const char* format) {
  return value ? fmt::format(fmt::runtime(format), *value) : std::string("-");
}

// JSON has no infinity: identical images get a null PSNR (their MSE of 0 says why).
nlohmann::json jsonNumber(double value) { return std::isfinite(value) ? nlohmann::json(value) : nlohmann::json(); }
nlohmann::json jsonNumber(const std::optional<double>& value) { return value ? jsonNumber(*value) : nlohmann::json(); }

void printFrameTable(const SequenceMetrics& m) {
  std::printf("%8s %9s %8s %12s\n", "frame", "PSNR dB", "SSIM", "|de/dt|");
  for (const FrameMetrics& f : m.frames)
    std::printf("%8d %s %8.5f %12s\n", f.frame, formatPsnr(f.psnr).c_str(), f.ssim,
                formatOptional(f.flickerChange, "{:.6f}").c_str());
}

void printSummary(const SequenceMetrics& m) {
  std::printf("overall: %zu frame(s) %dx%d, %zu pixel(s) per frame; PSNR %s dB (of mean MSE %.3g; "
              "mean per-frame %s dB), SSIM %.5f\n",
              m.frames.size(), m.width, m.height, m.maskedPixels, formatPsnr(m.psnr).c_str(), m.meanMse,
              formatPsnr(m.meanPsnr).c_str(), m.meanSsim);
  if (m.frames.size() > 1)
    std::printf("flicker: mean |e_t - e_(t-1)| %s, 3-8 Hz error energy %s (%zu DFT bin(s) at %.3g fps, fps from %s)\n",
                formatOptional(m.flicker.meanAbsoluteChange, "{:.6f}").c_str(),
                formatOptional(m.flicker.bandEnergy, "{:.6g}").c_str(), m.flicker.bandFrequencies.size(), m.fps,
                m.fpsSource.c_str());
}

void warnAboutFlicker(const SequenceMetrics& m) {
  if (m.frames.size() < 2) return;
  if (!m.framesConsecutive)
    std::fprintf(stderr, "pixtrace: warning: frame numbers have gaps; flicker measures treat listed frames as successive\n");
  if (m.flicker.bandFrequencies.empty())
    std::fprintf(stderr,
                 "pixtrace: warning: no DFT bin lies in 3-8 Hz (%zu frames at %.3g fps, bin spacing %.3g Hz); "
                 "band energy is 0\n",
                 m.frames.size(), m.fps, m.fps / m.frames.size());
}

nlohmann::json metricsJson(const SequenceMetrics& m, const EvalArgs& args) {
  nlohmann::json frames = nlohmann::json::array();
  for (const FrameMetrics& f : m.frames)
    frames.push_back({{"frame", f.frame}, {"mse", f.mse}, {"psnr", jsonNumber(f.psnr)}, {"ssim", f.ssim},
                      {"flickerChange", jsonNumber(f.flickerChange)}});
  return {
      {"out", args.out},
      {"ref", args.ref},
      {"mask", args.mask.empty() ? nlohmann::json() : nlohmann::json(args.mask)},
      {"width", m.width},
      {"height", m.height},
      {"maskedPixels", m.maskedPixels},
      {"fps", m.fps},
      {"fpsSource", m.fpsSource},
      {"definitions",
       {{"colorSpace", "sRGB-encoded, clamped to [0,1]; PSNR over R'G'B' with peak 1"},
        {"ssim", "Wang et al. 2004 on Rec.709 luma Y' of sRGB values; Gaussian 11x11 sigma 1.5; C1=0.01^2, C2=0.03^2"},
        {"flickerChange", "mean over pixels of |e_t - e_(t-1)|, e = Y'(out) - Y'(ref)"},
        {"flickerBandEnergy", "per-pixel one-sided DFT power of e_t in 3<=f<=8 Hz, bins summed, mean over pixels; "
                              "all bins sum to mean(e_t^2)"}}},
      {"frames", frames},
      {"overall",
       {{"frames", m.frames.size()},
        {"meanMse", m.meanMse},
        {"psnr", jsonNumber(m.psnr)},
        {"meanPsnr", jsonNumber(m.meanPsnr)},
        {"meanSsim", m.meanSsim},
        {"flickerMeanAbsChange", jsonNumber(m.flicker.meanAbsoluteChange)},
        {"flickerBandEnergy", jsonNumber(m.flicker.bandEnergy)},
        {"flickerBandHz", {3, 8}},
        {"flickerBandBinsHz", m.flicker.bandFrequencies},
        {"framesConsecutive", m.framesConsecutive}}},
  };
}

void writeJsonFile(const std::string& path, const nlohmann::json& json) {
  writeAtomically(path, [&](const std::string& tmp) {
    std::ofstream file(tmp, std::ios::binary);
    file << json.dump(2) << "\n";
    if (!file.flush()) throw Error(path, "cannot write");
  });
}

CompareOptions compareOptions(const EvalArgs& args) {
  CompareOptions options;
  if (!args.mask.empty()) {
    options.mask = readImage(args.mask);
    options.maskName = args.mask;
  }
  if (!args.frames.empty()) {
    FrameRange range = parseFrameRange(args.frames, FrameRange{0, INT_MAX});
    options.firstFrame = range.begin;
    options.endFrame = range.end;
  }
  if (args.fps > 0) options.fps = args.fps;
  return options;
}

SequenceMetrics evaluate(const EvalArgs& args, const CompareOptions& options) {
  for (const std::string& path : {args.out, args.ref})
    if (!fs::exists(path)) throw Error(path, "does not exist");
  bool outIsDir = fs::is_directory(args.out), refIsDir = fs::is_directory(args.ref);
  if (outIsDir != refIsDir)
    throw Error(outIsDir ? args.ref : args.out,
                "is a single image but " + (outIsDir ? args.out : args.ref) + " is a directory; compare like with like");
  if (!outIsDir) {
    if (!args.frames.empty()) throw Error("--frames: only applies to directories of frames");
    return compareImageFiles(args.out, args.ref, options);
  }
  long total = static_cast<long>(listFrameNumbers(args.out).size());
  ProgressReporter progress(total, "eval", args.common.quiet);
  SequenceMetrics metrics = compareSequences(args.out, args.ref, options, [&] { progress.update(); });
  progress.done();
  return metrics;
}

void runEval(const EvalArgs& args) {
  ThreadScope threads(args.common);
  SequenceMetrics metrics = evaluate(args, compareOptions(args));
  if (!args.common.quiet) printFrameTable(metrics);
  printSummary(metrics);
  warnAboutFlicker(metrics);
  if (!args.json.empty()) writeJsonFile(args.json, metricsJson(metrics, args));
}

void registerEval(CLI::App& app) {
  auto args = std::make_shared<EvalArgs>();
  CLI::App* cmd = app.add_subcommand(
      "eval", "Compare output frames with reference frames: PSNR and SSIM (sRGB), temporal flicker of the error");
  cmd->add_option("OUT", args->out, "Output: a directory of frame_NNNNNN.exr (or .png), or one image")->required();
  cmd->add_option("REF", args->ref, "Reference: a directory matched by frame number, or one image")->required();
  cmd->add_option("--mask", args->mask, "Image selecting the pixels to measure (red >= 0.5 counts)");
  cmd->add_option("--frames", args->frames, "Frame numbers A:B (half-open) to compare; default all");
  cmd->add_option("--json", args->json, "Also write the results as JSON to this file");
  cmd->add_option("--fps", args->fps, "Frame rate for the 3-8 Hz flicker band (default: manifest.json, else 24)")
      ->check(CLI::PositiveNumber);
  addCommonOptions(cmd, args->common);
  cmd->callback([args] { runEval(*args); });
}

// ---------------------------------------------------------------------------------------------
// taa

struct TaaArgs {
  CommonOptions common;
  std::string dir, out, frames, clamp = "minmax", historyFilter = "catmull-rom";
  std::string json;
  float alpha = 0.1f;
  bool noDilation = false;
  bool video = false;
};

std::vector<int> framesToProcess(const Manifest& manifest, const std::string& text, const std::string& dir) {
  if (manifest.frames.empty()) throw Error(dir, "manifest lists no frames");
  FrameRange all{manifest.frames.front(), manifest.frames.back() + 1};
  FrameRange range = parseFrameRange(text, all, all.end);
  std::vector<int> frames;
  for (int f : manifest.frames)
    if (f >= range.begin && f < range.end) frames.push_back(f);
  if (frames.empty()) throw Error(dir, "no frames in --frames " + text);
  return frames;
}

GBufferFrame readCheckedFrame(const std::string& dir, int frame, const Manifest& manifest) {
  std::string path = frameFilePath(dir, frame);
  GBufferFrame g = readGBufferFrame(path);
  if (g.width != manifest.width || g.height != manifest.height)
    throw Error(path, fmt::format("is {}x{} but manifest.json says {}x{}", g.width, g.height, manifest.width,
                                  manifest.height));
  return g;
}

// Writes frame_NNNNNN.exr (linear, with `attributes` and the frame rate) and .png (sRGB) into
// out, each atomically.
void writeFrame(const std::string& out, int frame, const Image& image, const std::vector<ExrAttribute>& attributes,
                double fps) {
  writeExr(sequenceFilePath(out, frame, "exr"), image, attributes, fps);
  writePng(sequenceFilePath(out, frame, "png"), image);
}

nlohmann::json taaJson(const TaaArgs& args, const Manifest& manifest, const std::vector<int>& frames,
                       double rejectedFraction, double secondsPerFrame, const std::string& video) {
  return {{"dir", args.dir},
          {"out", args.out},
          {"width", manifest.width},
          {"height", manifest.height},
          {"fps", manifest.fps},
          {"frames", frames},
          // The shortest decimal of the float alpha: 0.1, not 0.10000000149.
          {"settings",
           {{"alpha", nlohmann::json::parse(fmt::format("{}", args.alpha))},
            {"clamp", args.clamp},
            {"historyFilter", args.historyFilter},
            {"dilateMotion", !args.noDilation}}},
          {"historyRejectedFraction", rejectedFraction},
          {"secondsPerFrame", secondsPerFrame},
          {"video", video.empty() ? nlohmann::json() : nlohmann::json(video)}};
}

void runTaa(const TaaArgs& args) {
  ThreadScope threads(args.common);
  if (args.video) requireFfmpeg();
  TaaSettings settings;
  settings.alpha = args.alpha;
  settings.clamp = parseTaaClamp(args.clamp);
  settings.historyFilter = parseTaaHistoryFilter(args.historyFilter);
  settings.dilateMotion = !args.noDilation;
  Manifest manifest = readManifest(args.dir);
  std::vector<int> frames = framesToProcess(manifest, args.frames, args.dir);
  ensureDistinctDirectories(args.dir, args.out);
  ensureWritableDirectory(args.out);
  TemporalAntiAliasing taa(settings, &manifest.scene);
  ProgressReporter progress(static_cast<long>(frames.size()), "taa", args.common.quiet);
  size_t rejected = 0, pixels = 0;
  auto start = std::chrono::steady_clock::now();
  for (int f : frames) {
    GBufferFrame g = readCheckedFrame(args.dir, f, manifest);
    Image image = taa.process(g, manifest.states[manifest.indexOf(f)]);
    writeFrame(args.out, f, image,
               {{"pixtrace.method", "taa"}, {"pixtrace.frame", f}, {"pixtrace.taa.alpha", args.alpha},
                {"pixtrace.taa.clamp", args.clamp}, {"pixtrace.taa.historyFilter", args.historyFilter}},
               manifest.fps);
    rejected += taa.lastStats().historyRejected;
    pixels += taa.lastStats().pixels;
    progress.update();
  }
  progress.done();
  double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::string video = args.video ? (fs::path(args.out) / "video.mp4").string() : "";
  if (args.video) writeSequenceVideo(args.out, manifest.fps, video);
  double rejectedFraction = static_cast<double>(rejected) / pixels, secondsPerFrame = seconds / frames.size();
  std::printf("taa: %zu frame(s) %dx%d written to %s; %.1f%% of pixels without history; %.3f s per frame\n",
              frames.size(), manifest.width, manifest.height, args.out.c_str(), 100.0 * rejectedFraction,
              secondsPerFrame);
  if (!video.empty()) std::printf("taa: video %s\n", video.c_str());
  if (!args.json.empty())
    writeJsonFile(args.json, taaJson(args, manifest, frames, rejectedFraction, secondsPerFrame, video));
}

void registerTaa(CLI::App& app) {
  auto args = std::make_shared<TaaArgs>();
  CLI::App* cmd = app.add_subcommand("taa", "Run the TAA baseline (Karis 2014 / FSR2 style) on a G-buffer sequence");
  cmd->add_option("DIR", args->dir, "G-buffer sequence directory (manifest.json + frame_NNNNNN.exr)")->required();
  cmd->add_option("--out", args->out, "Output directory for frame_NNNNNN.exr/.png (never DIR)")->required();
  cmd->add_option("--frames", args->frames, "Frames A:B (half-open); history starts at A");
  cmd->add_option("--alpha", args->alpha, "Weight of the current frame in the exponential history")
      ->check(CLI::Range(0.0001f, 1.0f));
  cmd->add_option("--clamp", args->clamp, "History rectification: none, minmax or variance (YCoCg 3x3)")
      ->check(CLI::IsMember({"none", "minmax", "variance"}));
  cmd->add_option("--history-filter", args->historyFilter, "History resampling: bilinear or catmull-rom")
      ->check(CLI::IsMember({"bilinear", "catmull-rom"}));
  cmd->add_flag("--no-dilation", args->noDilation, "Use each pixel's own motion instead of the nearest in 3x3");
  cmd->add_option("--json", args->json, "Also write the settings and statistics as JSON to this file");
  cmd->add_flag("--video", args->video, "Also write OUT/video.mp4 (H.264, the sequence's fps; needs ffmpeg)");
  addCommonOptions(cmd, args->common);
  cmd->callback([args] { runTaa(*args); });
}

// ---------------------------------------------------------------------------------------------
// flicker-stimulus

struct StimulusArgs {
  CommonOptions common;
  FlickerStimulusSettings settings;
  std::string out;
  bool html = false;
};

void runFlickerStimulus(const StimulusArgs& args) {
  ThreadScope threads(args.common);
  validateFlickerStimulus(args.settings);
  ProgressReporter progress(args.settings.frames, "flicker-stimulus", args.common.quiet);
  writeFlickerStimulus(args.settings, args.out, [&] { progress.update(); });
  progress.done();
  std::printf("flicker-stimulus: %d frame(s) of %dx%d at %g fps, f = %g Hz, m = %g, written to %s\n",
              args.settings.frames, args.settings.size, args.settings.size, args.settings.fps,
              args.settings.frequencyHz, args.settings.amplitude, args.out.c_str());
  if (args.html) std::printf("open %s in a browser to run the threshold experiment\n",
                             writeFlickerStimulusPage(args.settings, args.out).c_str());
}

void registerFlickerStimulus(CLI::App& app) {
  auto args = std::make_shared<StimulusArgs>();
  FlickerStimulusSettings& s = args->settings;
  CLI::App* cmd = app.add_subcommand(
      "flicker-stimulus", "Write the Appendix's flicker field I0 + m sin(2 pi f t) I1 from two white-noise patterns");
  cmd->add_option("--freq", s.frequencyHz, "Flicker frequency f in Hz")->required();
  cmd->add_option("--amplitude", s.amplitude, "Modulation depth m in display units, 0 to 0.25")->required();
  cmd->add_option("--frames", s.frames, "Number of frames N")->required();
  cmd->add_option("--out", args->out, "Output directory")->required();
  cmd->add_option("--fps", s.fps, "Frame rate (frame n is at t = n / fps)")->capture_default_str();
  cmd->add_option("--size", s.size, "Pattern size in pixels (square)")->capture_default_str();
  cmd->add_option("--seed", s.seed, "Seed of the noise patterns")->capture_default_str();
  cmd->add_flag("--html", args->html, "Also write index.html: the animated field with a slider for m");
  addCommonOptions(cmd, args->common);
  cmd->callback([args] { runFlickerStimulus(*args); });
}

// ---------------------------------------------------------------------------------------------
// xt and fresnel-truth (the Fresnel experiment of Section 4)

struct XtArgs {
  CommonOptions common;
  std::string dir, out, frames;
  int row = -1;  ///< -1 = the middle row.
};

void runXt(const XtArgs& args) {
  ThreadScope threads(args.common);
  FrameRange range{-1, -1};
  if (!args.frames.empty()) range = parseFrameRange(args.frames, range);
  std::vector<int> frames = listFrameNumbers(args.dir);
  if (frames.empty()) throw Error(args.dir, "no frame_NNNNNN.exr or .png files");
  int row = args.row >= 0 ? args.row : readFrameImage(frameImagePath(args.dir, frames.front())).height / 2;
  Image xt = xtSliceOfDirectory(args.dir, row, range.begin, range.end);
  std::string ext = fs::path(args.out).extension().string();
  if (ext == ".exr") writeExr(args.out, xt, {{"pixtrace.xtRow", row}});
  else if (ext == ".png") writePng(args.out, xt);
  else throw Error(args.out, "x-t image must be a .png or .exr file");
  std::printf("xt: row %d of %d frame(s) -> %s (%dx%d, time runs down)\n", row, xt.height, args.out.c_str(), xt.width,
              xt.height);
}

void registerXt(CLI::App& app) {
  auto args = std::make_shared<XtArgs>();
  CLI::App* cmd = app.add_subcommand("xt", "Stack one row of every frame into an x-t image (time runs down)");
  cmd->add_option("DIR", args->dir, "Directory of frame_NNNNNN.exr (or .png)")->required();
  cmd->add_option("--row", args->row, "Image row to take (default: the middle row)")->check(CLI::NonNegativeNumber);
  cmd->add_option("--frames", args->frames, "Frames A:B (half-open); default all");
  cmd->add_option("--out", args->out, "Output .png or .exr file")->required();
  addCommonOptions(cmd, args->common);
  cmd->callback([args] { runXt(*args); });
}

struct FresnelTruthArgs {
  CommonOptions common;
  std::string dir, out, frames;
  bool bandLimited = false;
};

void runFresnelTruth(const FresnelTruthArgs& args) {
  ThreadScope threads(args.common);
  Manifest manifest = readManifest(args.dir);
  std::vector<int> frames = framesToProcess(manifest, args.frames, args.dir);
  ensureDistinctDirectories(args.dir, args.out);
  ensureWritableDirectory(args.out);
  ProgressReporter progress(static_cast<long>(frames.size()), "fresnel-truth", args.common.quiet);
  for (int f : frames) {
    writeFrame(args.out, f, fresnelPlaneTruth(manifest.scene, manifest.states[manifest.indexOf(f)], args.bandLimited),
               {{"pixtrace.method", args.bandLimited ? "fresnel-analytic-box-band-limited" : "fresnel-analytic-box"},
                {"pixtrace.frame", f}},
               manifest.fps);
    progress.update();
  }
  progress.done();
  std::printf("fresnel-truth: %zu frame(s) %dx%d of the exact box-filtered pattern -> %s\n", frames.size(),
              manifest.width, manifest.height, args.out.c_str());
}

void registerFresnelTruth(CLI::App& app) {
  auto args = std::make_shared<FresnelTruthArgs>();
  CLI::App* cmd = app.add_subcommand(
      "fresnel-truth", "Write the analytic pixel-box-filtered frames of a `fresnel` scene's G-buffer sequence");
  cmd->add_option("DIR", args->dir, "G-buffer sequence of the fresnel scene (for its scene and frame states)")
      ->required();
  cmd->add_option("--out", args->out, "Output directory for frame_NNNNNN.exr/.png (never DIR)")->required();
  cmd->add_option("--frames", args->frames, "Frames A:B (half-open); default all");
  cmd->add_flag("--band-limited", args->bandLimited,
                "Replace detail above the pixel Nyquist rate by its mean (no aliasing in the truth)");
  addCommonOptions(cmd, args->common);
  cmd->callback([args] { runFresnelTruth(*args); });
}

}  // namespace

void registerEvalCommands(CLI::App& app) {
  registerEval(app);
  registerTaa(app);
  registerFlickerStimulus(app);
  registerXt(app);
  registerFresnelTruth(app);
}

}  // namespace pixtrace::cli
