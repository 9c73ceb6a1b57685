#include "pixtrace/gbuffer/gbuffer.h"

#include <algorithm>
#include <cstdio>

#include "pixtrace/core/error.h"
#include "pixtrace/core/files.h"

namespace pixtrace {

void NodeLayer::resize(size_t n, uint32_t slot) {
  for (auto* channel : {&r, &g, &b, &z, &u, &v}) channel->assign(n, 0.f);
  if (slot == 0) weight = {};  // weightAt: always 1
  else weight.assign(n, 0.f);
  objectId.assign(n, kNone);
  if (holdsMatrixIds(slot)) matrixId.assign(n, kNone);
  else matrixId.clear();
  faceId.assign(n, 0);
  shadowBits.assign(n, 0);
}

void AovLayer::resize(size_t n) {
  for (auto* channel : {&albedoR, &albedoG, &albedoB, &normalX, &normalY, &normalZ, &depth, &motionX, &motionY})
    channel->assign(n, 0.f);
}

void AovLayer::clear() {
  for (auto* channel : {&albedoR, &albedoG, &albedoB, &normalX, &normalY, &normalZ, &depth, &motionX, &motionY})
    channel->clear();
}

std::vector<uint32_t> producibleSlots(const Scene& scene) {
  bool reflects = false, refracts = false;
  for (const Material& m : scene.materials) {
    reflects = reflects || m.mirror > 0 || m.transmission > 0;  // transmission: total internal reflection
    refracts = refracts || m.transmission > 0;
  }
  std::vector<uint32_t> slots;
  uint32_t count = slotCount(std::max(scene.maxDepth, 1));
  std::vector<bool> reached(count, false);
  reached[0] = true;
  for (uint32_t s = 0; s < count; ++s) {
    if (!reached[s]) continue;
    slots.push_back(s);
    if (reflectionSlot(s) < count) reached[reflectionSlot(s)] = reflects;
    if (refractionSlot(s) < count) reached[refractionSlot(s)] = refracts;
  }
  return slots;
}

void GBufferFrame::allocate(int w, int h, uint32_t slots, const std::vector<uint32_t>& stored) {
  width = w;
  height = h;
  size_t n = pixelCount();
  for (auto* channel : {&sampleX, &sampleY}) channel->assign(n, 0.f);
  for (auto* channel : {&r, &g, &b}) channel->clear();  // derivePixelColour's
  nodes.resize(slots);
  std::vector<bool> keep(slots, false);
  for (uint32_t s : stored)
    if (s < slots) keep[s] = true;
  for (uint32_t s = 0; s < slots; ++s) {
    if (keep[s]) nodes[s].resize(n, s);
    else nodes[s] = NodeLayer{};
  }
  matrices.clear();
  aovs.clear();
}

void GBufferFrame::derivePixelColour() {
  std::vector<uint32_t> stored = storedSlots();
  if (stored.size() <= 1) {
    for (auto* channel : {&r, &g, &b}) channel->clear();  // the capacity stays for a recycled frame
    return;
  }
  for (auto* channel : {&r, &g, &b}) channel->resize(pixelCount());
  for (size_t i = 0; i < pixelCount(); ++i) {
    float sr = 0, sg = 0, sb = 0;
    for (uint32_t s : stored) {
      const NodeLayer& n = nodes[s];
      float w = n.weightAt(i);
      sr += n.r[i] * w;
      sg += n.g[i] * w;
      sb += n.b[i] * w;
    }
    r[i] = sr;
    g[i] = sg;
    b[i] = sb;
  }
}

std::vector<uint32_t> GBufferFrame::storedSlots() const {
  std::vector<uint32_t> stored;
  for (uint32_t s = 0; s < nodes.size(); ++s)
    if (hasSlot(s)) stored.push_back(s);
  return stored;
}

const std::vector<NamedValue<JitterMode>>& jitterModeNames() {
  static const std::vector<NamedValue<JitterMode>> names = {
      {"halton", JitterMode::Halton, "Halton (2,3) over frames, rotated per pixel"},
      {"tracked", JitterMode::Tracked,
       "Halton (2,3) over frames, fixed to the surface seen at the pixel centre: shifted by that surface's screen "
       "motion since the middle frame of its tracking epoch (32 frames), so the samples a moving surface leaves in "
       "one pixel of t0 stay stratified; in a planar mirror, fixed to the reflected surface's mirror image instead"},
      {"tracked-primary", JitterMode::TrackedPrimary,
       "as tracked, but fixed to the mirror itself in mirror pixels too (tracked before issue 11's mirror tracking)"},
      {"lattice16", JitterMode::Lattice16,
       "as tracked, over a 16-point rank-1 lattice (period 16): any 16 consecutive frames fill all 4x4 strata"},
      {"lattice64", JitterMode::Lattice64,
       "as tracked, over a 64-point rank-1 lattice: runs of 16-32 frames spread better than Halton's"},
      {"r2", JitterMode::R2, "as tracked, over the R2 (plastic number) Kronecker sequence"},
      {"sobol", JitterMode::Sobol, "as tracked, over Owen-scrambled Sobol (0,2) points"},
      {"random", JitterMode::Random, "uniform per frame and pixel"},
      {"none", JitterMode::None, "pixel centres (regular sampling)"}};
  return names;
}

std::string Manifest::frameFileName(int frame) { return sequenceFileName(frame, "exr"); }

int Manifest::indexOf(int frame) const {
  for (size_t i = 0; i < frames.size(); ++i)
    if (frames[i] == frame) return static_cast<int>(i);
  return -1;
}

bool Manifest::isOutputFrame(int frame) const {
  const int i = indexOf(frame);
  return i >= handles && i < static_cast<int>(frames.size()) - handles;
}

std::vector<int> Manifest::outputFrames() const {
  const auto h = static_cast<size_t>(std::max(handles, 0));
  if (2 * h >= frames.size()) return {};
  return {frames.begin() + static_cast<std::ptrdiff_t>(h), frames.end() - static_cast<std::ptrdiff_t>(h)};
}

}  // namespace pixtrace
