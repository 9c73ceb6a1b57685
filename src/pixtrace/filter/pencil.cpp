#include "pixtrace/filter/pencil.h"

#include <cmath>

namespace pixtrace {

namespace {
constexpr int kMaxIterations = 6;          // Eq. 11 repeated; coherence makes 1-3 typical
constexpr float kSettledPixels = 0.5f;     // the paper's threshold th
constexpr float kResidualPixels = 0.75f;   // settled on the same surface point, in pixel footprints
constexpr PencilPath kPaths[kPencilPaths] = {PencilPath::Reflection, PencilPath::Refraction, PencilPath::Internal};
}  // namespace

PencilMap::PencilMap(const GBufferFrame& frame, const FrameState& state, const FramePositions& positions,
                     bool internal)
    : width_(frame.width), height_(frame.height) {
  const size_t n = frame.pixelCount();
  for (PencilPath path : kPaths) {
    if (path == PencilPath::Internal && !internal) continue;
    bool used = false;
    for (size_t i = 0; i < n && !used; ++i) used = pencilLeaf(frame, i, path) != kNone;
    if (!used) continue;  // most frames take one path or none: keep the other's memory
    PathMap& p = paths_[index(path)];
    p.reached.assign(n, Vec3{0, 0, 0});
    p.surfaceObject.assign(n, kNone);
    p.leafObject.assign(n, kNone);
    for (size_t i = 0; i < n; ++i) {
      uint32_t leaf = pencilLeaf(frame, i, path);
      if (leaf == kNone) continue;
      const NodeLayer& node = frame.nodes[leaf];
      uint32_t object = node.objectId[i];
      p.surfaceObject[i] = frame.nodes[0].objectId[i];
      p.leafObject[i] = object;
      p.reached[i] = state.objectToWorld[object].point(positions.point(object, node.faceId[i], node.u[i], node.v[i]));
    }
    if (sampleX_.empty()) {
      sampleX_.resize(n);
      sampleY_.resize(n);
      for (size_t i = 0; i < n; ++i) {
        sampleX_[i] = static_cast<float>(i % width_) + frame.sampleX[i];
        sampleY_[i] = static_cast<float>(i / width_) + frame.sampleY[i];
      }
    }
  }
}

bool PencilMap::matches(const PathMap& p, int px, int py, uint32_t surface, uint32_t object) const {
  if (px < 0 || py < 0 || px >= width_ || py >= height_) return false;
  size_t i = static_cast<size_t>(py) * width_ + px;
  return p.surfaceObject[i] == surface && p.leafObject[i] == object;
}

bool PencilMap::localMap(const PathMap& p, int px, int py, uint32_t surface, uint32_t object, Vec3 jacobian[2]) const {
  // Least squares over the 4-neighbours on the same optical path: dH = J ds, J is 3x2.
  size_t c = static_cast<size_t>(py) * width_ + px;
  double sxx = 0, sxy = 0, syy = 0;
  Vec3 hx{0, 0, 0}, hy{0, 0, 0};
  const int offsets[4][2] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1}};
  int used = 0;
  for (const auto& o : offsets) {
    if (!matches(p, px + o[0], py + o[1], surface, object)) continue;
    size_t q = static_cast<size_t>(py + o[1]) * width_ + px + o[0];
    float dx = sampleX_[q] - sampleX_[c], dy = sampleY_[q] - sampleY_[c];
    Vec3 dh = p.reached[q] - p.reached[c];
    sxx += dx * dx; sxy += dx * dy; syy += dy * dy;
    hx += dh * dx;
    hy += dh * dy;
    ++used;
  }
  double det = sxx * syy - sxy * sxy;
  if (used < 2 || std::abs(det) < 1e-6) return false;
  // J = [hx hy] * inverse([[sxx, sxy], [sxy, syy]])
  float a = static_cast<float>(syy / det), b = static_cast<float>(-sxy / det), d = static_cast<float>(sxx / det);
  jacobian[0] = hx * a + hy * b;
  jacobian[1] = hx * b + hy * d;
  return true;
}

float PencilMap::pixelArea(PencilPath path, size_t i) const {
  const PathMap& p = paths_[index(path)];
  if (p.leafObject.empty() || p.leafObject[i] == kNone) return 0;
  Vec3 j[2];
  int px = static_cast<int>(i % width_), py = static_cast<int>(i / width_);
  if (!localMap(p, px, py, p.surfaceObject[i], p.leafObject[i], j)) return 0;
  return length(cross(j[0], j[1]));
}

bool PencilMap::project(PencilPath path, Vec3 target, uint32_t surface, uint32_t object, float startX, float startY,
                        PencilHit& hit) const {
  const PathMap& p = paths_[index(path)];
  if (p.leafObject.empty()) return false;
  float x = startX, y = startY;
  for (int iteration = 0; iteration < kMaxIterations; ++iteration) {
    int px = static_cast<int>(std::floor(x)), py = static_cast<int>(std::floor(y));
    if (!matches(p, px, py, surface, object)) return false;
    Vec3 j[2];
    if (!localMap(p, px, py, surface, object, j)) return false;
    size_t c = static_cast<size_t>(py) * width_ + px;
    Vec3 r = target - p.reached[c];
    // Solve the 2x2 normal equations (J^T J) ds = J^T r.
    float a = dot(j[0], j[0]), b = dot(j[0], j[1]), d = dot(j[1], j[1]);
    float det = a * d - b * b;
    if (!(std::abs(det) > 1e-20f)) return false;
    float ra = dot(j[0], r), rb = dot(j[1], r);
    float dx = (d * ra - b * rb) / det, dy = (a * rb - b * ra) / det;
    float nx = sampleX_[c] + dx, ny = sampleY_[c] + dy;
    bool settled = std::abs(nx - x) < kSettledPixels && std::abs(ny - y) < kSettledPixels;
    x = nx;
    y = ny;
    if (!(x >= 0 && y >= 0 && x < width_ && y < height_)) return false;
    if (settled) {
      // The linear map must explain the target: otherwise the ray there reaches another point.
      Vec3 miss = r - j[0] * dx - j[1] * dy;
      float footprint = std::sqrt(std::max(a, d));
      if (length(miss) > kResidualPixels * footprint) return false;
      hit.x = x;
      hit.y = y;
      hit.pixelArea = length(cross(j[0], j[1]));  // |det| of the map, Gram form for a 3x2 J
      return true;
    }
  }
  return false;
}

}  // namespace pixtrace
