#include "pixtrace/eval/taa.h"

#include "pixtrace/scene/frame_positions.h"

#include <cmath>
#include <map>
#include <optional>

#include <tbb/parallel_for.h>

#include "pixtrace/core/error.h"

namespace pixtrace {

TaaClamp parseTaaClamp(const std::string& name) {
  if (name == "none") return TaaClamp::None;
  if (name == "minmax") return TaaClamp::MinMax;
  if (name == "variance") return TaaClamp::Variance;
  throw Error("unknown TAA clamp '" + name + "' (expected none, minmax or variance)");
}

TaaHistoryFilter parseTaaHistoryFilter(const std::string& name) {
  if (name == "bilinear") return TaaHistoryFilter::Bilinear;
  if (name == "catmull-rom") return TaaHistoryFilter::CatmullRom;
  throw Error("unknown TAA history filter '" + name + "' (expected bilinear or catmull-rom)");
}

namespace {

Vec3 toYcocg(Vec3 c) {
  return {0.25f * c.x + 0.5f * c.y + 0.25f * c.z, 0.5f * c.x - 0.5f * c.z, -0.25f * c.x + 0.5f * c.y - 0.25f * c.z};
}
Vec3 fromYcocg(Vec3 c) { return {c.x + c.y - c.z, c.x + c.z, c.x - c.y - c.z}; }

Vec3 componentMin(Vec3 a, Vec3 b) { return {std::min(a.x, b.x), std::min(a.y, b.y), std::min(a.z, b.z)}; }
Vec3 componentMax(Vec3 a, Vec3 b) { return {std::max(a.x, b.x), std::max(a.y, b.y), std::max(a.z, b.z)}; }
Vec3 componentClamp(Vec3 v, Vec3 lo, Vec3 hi) { return componentMin(componentMax(v, lo), hi); }

// Where each pixel's current sample was in the previous frame, as motion in raster units.
struct MotionField {
  std::vector<Vec2> motion;         ///< previous raster position - current sample position.
  std::vector<unsigned char> valid;  ///< 0 when the point was behind the previous camera.
  std::vector<float> depth;         ///< Primary view depth, +infinity for misses.
};

// Raster position of a homogeneous raster-space point, or nothing when it is behind the camera.
std::optional<Vec2> dehomogenise(Vec4 h) {
  if (!(h.w > 1e-6f)) return std::nullopt;
  return Vec2{h.x / h.w, h.y / h.w};
}

// The previous raster position of pixel i's sample: surfaces move with their object's previous
// transform, misses are directions at infinity that only the camera rotation moves.
std::optional<Vec2> previousRaster(const GBufferFrame& frame, size_t i, Vec2 sample, const FrameState& state,
                                   const FrameState& previous, const Mat4& previousWorldToRaster,
                                   const FramePositions& previousPositions) {
  const NodeLayer& primary = frame.nodes[0];
  if (!primary.present(i)) {
    Vec3 direction = state.camera.rayDirection(sample);
    return dehomogenise(previousWorldToRaster * Vec4(direction, 0.f));
  }
  uint32_t o = primary.objectId[i];
  if (o >= previous.objectToWorld.size()) return std::nullopt;
  // The surface point (face, u, v) where the object was at the previous frame (deformed, if it deforms).
  Vec3 objectPoint = previousPositions.point(o, primary.faceId[i], primary.u[i], primary.v[i]);
  Vec3 world = previous.objectToWorld[o].point(objectPoint);
  return dehomogenise(previousWorldToRaster * Vec4(world, 1.f));
}

MotionField computeMotion(const GBufferFrame& frame, const FrameState& state, const FrameState& previous,
                          const Scene& scene) {
  const size_t n = frame.pixelCount();
  MotionField field{std::vector<Vec2>(n), std::vector<unsigned char>(n, 0), std::vector<float>(n, INFINITY)};
  const Mat4 previousWorldToRaster = previous.camera.worldToRaster();
  const FramePositions previousPositions(scene, previous.time);
  tbb::parallel_for(0, frame.height, [&](int y) {
    for (int x = 0; x < frame.width; ++x) {
      size_t i = static_cast<size_t>(y) * frame.width + x;
      Vec2 sample{x + frame.sampleX[i], y + frame.sampleY[i]};
      auto raster = previousRaster(frame, i, sample, state, previous, previousWorldToRaster, previousPositions);
      if (frame.nodes[0].present(i)) field.depth[i] = frame.nodes[0].z[i];
      if (!raster) continue;
      field.motion[i] = *raster - sample;
      field.valid[i] = 1;
    }
  });
  return field;
}

// The pixel whose motion pixel (x, y) uses: itself, or with dilation the nearest surface in
// its 3x3 neighbourhood, so that edges of moving objects carry the object's motion.
size_t motionSource(const MotionField& field, int x, int y, int width, int height, bool dilate) {
  size_t best = static_cast<size_t>(y) * width + x;
  if (!dilate) return best;
  for (int dy = -1; dy <= 1; ++dy)
    for (int dx = -1; dx <= 1; ++dx) {
      int xs = x + dx, ys = y + dy;
      if (xs < 0 || ys < 0 || xs >= width || ys >= height) continue;
      size_t j = static_cast<size_t>(ys) * width + xs;
      if (field.depth[j] < field.depth[best]) best = j;
    }
  return best;
}

Vec3 texel(const Image& image, int x, int y) {
  return image.rgb(std::clamp(x, 0, image.width - 1), std::clamp(y, 0, image.height - 1));
}

// Catmull-Rom weights of the four taps around a fractional position t in [0,1).
std::array<float, 4> catmullRomWeights(float t) {
  return {t * (-0.5f + t * (1.f - 0.5f * t)), 1.f + t * t * (-2.5f + 1.5f * t), t * (0.5f + t * (2.f - 1.5f * t)),
          t * t * (-0.5f + 0.5f * t)};
}

// Resamples the history at a raster position (texel centres at integer + 0.5; edges clamped).
Vec3 sampleHistory(const Image& history, Vec2 raster, TaaHistoryFilter filter) {
  float px = raster.x - 0.5f, py = raster.y - 0.5f;
  int ix = static_cast<int>(std::floor(px)), iy = static_cast<int>(std::floor(py));
  float tx = px - ix, ty = py - iy;
  if (filter == TaaHistoryFilter::Bilinear) {
    return lerp(lerp(texel(history, ix, iy), texel(history, ix + 1, iy), tx),
                lerp(texel(history, ix, iy + 1), texel(history, ix + 1, iy + 1), tx), ty);
  }
  std::array<float, 4> wx = catmullRomWeights(tx), wy = catmullRomWeights(ty);
  Vec3 sum;
  for (int j = 0; j < 4; ++j)
    for (int i = 0; i < 4; ++i) sum += texel(history, ix - 1 + i, iy - 1 + j) * (wx[i] * wy[j]);
  return sum;
}

// The history's alpha at a raster position, bilinear (an interpolating filter cannot leave [0, 1]).
float sampleHistoryAlpha(const Image& history, Vec2 raster) {
  float px = raster.x - 0.5f, py = raster.y - 0.5f;
  int ix = static_cast<int>(std::floor(px)), iy = static_cast<int>(std::floor(py));
  float tx = px - ix, ty = py - iy;
  auto alphaAt = [&](int x, int y) {
    x = std::clamp(x, 0, history.width - 1);
    y = std::clamp(y, 0, history.height - 1);
    return history.rgba[4 * (static_cast<size_t>(y) * history.width + x) + 3];
  };
  float top = alphaAt(ix, iy) + (alphaAt(ix + 1, iy) - alphaAt(ix, iy)) * tx;
  float bottom = alphaAt(ix, iy + 1) + (alphaAt(ix + 1, iy + 1) - alphaAt(ix, iy + 1)) * tx;
  return top + (bottom - top) * ty;
}

// The current sample's coverage: 1 where the primary ray hit a surface, 0 on the background.
float frameCoverage(const GBufferFrame& frame, int x, int y) {
  x = std::clamp(x, 0, frame.width - 1);
  y = std::clamp(y, 0, frame.height - 1);
  return frame.nodes[0].present(static_cast<size_t>(y) * frame.width + x) ? 1.f : 0.f;
}

// Bounds the history's alpha by the coverage of the current 3x3 neighbourhood, as the colour is
// bounded: a pixel whose neighbourhood is all background cannot keep an object's coverage.
float rectifyHistoryAlpha(float history, const GBufferFrame& frame, int x, int y, const TaaSettings& settings) {
  if (settings.clamp == TaaClamp::None) return history;
  float lo = 1, hi = 0;
  for (int dy = -1; dy <= 1; ++dy)
    for (int dx = -1; dx <= 1; ++dx) {
      float c = frameCoverage(frame, x + dx, y + dy);
      lo = std::min(lo, c);
      hi = std::max(hi, c);
    }
  return std::clamp(history, lo, hi);
}

Vec3 frameColor(const GBufferFrame& frame, int x, int y) {
  x = std::clamp(x, 0, frame.width - 1);
  y = std::clamp(y, 0, frame.height - 1);
  size_t i = static_cast<size_t>(y) * frame.width + x;
  return frame.pixelColour(i);
}

// Bounds the history by the current 3x3 neighbourhood in YCoCg, so that colours which are no
// longer present around the pixel (disocclusion, lighting change) are not kept.
Vec3 rectifyHistory(Vec3 history, const GBufferFrame& frame, int x, int y, const TaaSettings& settings) {
  if (settings.clamp == TaaClamp::None) return history;
  Vec3 lo(INFINITY), hi(-INFINITY), sum, sumSquares;
  for (int dy = -1; dy <= 1; ++dy)
    for (int dx = -1; dx <= 1; ++dx) {
      Vec3 c = toYcocg(frameColor(frame, x + dx, y + dy));
      lo = componentMin(lo, c);
      hi = componentMax(hi, c);
      sum += c;
      sumSquares += c * c;
    }
  if (settings.clamp == TaaClamp::Variance) {
    Vec3 mean = sum / 9.f, variance = componentMax(sumSquares / 9.f - mean * mean, Vec3(0.f));
    Vec3 sigma{std::sqrt(variance.x), std::sqrt(variance.y), std::sqrt(variance.z)};
    lo = mean - sigma * settings.varianceGamma;
    hi = mean + sigma * settings.varianceGamma;
  }
  return fromYcocg(componentClamp(toYcocg(history), lo, hi));
}

bool onScreen(Vec2 raster, int width, int height) {
  return raster.x >= 0 && raster.y >= 0 && raster.x < width && raster.y < height;
}

}  // namespace

TemporalAntiAliasing::TemporalAntiAliasing(TaaSettings settings, const Scene* scene)
    : settings_(settings), scene_(scene) {
  if (!scene) throw Error("TAA needs the scene's geometry to reproject surface points");
  if (!(settings_.alpha > 0 && settings_.alpha <= 1)) throw Error("TAA: --alpha must be in (0, 1]");
}

void TemporalAntiAliasing::reset() { hasHistory_ = false; }

Image TemporalAntiAliasing::process(const GBufferFrame& frame, const FrameState& state) {
  if (frame.nodes.empty()) throw Error("TAA: G-buffer frame has no primary node layer");
  if (hasHistory_ && (history_.width != frame.width || history_.height != frame.height)) reset();
  const int w = frame.width, h = frame.height;
  Image output(w, h);
  std::vector<unsigned char> rejected(frame.pixelCount(), 0);
  const bool useHistory = hasHistory_;
  MotionField field = useHistory ? computeMotion(frame, state, previousState_, *scene_) : MotionField{};
  tbb::parallel_for(0, h, [&](int y) {
    for (int x = 0; x < w; ++x) {
      Vec3 current = frameColor(frame, x, y);
      Vec3 result = current;
      float coverage = frameCoverage(frame, x, y), alpha = coverage;
      size_t i = static_cast<size_t>(y) * w + x;
      std::optional<Vec2> historyPosition;
      if (useHistory) {
        size_t source = motionSource(field, x, y, w, h, settings_.dilateMotion);
        if (field.valid[source]) historyPosition = Vec2{x + 0.5f, y + 0.5f} + field.motion[source];
      }
      if (historyPosition && onScreen(*historyPosition, w, h)) {
        Vec3 history = sampleHistory(history_, *historyPosition, settings_.historyFilter);
        result = lerp(rectifyHistory(history, frame, x, y, settings_), current, settings_.alpha);
        float historyAlpha = rectifyHistoryAlpha(sampleHistoryAlpha(history_, *historyPosition), frame, x, y, settings_);
        alpha = historyAlpha + (coverage - historyAlpha) * settings_.alpha;
      } else {
        rejected[i] = 1;
      }
      output.set(x, y, result, alpha);
    }
  });
  stats_.pixels = frame.pixelCount();
  stats_.historyRejected = static_cast<size_t>(std::count(rejected.begin(), rejected.end(), 1));
  history_ = output;
  previousState_ = state;
  hasHistory_ = true;
  return output;
}

}  // namespace pixtrace
