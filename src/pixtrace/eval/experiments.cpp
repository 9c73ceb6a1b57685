#include "pixtrace/eval/experiments.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>

#include <fmt/format.h>

#include "pixtrace/core/error.h"
#include "pixtrace/gbuffer/gbuffer_io.h"
#include "pixtrace/core/files.h"

namespace pixtrace {

// ---------------------------------------------------------------------------------------------
// x-t slices

static void copyRow(Image& xt, int t, const Image& frame, int row, const std::string& name) {
  if (frame.width != xt.width) throw Error(name, fmt::format("is {} pixels wide, not {}", frame.width, xt.width));
  if (row < 0 || row >= frame.height) throw Error(name, fmt::format("has no row {} (height {})", row, frame.height));
  std::copy_n(&frame.rgba[4 * static_cast<size_t>(row) * frame.width], 4 * static_cast<size_t>(frame.width),
              &xt.rgba[4 * static_cast<size_t>(t) * xt.width]);
}

Image xtSlice(const std::vector<Image>& frames, int row) {
  if (frames.empty()) throw Error("x-t slice: no frames");
  Image xt(frames[0].width, static_cast<int>(frames.size()));
  for (size_t t = 0; t < frames.size(); ++t) copyRow(xt, static_cast<int>(t), frames[t], row, fmt::format("frame {}", t));
  return xt;
}

Image xtSliceOfDirectory(const std::string& dir, int row, int firstFrame, int endFrame) {
  std::vector<int> frames;
  for (int f : listFrameNumbers(dir))
    if ((firstFrame < 0 || f >= firstFrame) && (endFrame < 0 || f < endFrame)) frames.push_back(f);
  if (frames.empty()) throw Error(dir, "no frames to slice");
  Image xt;
  for (size_t t = 0; t < frames.size(); ++t) {
    std::string path = frameImagePath(dir, frames[t]);
    Image frame = readFrameImage(path);
    if (t == 0) xt = Image(frame.width, static_cast<int>(frames.size()));
    copyRow(xt, static_cast<int>(t), frame, row, path);
  }
  return xt;
}

// ---------------------------------------------------------------------------------------------
// The Fresnel pattern's exact box filter

double fresnelBoxAverage(double k, double s0, double s1) {
  double span = s1 - s0;
  if (std::abs(span) < 1e-15) return std::sin(k * s0 * s0);
  // The phase k s^2 advances at 2 k |s|, so the local period is pi / (k |s|).
  double fastest = std::max(std::abs(s0), std::abs(s1));
  double period = fastest > 0 ? M_PI / (std::abs(k) * fastest) : INFINITY;
  int panels = static_cast<int>(std::min(1e6, std::ceil(std::abs(span) / (0.1 * period)))) + 1;
  // 5-point Gauss-Legendre on each panel: exact for polynomials of degree 9.
  static const std::array<double, 5> nodes = {0.0, -0.5384693101056831, 0.5384693101056831, -0.9061798459386640,
                                              0.9061798459386640};
  static const std::array<double, 5> weights = {0.5688888888888889, 0.4786286704993665, 0.4786286704993665,
                                                0.2369268850561891, 0.2369268850561891};
  double h = span / panels, sum = 0;
  for (int p = 0; p < panels; ++p) {
    double mid = s0 + (p + 0.5) * h;
    for (int i = 0; i < 5; ++i) {
      double s = mid + 0.5 * h * nodes[i];
      sum += weights[i] * std::sin(k * s * s);
    }
  }
  return sum * 0.5 * h / span;
}

namespace {

// The plane of object 0 and how its object-space x maps to the texture coordinate u.
struct FresnelPlane {
  const Material* material = nullptr;
  float minX = 0, maxX = 0, minZ = 0, maxZ = 0;
  float uAtMinX = 0, uAtMaxX = 1;
};

FresnelPlane fresnelPlaneOf(const Scene& scene) {
  const char* what = "Fresnel truth: object 0 must be an unlit flat (y = 0) plane with a Fresnel texture";
  if (scene.objects.empty() || !scene.lights.empty()) throw Error(scene.name, what);
  const Object& object = scene.objects[0];
  const Mesh& mesh = scene.meshes.at(object.mesh);
  FresnelPlane plane;
  plane.material = &scene.materials.at(object.material);
  if (plane.material->diffuse.kind != Texture::Kind::Fresnel || mesh.positions.empty() || mesh.uvs.empty())
    throw Error(scene.name, what);
  plane.minX = plane.maxX = mesh.positions[0].x;
  plane.minZ = plane.maxZ = mesh.positions[0].z;
  for (size_t i = 0; i < mesh.positions.size(); ++i) {
    Vec3 p = mesh.positions[i];
    if (std::abs(p.y) > 1e-6f) throw Error(scene.name, what);
    if (p.x <= plane.minX) { plane.minX = p.x; plane.uAtMinX = mesh.uvs[i].x; }
    if (p.x >= plane.maxX) { plane.maxX = p.x; plane.uAtMaxX = mesh.uvs[i].x; }
    plane.minZ = std::min(plane.minZ, p.z);
    plane.maxZ = std::max(plane.maxZ, p.z);
  }
  return plane;
}

// The object-space point where the ray through `raster` meets the plane, if it does.
std::optional<Vec3> planeHit(const FrameState& state, const Mat4& worldToObject, const FresnelPlane& plane, Vec2 raster) {
  Vec3 origin = worldToObject.point(state.camera.eye);
  Vec3 direction = worldToObject.vector(state.camera.rayDirection(raster));
  if (std::abs(direction.y) < 1e-12f) return std::nullopt;
  float t = -origin.y / direction.y;
  if (t <= 0) return std::nullopt;
  Vec3 p = origin + direction * t;
  if (p.x < plane.minX || p.x > plane.maxX || p.z < plane.minZ || p.z > plane.maxZ) return std::nullopt;
  return p;
}

}  // namespace

Image fresnelPlaneTruth(const Scene& scene, const FrameState& state, bool bandLimited) {
  FresnelPlane plane = fresnelPlaneOf(scene);
  if (state.objectToWorld.empty()) throw Error(scene.name, "Fresnel truth: frame state has no object transform");
  const Mat4 worldToObject = state.objectToWorld[0].inverse();
  const Texture& texture = plane.material->diffuse;
  const int w = state.camera.width, h = state.camera.height;
  const int columns = 8;  // sub-columns per pixel: exact inside the plane, approximate at its border
  auto uOf = [&](float x) {
    return plane.uAtMinX + (x - plane.minX) / (plane.maxX - plane.minX) * (plane.uAtMaxX - plane.uAtMinX);
  };
  Image truth(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      double pattern = 0;  // summed blend factor of covered sub-columns
      int covered = 0;
      for (int c = 0; c < columns; ++c) {
        auto left = planeHit(state, worldToObject, plane, {x + float(c) / columns, y + 0.5f});
        auto right = planeHit(state, worldToObject, plane, {x + float(c + 1) / columns, y + 0.5f});
        if (!left || !right) continue;
        ++covered;
        double s0 = uOf(left->x) - texture.center, s1 = uOf(right->x) - texture.center;
        double cyclesPerPixel = texture.frequency * std::abs(0.5 * (s0 + s1)) / M_PI * std::abs(s1 - s0) * columns;
        bool representable = !bandLimited || cyclesPerPixel <= 0.5;
        pattern += 0.5 + (representable ? 0.5 * fresnelBoxAverage(texture.frequency, s0, s1) : 0.0);
      }
      Vec3 surface = lerp(texture.colorB, texture.colorA, static_cast<float>(covered ? pattern / covered : 0));
      Vec3 shaded = plane.material->emission + surface * plane.material->ambient;
      float coverage = static_cast<float>(covered) / columns;
      truth.set(x, y, shaded * coverage + scene.background * (1 - coverage));
    }
  return truth;
}

// ---------------------------------------------------------------------------------------------
// Quality against cost

QualityCostPoint qualityCostPoint(const std::string& scene, const std::string& method, double parameter,
                                  double secondsPerFrame, const SequenceMetrics& metrics) {
  return {scene,          method, parameter, secondsPerFrame, metrics.psnr, metrics.meanSsim,
          metrics.flicker.meanAbsoluteChange, metrics.flicker.bandEnergy};
}

static std::string csvField(const std::string& text) {
  if (text.find_first_of(",\"\n") == std::string::npos) return text;
  std::string quoted = "\"";
  for (char c : text) quoted += c == '"' ? std::string("\"\"") : std::string(1, c);
  return quoted + "\"";
}

static std::string formatOptional(const std::optional<double>& value, const char* empty) {
  return value && std::isfinite(*value) ? fmt::format("{:.6g}", *value) : empty;
}

std::string qualityCostCsv(const std::vector<QualityCostPoint>& points) {
  std::string csv = "scene,method,parameter,seconds_per_frame,psnr,ssim,flicker_change,flicker_band_energy\n";
  for (const QualityCostPoint& p : points)
    csv += fmt::format("{},{},{},{:.6g},{},{:.6f},{},{}\n", csvField(p.scene), csvField(p.method), p.parameter,
                       p.secondsPerFrame, formatOptional(p.psnr, ""), p.ssim, formatOptional(p.flickerChange, ""),
                       formatOptional(p.flickerBandEnergy, ""));
  return csv;
}

std::string qualityCostMarkdown(const std::vector<QualityCostPoint>& points) {
  std::string md = "| scene | method | parameter | s/frame | PSNR (dB) | SSIM | flicker mean abs change | 3-8 Hz energy |\n"
                   "|---|---|---:|---:|---:|---:|---:|---:|\n";
  for (const QualityCostPoint& p : points)
    md += fmt::format("| {} | {} | {} | {:.4g} | {} | {:.4f} | {} | {} |\n", p.scene, p.method, p.parameter,
                      p.secondsPerFrame, std::isfinite(p.psnr) ? fmt::format("{:.2f}", p.psnr) : "inf", p.ssim,
                      formatOptional(p.flickerChange, "-"), formatOptional(p.flickerBandEnergy, "-"));
  return md;
}

void writeQualityCostCsv(const std::string& path, const std::vector<QualityCostPoint>& points) {
  std::string csv = qualityCostCsv(points);
  writeAtomically(path, [&](const std::string& tmp) {
    std::ofstream file(tmp, std::ios::binary);
    file << csv;
    if (!file.flush()) throw Error(path, "cannot write");
  });
}

std::optional<QualityCostPoint> equalQualitySupersampling(const std::vector<QualityCostPoint>& supersampling,
                                                          double targetPsnr) {
  std::optional<QualityCostPoint> best;
  for (const QualityCostPoint& p : supersampling)
    if (p.psnr >= targetPsnr && (!best || p.parameter < best->parameter)) best = p;
  return best;
}

double speedUp(const QualityCostPoint& supersamplingAtEqualQuality, double gbufferSecondsPerFrame,
               double filterSecondsPerFrame) {
  return supersamplingAtEqualQuality.secondsPerFrame / (gbufferSecondsPerFrame + filterSecondsPerFrame);
}

}  // namespace pixtrace
