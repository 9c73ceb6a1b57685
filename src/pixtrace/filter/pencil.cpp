#include "pixtrace/filter/pencil.h"

#include <cmath>

namespace pixtrace {

namespace {
constexpr int kMaxIterations = 6;          // Eq. 11 repeated; coherence makes 1-3 typical
constexpr float kSettledPixels = 0.5f;     // the paper's threshold th
constexpr float kResidualPixels = 0.75f;   // settled on the same surface point, in pixel footprints
}  // namespace

PencilMap::PencilMap(const GBufferFrame& frame, const FrameState& state, const FramePositions& positions)
    : width_(frame.width), height_(frame.height) {
  size_t n = frame.pixelCount();
  reached_.assign(n, Vec3{0, 0, 0});
  sampleX_.resize(n);
  sampleY_.resize(n);
  glassObject_.assign(n, kNone);
  leafObject_.assign(n, kNone);
  for (size_t i = 0; i < n; ++i) {
    sampleX_[i] = static_cast<float>(i % width_) + frame.sampleX[i];
    sampleY_[i] = static_cast<float>(i / width_) + frame.sampleY[i];
    uint32_t leaf = refractionLeaf(frame, i);
    if (leaf == kNone) continue;
    const NodeLayer& node = frame.nodes[leaf];
    uint32_t object = node.objectId[i];
    glassObject_[i] = frame.nodes[0].objectId[i];
    leafObject_[i] = object;
    reached_[i] = state.objectToWorld[object].point(positions.point(object, node.faceId[i], node.u[i], node.v[i]));
  }
}

bool PencilMap::matches(int px, int py, uint32_t glass, uint32_t object) const {
  if (px < 0 || py < 0 || px >= width_ || py >= height_) return false;
  size_t i = static_cast<size_t>(py) * width_ + px;
  return glassObject_[i] == glass && leafObject_[i] == object;
}

bool PencilMap::localMap(int px, int py, uint32_t glass, uint32_t object, Vec3 jacobian[2]) const {
  // Least squares over the 4-neighbours on the same optical path: dH = J ds, J is 3x2.
  size_t c = static_cast<size_t>(py) * width_ + px;
  double sxx = 0, sxy = 0, syy = 0;
  Vec3 hx{0, 0, 0}, hy{0, 0, 0};
  const int offsets[4][2] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1}};
  int used = 0;
  for (const auto& o : offsets) {
    if (!matches(px + o[0], py + o[1], glass, object)) continue;
    size_t q = static_cast<size_t>(py + o[1]) * width_ + px + o[0];
    float dx = sampleX_[q] - sampleX_[c], dy = sampleY_[q] - sampleY_[c];
    Vec3 dh = reached_[q] - reached_[c];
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

bool PencilMap::project(Vec3 target, uint32_t glass, uint32_t object, float startX, float startY, float& x,
                        float& y) const {
  x = startX;
  y = startY;
  for (int iteration = 0; iteration < kMaxIterations; ++iteration) {
    int px = static_cast<int>(std::floor(x)), py = static_cast<int>(std::floor(y));
    if (!matches(px, py, glass, object)) return false;
    Vec3 j[2];
    if (!localMap(px, py, glass, object, j)) return false;
    size_t c = static_cast<size_t>(py) * width_ + px;
    Vec3 r = target - reached_[c];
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
      return length(miss) <= kResidualPixels * footprint;
    }
  }
  return false;
}

}  // namespace pixtrace
