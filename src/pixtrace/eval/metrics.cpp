#include "pixtrace/eval/metrics.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <regex>
#include <set>

#include <nlohmann/json.hpp>
#include <tbb/parallel_for.h>

#include "pixtrace/core/error.h"
#include "pixtrace/gbuffer/gbuffer_io.h"
#include "pixtrace/core/files.h"

namespace fs = std::filesystem;

namespace pixtrace {

// ---------------------------------------------------------------------------------------------
// Masks and display planes

size_t PixelMask::countSelected(size_t n) const {
  if (selected.empty()) return n;
  return static_cast<size_t>(std::count(selected.begin(), selected.end(), 1));
}

PixelMask maskFromImage(const Image& image) {
  PixelMask mask{image.width, image.height, std::vector<unsigned char>(image.pixelCount())};
  for (size_t i = 0; i < image.pixelCount(); ++i) mask.selected[i] = image.rgba[4 * i] >= 0.5f ? 1 : 0;
  return mask;
}

std::vector<Plane> srgbPlanes(const Image& image) {
  std::vector<Plane> planes(3, Plane{image.width, image.height, std::vector<float>(image.pixelCount())});
  for (size_t i = 0; i < image.pixelCount(); ++i)
    for (int c = 0; c < 3; ++c) planes[c].values[i] = linearToSrgb(image.rgba[4 * i + c]);
  return planes;
}

static Plane lumaOfPlanes(const std::vector<Plane>& rgb) {
  Plane luma{rgb[0].width, rgb[0].height, std::vector<float>(rgb[0].values.size())};
  for (size_t i = 0; i < luma.values.size(); ++i)
    luma.values[i] = 0.2126f * rgb[0].values[i] + 0.7152f * rgb[1].values[i] + 0.0722f * rgb[2].values[i];
  return luma;
}

Plane srgbLuma(const Image& image) { return lumaOfPlanes(srgbPlanes(image)); }

void requireFinite(const Image& image, const std::string& name) {
  for (size_t i = 0; i < image.pixelCount(); ++i)
    for (int c = 0; c < 3; ++c)
      if (!std::isfinite(image.rgba[4 * i + c])) {
        int x = static_cast<int>(i % image.width), y = static_cast<int>(i / image.width);
        throw Error(name, std::string(std::isnan(image.rgba[4 * i + c]) ? "NaN" : "infinite value") +
                              " at pixel (" + std::to_string(x) + ", " + std::to_string(y) + ")");
      }
}

// ---------------------------------------------------------------------------------------------
// PSNR

static double meanSquaredErrorOfPlanes(const std::vector<Plane>& a, const std::vector<Plane>& b,
                                       const PixelMask& mask) {
  double sum = 0;
  size_t n = a[0].values.size(), counted = 0;
  for (size_t i = 0; i < n; ++i) {
    if (!mask.counts(i)) continue;
    ++counted;
    for (int c = 0; c < 3; ++c) {
      double d = static_cast<double>(a[c].values[i]) - b[c].values[i];
      sum += d * d;
    }
  }
  return counted ? sum / (3.0 * counted) : 0.0;
}

double meanSquaredErrorSrgb(const Image& out, const Image& ref, const PixelMask& mask) {
  return meanSquaredErrorOfPlanes(srgbPlanes(out), srgbPlanes(ref), mask);
}

double psnrFromMse(double mse) {
  return mse > 0 ? -10.0 * std::log10(mse) : std::numeric_limits<double>::infinity();
}

double psnrSrgb(const Image& out, const Image& ref, const PixelMask& mask) {
  return psnrFromMse(meanSquaredErrorSrgb(out, ref, mask));
}

// ---------------------------------------------------------------------------------------------
// SSIM

namespace {

std::vector<double> gaussianWeights(int radius, double sigma) {
  std::vector<double> g(2 * radius + 1);
  for (int k = -radius; k <= radius; ++k) g[k + radius] = std::exp(-0.5 * k * k / (sigma * sigma));
  return g;
}

// One separable pass: the weighted mean along x (step 1) or y (step width) of each pixel, with
// the window cut at the border and renormalised, so every pixel has a defined local mean.
std::vector<double> windowMeanPass(const std::vector<double>& v, int width, int height,
                                   const std::vector<double>& g, bool alongX) {
  int radius = static_cast<int>(g.size() / 2);
  std::vector<double> out(v.size());
  tbb::parallel_for(0, height, [&](int y) {
    for (int x = 0; x < width; ++x) {
      double sum = 0, weight = 0;
      for (int k = -radius; k <= radius; ++k) {
        int xs = alongX ? x + k : x, ys = alongX ? y : y + k;
        if (xs < 0 || ys < 0 || xs >= width || ys >= height) continue;
        sum += g[k + radius] * v[static_cast<size_t>(ys) * width + xs];
        weight += g[k + radius];
      }
      out[static_cast<size_t>(y) * width + x] = sum / weight;
    }
  });
  return out;
}

std::vector<double> windowMean(const std::vector<double>& v, int width, int height, const std::vector<double>& g) {
  return windowMeanPass(windowMeanPass(v, width, height, g, true), width, height, g, false);
}

}  // namespace

Plane ssimMap(const Plane& a, const Plane& b, const SsimParameters& p) {
  const int w = a.width, h = a.height;
  const size_t n = a.values.size();
  std::vector<double> va(n), vb(n), aa(n), bb(n), ab(n);
  for (size_t i = 0; i < n; ++i) {
    va[i] = a.values[i];
    vb[i] = b.values[i];
    aa[i] = va[i] * va[i];
    bb[i] = vb[i] * vb[i];
    ab[i] = va[i] * vb[i];
  }
  std::vector<double> g = gaussianWeights(p.radius, p.sigma);
  std::vector<double> muA = windowMean(va, w, h, g), muB = windowMean(vb, w, h, g);
  std::vector<double> eAA = windowMean(aa, w, h, g), eBB = windowMean(bb, w, h, g), eAB = windowMean(ab, w, h, g);
  const double c1 = p.k1 * p.k1, c2 = p.k2 * p.k2;
  Plane map{w, h, std::vector<float>(n)};
  for (size_t i = 0; i < n; ++i) {
    double varA = eAA[i] - muA[i] * muA[i], varB = eBB[i] - muB[i] * muB[i];
    double cov = eAB[i] - muA[i] * muB[i];
    map.values[i] = static_cast<float>(((2 * muA[i] * muB[i] + c1) * (2 * cov + c2)) /
                                       ((muA[i] * muA[i] + muB[i] * muB[i] + c1) * (varA + varB + c2)));
  }
  return map;
}

static double maskedMean(const Plane& plane, const PixelMask& mask) {
  double sum = 0;
  size_t counted = 0;
  for (size_t i = 0; i < plane.values.size(); ++i)
    if (mask.counts(i)) {
      sum += plane.values[i];
      ++counted;
    }
  return counted ? sum / counted : 0.0;
}

double ssimSrgbLuma(const Image& out, const Image& ref, const PixelMask& mask, const SsimParameters& parameters) {
  return maskedMean(ssimMap(srgbLuma(out), srgbLuma(ref), parameters), mask);
}

// ---------------------------------------------------------------------------------------------
// Flicker

FlickerAccumulator::FlickerAccumulator(int width, int height, int frameCount, double fps, PixelMask mask,
                                       FlickerBand band)
    : width_(width), height_(height), frameCount_(frameCount), fps_(fps), mask_(std::move(mask)) {
  const double slack = 1e-9;  // frequencies on the band's edges count as inside
  for (int k = 1; 2 * k <= frameCount; ++k) {
    double f = k * fps / frameCount;
    if (f < band.lowHz - slack || f > band.highHz + slack) continue;
    bins_.push_back(k);
    // One-sided power: positive and negative frequencies fold onto k, except Nyquist (2k == N).
    double fold = 2 * k == frameCount ? 1.0 : 2.0;
    binScale_.push_back(fold / (static_cast<double>(frameCount) * frameCount));
  }
  size_t n = static_cast<size_t>(width) * height;
  re_.assign(n * bins_.size(), 0.0);
  im_.assign(n * bins_.size(), 0.0);
}

void FlickerAccumulator::add(const std::vector<float>& error) {
  const size_t n = static_cast<size_t>(width_) * height_;
  if (error.size() != n) throw Error("flicker: error frame has the wrong size");
  if (added_ >= frameCount_) throw Error("flicker: more frames added than announced");
  const size_t nb = bins_.size();
  std::vector<double> cosT(nb), sinT(nb);
  for (size_t j = 0; j < nb; ++j) {
    double angle = -2.0 * M_PI * bins_[j] * added_ / frameCount_;
    cosT[j] = std::cos(angle);
    sinT[j] = std::sin(angle);
  }
  tbb::parallel_for(size_t(0), n, [&](size_t i) {
    for (size_t j = 0; j < nb; ++j) {
      re_[i * nb + j] += error[i] * cosT[j];
      im_[i * nb + j] += error[i] * sinT[j];
    }
  });
  if (added_ > 0) {
    double sum = 0;
    size_t counted = 0;
    for (size_t i = 0; i < n; ++i)
      if (mask_.counts(i)) {
        sum += std::abs(static_cast<double>(error[i]) - previous_[i]);
        ++counted;
      }
    double change = counted ? sum / counted : 0.0;
    perFrameChange_.push_back(change);
    changeSum_ += change;
  } else {
    perFrameChange_.push_back(std::nullopt);
  }
  previous_ = error;
  ++added_;
}

FlickerMeasures FlickerAccumulator::finish() const {
  if (added_ != frameCount_)
    throw Error("flicker: " + std::to_string(added_) + " of " + std::to_string(frameCount_) + " frames added");
  FlickerMeasures m;
  m.perFrameChange = perFrameChange_;
  for (int k : bins_) m.bandFrequencies.push_back(k * fps_ / frameCount_);
  if (frameCount_ < 2) return m;
  m.meanAbsoluteChange = changeSum_ / (frameCount_ - 1);
  const size_t n = static_cast<size_t>(width_) * height_, nb = bins_.size();
  double sum = 0;
  size_t counted = 0;
  for (size_t i = 0; i < n; ++i) {
    if (!mask_.counts(i)) continue;
    ++counted;
    for (size_t j = 0; j < nb; ++j)
      sum += binScale_[j] * (re_[i * nb + j] * re_[i * nb + j] + im_[i * nb + j] * im_[i * nb + j]);
  }
  m.bandEnergy = counted ? sum / counted : 0.0;
  return m;
}

// ---------------------------------------------------------------------------------------------
// Comparing files

namespace {

// What one frame pair contributes: its metrics and its luma error image.
struct FramePair {
  FrameMetrics metrics;
  std::vector<float> lumaError;
};

FramePair measureFramePair(const Image& out, const Image& ref, const PixelMask& mask) {
  std::vector<Plane> a = srgbPlanes(out), b = srgbPlanes(ref);
  Plane lumaA = lumaOfPlanes(a), lumaB = lumaOfPlanes(b);
  FramePair pair;
  pair.metrics.mse = meanSquaredErrorOfPlanes(a, b, mask);
  pair.metrics.psnr = psnrFromMse(pair.metrics.mse);
  pair.metrics.ssim = maskedMean(ssimMap(lumaA, lumaB), mask);
  pair.lumaError.resize(lumaA.values.size());
  for (size_t i = 0; i < lumaA.values.size(); ++i) pair.lumaError[i] = lumaA.values[i] - lumaB.values[i];
  return pair;
}

std::string sizeText(int w, int h) { return std::to_string(w) + "x" + std::to_string(h); }

Image readFiniteImage(const std::string& path) {
  Image image = readFrameImage(path);
  requireFinite(image, path);
  return image;
}

void requireSameSize(const Image& image, const std::string& path, int width, int height, const std::string& what) {
  if (image.width != width || image.height != height)
    throw Error(path, "is " + sizeText(image.width, image.height) + " but " + what + " is " + sizeText(width, height));
}

PixelMask checkedMask(const CompareOptions& options, int width, int height) {
  if (!options.mask) return {};
  requireSameSize(*options.mask, options.maskName, width, height, "each frame");
  PixelMask mask = maskFromImage(*options.mask);
  if (mask.countSelected(mask.selected.size()) == 0)
    throw Error(options.maskName, "mask selects no pixel (pixels with red >= 0.5 are counted)");
  return mask;
}

void summarise(SequenceMetrics& result) {
  double mseSum = 0, psnrSum = 0, ssimSum = 0;
  for (const FrameMetrics& f : result.frames) {
    mseSum += f.mse;
    psnrSum += f.psnr;
    ssimSum += f.ssim;
  }
  double n = static_cast<double>(result.frames.size());
  result.meanMse = mseSum / n;
  result.psnr = psnrFromMse(result.meanMse);
  result.meanPsnr = psnrSum / n;
  result.meanSsim = ssimSum / n;
}

std::optional<double> manifestFps(const std::string& dir) {
  fs::path path = fs::path(dir) / "manifest.json";
  if (!fs::exists(path)) return std::nullopt;
  nlohmann::json json = nlohmann::json::parse(readTextFile(path.string()), nullptr, false);
  if (json.is_discarded() || !json.is_object() || !json.contains("fps") || !json["fps"].is_number())
    return std::nullopt;
  double fps = json["fps"].get<double>();
  return fps > 0 ? std::optional<double>(fps) : std::nullopt;
}

void chooseFps(SequenceMetrics& result, const CompareOptions& options, const std::string& outDir,
               const std::string& refDir) {
  if (options.fps) {
    result.fps = *options.fps;
    result.fpsSource = "--fps";
    return;
  }
  for (const std::string& dir : {refDir, outDir})
    if (auto fps = manifestFps(dir)) {
      result.fps = *fps;
      result.fpsSource = (fs::path(dir) / "manifest.json").string();
      return;
    }
  result.fps = 24;
  result.fpsSource = "default";
}

bool inRange(int frame, const CompareOptions& options) {
  return (options.firstFrame < 0 || frame >= options.firstFrame) && (options.endFrame < 0 || frame < options.endFrame);
}

std::vector<int> framesInRange(const std::string& dir, const CompareOptions& options) {
  std::vector<int> all = listFrameNumbers(dir), selected;
  std::copy_if(all.begin(), all.end(), std::back_inserter(selected), [&](int f) { return inRange(f, options); });
  if (selected.empty()) {
    std::string range = options.firstFrame < 0 && options.endFrame < 0
                            ? ""
                            : " in range " + std::to_string(std::max(options.firstFrame, 0)) + ":" +
                                  (options.endFrame < 0 ? std::string("end") : std::to_string(options.endFrame));
    throw Error(dir, "no frames" + range + (all.empty() ? " (no frame_NNNNNN.exr or .png files)" : ""));
  }
  return selected;
}

// The first frame in `have` missing from `lack`, or -1.
int firstMissing(const std::vector<int>& have, const std::vector<int>& lack) {
  std::set<int> lacking(lack.begin(), lack.end());
  for (int f : have)
    if (!lacking.count(f)) return f;
  return -1;
}

std::vector<int> matchedFrames(const std::string& outDir, const std::string& refDir, const CompareOptions& options) {
  std::vector<int> out = framesInRange(outDir, options), ref = framesInRange(refDir, options);
  if (out == ref) return out;
  std::string counts = " (OUT has " + std::to_string(out.size()) + " frames, REF has " + std::to_string(ref.size()) + ")";
  if (int f = firstMissing(out, ref); f >= 0)
    throw Error(refDir, "frame " + std::to_string(f) + " is missing but present in " + outDir + counts);
  int f = firstMissing(ref, out);
  throw Error(outDir, "frame " + std::to_string(f) + " is missing but present in " + refDir + counts);
}

}  // namespace

std::vector<int> listFrameNumbers(const std::string& dir) {
  if (!fs::is_directory(dir)) throw Error(dir, "is not a directory");
  static const std::regex pattern(R"(frame_(\d{6})\.(exr|png))");
  std::set<int> exr, png;
  for (const auto& entry : fs::directory_iterator(dir)) {
    std::smatch match;
    std::string name = entry.path().filename().string();
    if (!std::regex_match(name, match, pattern)) continue;
    (match[2] == "exr" ? exr : png).insert(std::stoi(match[1]));
  }
  const std::set<int>& chosen = exr.empty() ? png : exr;
  return {chosen.begin(), chosen.end()};
}

std::string frameImagePath(const std::string& dir, int frame) {
  std::string exr = sequenceFilePath(dir, frame, "exr");
  return fs::exists(exr) ? exr : sequenceFilePath(dir, frame, "png");
}

SequenceMetrics compareImageFiles(const std::string& outPath, const std::string& refPath,
                                  const CompareOptions& options) {
  Image out = readFiniteImage(outPath), ref = readFiniteImage(refPath);
  requireSameSize(ref, refPath, out.width, out.height, outPath);
  PixelMask mask = checkedMask(options, out.width, out.height);
  SequenceMetrics result;
  result.width = out.width;
  result.height = out.height;
  result.maskedPixels = mask.countSelected(out.pixelCount());
  result.fpsSource = "single image";
  FramePair pair = measureFramePair(out, ref, mask);
  result.frames.push_back(pair.metrics);
  FlickerAccumulator flicker(out.width, out.height, 1, 24, mask);
  flicker.add(pair.lumaError);
  result.flicker = flicker.finish();
  summarise(result);
  return result;
}

SequenceMetrics compareSequences(const std::string& outDir, const std::string& refDir,
                                 const CompareOptions& options, const std::function<void()>& onFrame) {
  std::vector<int> frames = matchedFrames(outDir, refDir, options);
  SequenceMetrics result;
  chooseFps(result, options, outDir, refDir);
  std::optional<FlickerAccumulator> flicker;
  PixelMask mask;
  std::string firstPath;
  for (size_t index = 0; index < frames.size(); ++index) {
    int f = frames[index];
    std::string outPath = frameImagePath(outDir, f), refPath = frameImagePath(refDir, f);
    Image out = readFiniteImage(outPath), ref = readFiniteImage(refPath);
    if (index == 0) {
      firstPath = outPath;
      result.width = out.width;
      result.height = out.height;
      mask = checkedMask(options, out.width, out.height);
      result.maskedPixels = mask.countSelected(out.pixelCount());
      flicker.emplace(out.width, out.height, static_cast<int>(frames.size()), result.fps, mask);
    }
    requireSameSize(out, outPath, result.width, result.height, firstPath);
    requireSameSize(ref, refPath, result.width, result.height, firstPath);
    FramePair pair = measureFramePair(out, ref, mask);
    pair.metrics.frame = f;
    flicker->add(pair.lumaError);
    result.frames.push_back(pair.metrics);
    if (index > 0 && f != frames[index - 1] + 1) result.framesConsecutive = false;
    if (onFrame) onFrame();
  }
  result.flicker = flicker->finish();
  for (size_t i = 0; i < result.frames.size(); ++i) result.frames[i].flickerChange = result.flicker.perFrameChange[i];
  summarise(result);
  return result;
}

}  // namespace pixtrace
