#include "pixtrace/filter/frame_window.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include <tbb/parallel_for.h>

#include "pixtrace/core/error.h"
#include "pixtrace/filter/ray_tree.h"

namespace pixtrace {

std::vector<Vec3> faceNormals(const Mesh& mesh, const std::vector<Vec3>& positions) {
  std::vector<Vec3> normals(mesh.triangles.size());
  for (size_t f = 0; f < mesh.triangles.size(); ++f) {
    const auto& t = mesh.triangles[f];
    normals[f] = normalize(cross(positions[t[1]] - positions[t[0]], positions[t[2]] - positions[t[0]]));
  }
  return normals;
}

std::vector<std::vector<Vec3>> restFaceNormals(const Scene& scene) {
  std::vector<std::vector<Vec3>> normals;
  for (const Mesh& mesh : scene.meshes) normals.push_back(faceNormals(mesh, mesh.positions));
  return normals;
}

FrameWindow::FrameWindow(GBufferSource& source, FrameNeeds needs)
    : source_(source), manifest_(source.manifest()), restFaceNormals_(restFaceNormals(manifest_.scene)), needs_(needs) {}

WindowRange windowAround(int t0, int windowFrames, int sequenceFirst, int sequenceLast, WindowEnds ends) {
  WindowRange r{t0 - windowFrames / 2, t0 - windowFrames / 2 + windowFrames - 1};
  if (ends == WindowEnds::Slide) {
    // Shift by what sticks out at one end; the shift cannot push it out at the other end
    // unless the sequence is shorter than T, which the clamp below then handles.
    if (r.first < sequenceFirst) r = {sequenceFirst, r.last + (sequenceFirst - r.first)};
    if (r.last > sequenceLast) r = {r.first - (r.last - sequenceLast), sequenceLast};
  }
  r.first = std::max(r.first, sequenceFirst);
  r.last = std::min(r.last, sequenceLast);
  return r;
}

WindowRange FrameWindow::rangeFor(int t0, int windowFrames, WindowEnds ends) const {
  return windowAround(t0, windowFrames, manifest_.frames.front(), manifest_.frames.back(), ends);
}

namespace {

void neighbourhoodMax(const std::vector<float>& depth, int width, int height, std::vector<float>& out) {
  out.resize(depth.size());
  tbb::parallel_for(0, height, [&](int y) {
    for (int x = 0; x < width; ++x) {
      float m = 0;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          int xx = std::clamp(x + dx, 0, width - 1), yy = std::clamp(y + dy, 0, height - 1);
          m = std::max(m, depth[static_cast<size_t>(yy) * width + xx]);
        }
      out[static_cast<size_t>(y) * width + x] = m;
    }
  });
}

void blockMax2x2(const std::vector<float>& depth, int width, int height, std::vector<float>& out) {
  out.resize(depth.size());
  if (width <= 0) return;
  tbb::parallel_for(0, height, [&](int y) {
    const float* row = depth.data() + static_cast<size_t>(y) * width;
    const float* below = depth.data() + static_cast<size_t>(std::min(y + 1, height - 1)) * width;
    float* maxima = out.data() + static_cast<size_t>(y) * width;
    // The last column's right neighbour is itself: the loop stops short of it, so it vectorises.
    for (int x = 0; x + 1 < width; ++x)
      maxima[x] = std::max(std::max(row[x], row[x + 1]), std::max(below[x], below[x + 1]));
    const int last = width - 1;
    maxima[last] = std::max(std::max(row[last], row[last]), std::max(below[last], below[last]));
  });
}

void primaryDepth(const GBufferFrame& g, std::vector<float>& depth) {
  const float inf = std::numeric_limits<float>::infinity();
  depth.resize(g.pixelCount());
  const uint32_t* objects = g.nodes[0].objectId.data();
  const float* z = g.nodes[0].z.data();
  tbb::parallel_for(0, g.height, [&](int y) {
    for (size_t i = static_cast<size_t>(y) * g.width, end = i + g.width; i < end; ++i)
      depth[i] = objects[i] == kNone ? inf : z[i];
  });
}

// View depth of each mirrored hit's virtual point M X p, the depth the tracer compares.
void mirroredDepth(const GBufferFrame& g, const FrameState& state, const FramePositions& positions,
                   std::vector<float>& depth) {
  const float inf = std::numeric_limits<float>::infinity();
  depth.assign(g.pixelCount(), inf);
  if (!g.hasSlot(kMirrorSlot)) return;
  const NodeLayer& node = g.nodes[kMirrorSlot];
  Mat4 raster = state.camera.worldToRaster();
  for (size_t i = 0; i < depth.size(); ++i) {
    if (!isBeamTraced(g, i) || node.objectId[i] == kNone) continue;
    Mat4 toRaster = raster * g.matrices[node.matrixId[i]].matrix * state.objectToWorld[node.objectId[i]];
    Vec3 point = positions.point(node.objectId[i], node.faceId[i], node.u[i], node.v[i]);
    depth[i] = (toRaster * Vec4(point, 1.f)).w;
  }
}

void shadowUniformity(const GBufferFrame& g, uint32_t slot, std::vector<uint64_t>& uniform) {
  uniform.resize(g.pixelCount());
  if (!g.hasSlot(slot)) {
    std::fill(uniform.begin(), uniform.end(), kMixedShadows);
    return;
  }
  const uint32_t* objects = g.nodes[slot].objectId.data();
  const uint32_t* bits = g.nodes[slot].shadowBits.data();
  const int width = g.width, height = g.height;
  // Pixel c of object o agrees with neighbour n if n shows another object or o with c's bits.
  auto agrees = [&](size_t c, size_t n) { return objects[n] != objects[c] || bits[n] == bits[c]; };
  tbb::parallel_for(0, height, [&](int y) {
    const bool inner = y > 0 && y + 1 < height;
    const size_t above = static_cast<size_t>(std::max(y - 1, 0)) * width, row = static_cast<size_t>(y) * width,
                 below = static_cast<size_t>(std::min(y + 1, height - 1)) * width;
    for (int x = 0; x < width; ++x) {
      const size_t c = row + x;
      bool same;
      if (inner && x > 0 && x + 1 < width) {  // every neighbour inside the image: no bounds to test
        same = agrees(c, above + x - 1) && agrees(c, above + x) && agrees(c, above + x + 1) && agrees(c, c - 1) &&
               agrees(c, c + 1) && agrees(c, below + x - 1) && agrees(c, below + x) && agrees(c, below + x + 1);
      } else {
        same = true;
        for (int dy = -1; dy <= 1 && same; ++dy)
          for (int dx = -1; dx <= 1 && same; ++dx) {
            const int xx = x + dx, yy = y + dy;
            if (xx < 0 || yy < 0 || xx >= width || yy >= height) continue;
            same = agrees(c, static_cast<size_t>(yy) * width + xx);
          }
      }
      uniform[c] = same && objects[c] != kNone ? shadowKey(objects[c], bits[c]) : kMixedShadows;
    }
  });
}

}  // namespace

std::unique_ptr<LoadedFrame> FrameWindow::load(int frame) {
  int index = manifest_.indexOf(frame);
  if (index < 0) throw Error(source_.name(), "frame " + std::to_string(frame) + " is not listed in the manifest");
  std::unique_ptr<LoadedFrame> loaded;
  if (!pool_.empty()) {
    loaded = std::move(pool_.back());
    pool_.pop_back();
  } else {
    loaded = std::make_unique<LoadedFrame>();
  }
  try {
    readInto(*loaded, frame, index);
  } catch (...) {
    // A pooled frame may still be target_, which the next acquire reads: it goes back, not away.
    pool_.push_back(std::move(loaded));
    throw;
  }
  return loaded;
}

void FrameWindow::readInto(LoadedFrame& loaded, int frame, int index) {
  loaded.frame = frame;
  // A recycled frame holds the storage of the channels its PrimaryHits took (derivePrimary):
  // handed back, so that the source reuses it for the frame it produces next.
  GBufferFrame& recycled = loaded.gbuffer;
  if (!recycled.nodes.empty() && recycled.sampleX.empty()) {
    recycled.sampleX = std::exchange(loaded.primary.x, {});
    recycled.sampleY = std::exchange(loaded.primary.y, {});
  }
  if (!recycled.nodes.empty() && recycled.nodes[0].u.empty()) {
    recycled.nodes[0].u = std::exchange(loaded.primary.z, {});
    recycled.nodes[0].v = std::exchange(loaded.primary.area, {});
  }
  source_.read(frame, loaded.gbuffer);
  loaded.state = &manifest_.states[index];
  const GBufferFrame& g = loaded.gbuffer;
  const Scene& scene = manifest_.scene;
  loaded.positions = FramePositions(scene, loaded.state->time);
  loaded.deformedFaceNormals.resize(scene.objects.size());
  for (uint32_t o = 0; o < scene.objects.size(); ++o)
    if (scene.objects[o].deformer.active())
      loaded.deformedFaceNormals[o] = faceNormals(scene.meshes[scene.objects[o].mesh], loaded.positions.of(o));
  // The pencil maps only where the frames hold reflections.
  loaded.pencil = PencilMap();
  if (g.hasSlot(kMirrorSlot)) loaded.pencil = PencilMap(g, *loaded.state, loaded.positions, needs_.internalReflections);
  derivePrimary(loaded);
}

namespace {

// Whether frame g stores any slot beyond slot 0 (primaryStorageFor's question).
bool storesSecondarySlots(const GBufferFrame& g) {
  for (uint32_t slot = 1; slot < g.nodes.size(); ++slot)
    if (g.hasSlot(slot)) return true;
  return false;
}

}  // namespace

void FrameWindow::derivePrimary(LoadedFrame& frame) const {
  const Scene& scene = manifest_.scene;
  std::vector<const std::vector<Vec3>*> normals(scene.objects.size());
  for (uint32_t o = 0; o < scene.objects.size(); ++o)
    normals[o] = scene.objects[o].deformer.active() ? &frame.deformedFaceNormals[o] : &restFaceNormals_[scene.objects[o].mesh];
  GBufferFrame& g = frame.gbuffer;
  PrimaryHits& hits = frame.primary;
  // The channels no tracing reads again become the hits' storage, derived in place: 8 bytes
  // per pixel of every resident frame for the offsets, 8 more for u, v (issue 8).
  const PrimaryStorage storage = primaryStorageFor(storesSecondarySlots(g), scene);
  if (storage.offsets) {
    hits.x = std::exchange(g.sampleX, {});
    hits.y = std::exchange(g.sampleY, {});
  }
  if (storage.uv) {
    hits.z = std::exchange(g.nodes[0].u, {});
    hits.area = std::exchange(g.nodes[0].v, {});
  }
  derivePrimaryHits(scene, g, *frame.state, frame.positions, normals, hits, storage);
}

void FrameWindow::deriveTargetMaps(LoadedFrame& frame) {
  if (target_ && target_ != &frame) {  // the last target's storage serves this one
    for (int slot = 0; slot < 2; ++slot) {
      frame.depthMax3x3[slot] = std::move(target_->depthMax3x3[slot]);
      frame.depthMax2x2[slot] = std::move(target_->depthMax2x2[slot]);
      frame.uniformShadows[slot] = std::move(target_->uniformShadows[slot]);
      target_->depthMax3x3[slot].clear();
      target_->depthMax2x2[slot].clear();
      target_->uniformShadows[slot].clear();
    }
  }
  target_ = &frame;
  targetFrame_ = frame.frame;
  const GBufferFrame& g = frame.gbuffer;
  for (auto& maxima : frame.depthMax3x3) maxima.clear();
  for (auto& maxima : frame.depthMax2x2) maxima.clear();
  frame.uniformShadows[1].clear();
  // The depths that hide a traced node at t0: the 2x2 maxima, and the 3x3 ones for that test.
  auto hidingMaxima = [&](int slot) {
    if (needs_.depthMax3x3) neighbourhoodMax(depthScratch_, g.width, g.height, frame.depthMax3x3[slot]);
    blockMax2x2(depthScratch_, g.width, g.height, frame.depthMax2x2[slot]);
  };
  primaryDepth(g, depthScratch_);
  hidingMaxima(0);
  shadowUniformity(g, 0, frame.uniformShadows[0]);
  if (g.hasSlot(kMirrorSlot)) {  // the mirrored slot's maps only where the frames hold reflections
    mirroredDepth(g, *frame.state, frame.positions, depthScratch_);
    hidingMaxima(kMirrorSlot);
    shadowUniformity(g, kMirrorSlot, frame.uniformShadows[1]);
  }
}

std::vector<const LoadedFrame*> FrameWindow::acquire(WindowRange range, int target) {
  for (auto it = resident_.begin(); it != resident_.end();) {
    if (it->first >= range.first && it->first <= range.last) {
      ++it;
      continue;
    }
    pool_.push_back(std::move(it->second));
    it = resident_.erase(it);
  }
  std::vector<const LoadedFrame*> frames;
  for (int f = range.first; f <= range.last; ++f) {
    if (manifest_.indexOf(f) < 0) continue;  // a gap in the numbering is not a frame
    auto it = resident_.find(f);
    if (it == resident_.end()) {
      it = resident_.emplace(f, load(f)).first;
      ++reads_;
      peak_ = std::max(peak_, static_cast<int>(resident_.size()));
    }
    frames.push_back(it->second.get());
  }
  auto t0 = resident_.find(target);
  if (t0 == resident_.end() || target < range.first || target > range.last)
    throw Error(source_.name(), "frame " + std::to_string(target) + " is not in the window it should be the target of");
  // Derived again when the frame is new or its storage was reloaded with another frame.
  if (target_ != t0->second.get() || targetFrame_ != target) deriveTargetMaps(*t0->second);
  return frames;
}

}  // namespace pixtrace
