#include "pixtrace/eval/report.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <regex>
#include <set>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "pixtrace/core/error.h"
#include "pixtrace/core/files.h"
#include "pixtrace/eval/report_page.h"
#include "pixtrace/eval/video.h"

namespace fs = std::filesystem;

namespace pixtrace {
namespace {

std::string pngPath(const std::string& dir, const char* stem, int frame) {
  return (fs::path(dir) / fmt::format("{}_{:06d}.png", stem, frame)).string();
}

// Measures every method against the reference; throws on the first bad input.
std::vector<ReportedMethod> measureMethods(const ReportSettings& settings, const ReportProgress& progress,
                                           long& done, long total) {
  std::vector<ReportedMethod> measured;
  for (const ReportMethod& method : settings.methods) {
    SequenceMetrics metrics = compareSequences(method.dir, settings.referenceDir, settings.compare, [&] {
      if (progress) progress(++done, total);
    });
    measured.push_back({method.name, std::move(metrics)});
  }
  return measured;
}

// The heat map of out's luma error against ref.
Image errorHeatMap(const Image& out, const Image& ref, float scale) {
  Plane a = srgbLuma(out), b = srgbLuma(ref);
  Image heat(out.width, out.height);
  for (size_t i = 0; i < heat.pixelCount(); ++i) {
    Vec3 display = heatMapColour(std::abs(a.values[i] - b.values[i]), scale);
    int x = static_cast<int>(i % heat.width), y = static_cast<int>(i / heat.width);
    heat.set(x, y, {srgbToLinear(display.x), srgbToLinear(display.y), srgbToLinear(display.z)});
  }
  return heat;
}

// Writes the reference's and every method's frames (and heat maps) as PNGs into the report.
void writeFrames(const ReportSettings& settings, const std::vector<int>& frames, const ReportProgress& progress,
                 long& done, long total) {
  std::string referenceOut = reportSequenceDir(settings.outDir, "");
  ensureWritableDirectory(referenceOut);
  for (const ReportMethod& method : settings.methods) ensureWritableDirectory(reportSequenceDir(settings.outDir, method.name));
  for (int f : frames) {
    Image ref = readImage(frameImagePath(settings.referenceDir, f));
    writePng(pngPath(referenceOut, "frame", f), ref);
    for (const ReportMethod& method : settings.methods) {
      Image out = readImage(frameImagePath(method.dir, f));
      std::string dir = reportSequenceDir(settings.outDir, method.name);
      writePng(pngPath(dir, "frame", f), out);
      writePng(pngPath(dir, "error", f), errorHeatMap(out, ref, settings.heatMapScale));
      if (progress) progress(++done, total);
    }
  }
}

std::vector<std::string> writeVideos(const ReportSettings& settings, double fps) {
  std::vector<std::string> sequenceDirs = {reportSequenceDir(settings.outDir, "")};
  for (const ReportMethod& method : settings.methods) sequenceDirs.push_back(reportSequenceDir(settings.outDir, method.name));
  std::vector<std::string> videos;
  for (const std::string& dir : sequenceDirs) {
    videos.push_back((fs::path(dir) / "video.mp4").string());
    writeSequenceVideo(dir, fps, videos.back());
  }
  videos.push_back((fs::path(settings.outDir) / "comparison.mp4").string());
  writeComparisonVideo(sequenceDirs, fps, videos.back());
  return videos;
}

nlohmann::json jsonNumber(double value) { return std::isfinite(value) ? nlohmann::json(value) : nlohmann::json(); }
nlohmann::json jsonNumber(const std::optional<double>& value) { return value ? jsonNumber(*value) : nlohmann::json(); }

nlohmann::json reportJson(const ReportSettings& settings, const ReportResult& result) {
  nlohmann::json methods = nlohmann::json::array();
  for (size_t i = 0; i < result.methods.size(); ++i) {
    const SequenceMetrics& m = result.methods[i].metrics;
    nlohmann::json frames = nlohmann::json::array();
    for (const FrameMetrics& f : m.frames)
      frames.push_back({{"frame", f.frame}, {"psnr", jsonNumber(f.psnr)}, {"ssim", f.ssim},
                        {"flickerChange", jsonNumber(f.flickerChange)}});
    methods.push_back({{"name", result.methods[i].name}, {"dir", settings.methods[i].dir},
                       {"psnr", jsonNumber(m.psnr)}, {"meanSsim", m.meanSsim},
                       {"flickerMeanAbsChange", jsonNumber(m.flicker.meanAbsoluteChange)},
                       {"flickerBandEnergy", jsonNumber(m.flicker.bandEnergy)}, {"frames", frames}});
  }
  return {{"title", settings.title}, {"reference", settings.referenceDir}, {"fps", result.fps},
          {"frames", result.frames}, {"heatMapScale", settings.heatMapScale}, {"methods", methods}};
}

// True when `inner` is the directory `outer` or lies inside it (neither needs to exist).
bool isSameOrInside(const std::string& inner, const std::string& outer) {
  std::error_code ec;
  fs::path a = fs::weakly_canonical(fs::absolute(inner), ec), b = fs::weakly_canonical(fs::absolute(outer), ec);
  if (!a.has_filename()) a = a.parent_path();
  if (!b.has_filename()) b = b.parent_path();
  auto [endB, endA] = std::mismatch(b.begin(), b.end(), a.begin(), a.end());
  return endB == b.end();
}

// Frames the report will show: the reference's within the compared range.
long countReferenceFrames(const ReportSettings& settings) {
  const CompareOptions& o = settings.compare;
  std::vector<int> frames = listFrameNumbers(settings.referenceDir);
  return std::count_if(frames.begin(), frames.end(), [&](int f) {
    return (o.firstFrame < 0 || f >= o.firstFrame) && (o.endFrame < 0 || f < o.endFrame);
  });
}

}  // namespace

std::string reportSequenceDir(const std::string& outDir, const std::string& methodName) {
  return methodName.empty() ? (fs::path(outDir) / "reference").string()
                            : (fs::path(outDir) / "methods" / methodName).string();
}

void validateReportSettings(const ReportSettings& settings) {
  if (settings.methods.empty()) throw Error("--method: give at least one NAME=DIR to compare");
  if (settings.referenceDir.empty()) throw Error("--reference: the reference directory is required");
  static const std::regex safeName(R"([A-Za-z0-9][A-Za-z0-9._+-]*)");
  std::set<std::string> names;
  for (const ReportMethod& m : settings.methods) {
    if (!std::regex_match(m.name, safeName))
      throw Error("--method " + m.name + "=" + m.dir + ": NAME must be letters, digits and . _ + - (it names a folder)");
    if (m.name == "reference") throw Error("--method " + m.name + "=" + m.dir + ": the name 'reference' is the reference's");
    if (!names.insert(m.name).second) throw Error("--method " + m.name + ": the name is given twice");
    if (m.dir.empty()) throw Error("--method " + m.name + "=: DIR is empty");
  }
  if (!(settings.heatMapScale > 0)) throw Error(fmt::format("--heat-scale must be positive, got {}", settings.heatMapScale));
  std::vector<std::string> inputs = {settings.referenceDir};
  for (const ReportMethod& m : settings.methods) inputs.push_back(m.dir);
  for (const std::string& input : inputs)
    if (isSameOrInside(settings.outDir, input) || isSameOrInside(input, settings.outDir))
      throw Error(settings.outDir, "the report folder must not be, contain or lie inside the input " + input);
}

ReportResult writeReport(const ReportSettings& settings, const ReportProgress& progress) {
  validateReportSettings(settings);
  if (settings.video) requireFfmpeg();
  long done = 0, total = 2 * countReferenceFrames(settings) * static_cast<long>(settings.methods.size());
  ReportResult result;
  result.methods = measureMethods(settings, progress, done, total);
  for (const FrameMetrics& f : result.methods.front().metrics.frames) result.frames.push_back(f.frame);
  result.fps = result.methods.front().metrics.fps;

  ensureWritableDirectory(settings.outDir);
  // An older report's page would make a half-rewritten folder look complete.
  fs::remove(fs::path(settings.outDir) / "index.html");
  writeFrames(settings, result.frames, progress, done, total);
  if (settings.video) result.videos = writeVideos(settings, result.fps);
  writeFileAtomically((fs::path(settings.outDir) / "report.json").string(), reportJson(settings, result).dump(1) + "\n");
  result.indexPath = (fs::path(settings.outDir) / "index.html").string();
  writeFileAtomically(result.indexPath, reportPageHtml(settings, result));
  return result;
}

Vec3 heatMapColour(float error, float scale) {
  // Black, purple, red, orange, pale yellow: dark means small, and brightness alone orders errors.
  static const Vec3 stops[] = {{0.f, 0.f, 0.016f}, {0.341f, 0.063f, 0.431f}, {0.737f, 0.216f, 0.329f},
                               {0.976f, 0.557f, 0.035f}, {0.988f, 1.f, 0.643f}};
  constexpr int last = 4;
  float t = std::clamp(error / scale, 0.f, 1.f) * last;
  int i = std::min(static_cast<int>(t), last - 1);
  float u = t - i;
  return stops[i] * (1 - u) + stops[i + 1] * u;
}

}  // namespace pixtrace
