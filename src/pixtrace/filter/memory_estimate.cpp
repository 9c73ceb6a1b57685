#include "pixtrace/filter/memory_estimate.h"

#include <algorithm>

#include <fmt/format.h>

#include "pixtrace/core/error.h"
#include "pixtrace/filter/flows.h"
#include "pixtrace/filter/primary_hits.h"
#include "pixtrace/filter/ray_tree.h"
#include "pixtrace/filter/sample_lists.h"
#include "pixtrace/filter/trace.h"
#include "pixtrace/gbuffer/channels.h"

namespace pixtrace {

namespace {

// Per pixel, as GBufferFrame and LoadedFrame hold them (see gbuffer.h, frame_window.h, pencil.h).
constexpr size_t kTopLevelBytes = 2 * sizeof(float);   // sample offsets
constexpr size_t kUvBytes = 2 * sizeof(float);         // slot 0's u, v
constexpr size_t kPixelColourBytes = 3 * sizeof(float);  // derived RGB, held where several slots are stored
constexpr size_t kDerivedBytes = sizeof(float) + sizeof(uint64_t);  // depthMax2x2, uniformShadows of slot 0
constexpr size_t kPrimaryHitBytes = 4 * sizeof(float);    // PrimaryHits: slot 0's point and area at t, every frame
constexpr size_t kMirroredBytes = sizeof(float) + sizeof(uint64_t);  // depthMax2x2 and uniformShadows of slot 1
constexpr size_t kNeighbourhoodBytes = sizeof(float);     // depthMax3x3 per slot (HiddenTest::Neighbourhood9)
constexpr size_t kPencilBytes = 2 * sizeof(float) + sizeof(Vec3) + 2 * sizeof(uint32_t);  // one path's map
constexpr size_t kImageBytes = 4 * sizeof(float);

// A landed sample as the filter's lists hold it (sample_lists.h: their blocks' unused tails
// are a few MB at most): packed for the box kernel where its keys fit (as gatherFrames
// decides), whole otherwise.
size_t tracedSampleBytes(FilterKernel kernel, const Manifest& m) {
  const bool packed = kernel == FilterKernel::Box && BoxSampleLayout::of(m.width, m.height, m.scene.objects.size());
  return packed ? sizeof(PackedBoxSample) : sizeof(TracedSample);
}

// A node of slot `slot` in memory holds exactly the channels a file stores for it (the
// channel table: slot 0 no weight, only reflections matrix ids), four bytes each.
size_t nodeBytes(uint32_t slot) {
  size_t bytes = 0;
  for (const auto& c : gbuffer_channels::nodeFloatChannels()) bytes += gbuffer_channels::storedFor(c.storedIn, slot) ? sizeof(float) : 0;
  for (const auto& c : gbuffer_channels::nodeUintChannels()) bytes += gbuffer_channels::storedFor(c.storedIn, slot) ? sizeof(uint32_t) : 0;
  return bytes;
}

size_t meshBytesPerFrame(const Scene& scene) {
  size_t bytes = 0;  // deforming objects: positions and face normals at every resident frame
  for (const Object& o : scene.objects)
    if (o.deformer.active())
      bytes += scene.meshes[o.mesh].positions.size() * sizeof(Vec3) + scene.meshes[o.mesh].triangles.size() * sizeof(Vec3);
  return bytes;
}

size_t shadowMapBytes(const Manifest& m, const FilterSettings& s) {
  if (s.reshade == ReshadeMode::Never || resolveShadowMode(s.shadows, m.shadowMapSize > 0) == ShadowMode::Rays) return 0;
  size_t views = 0;
  for (const Light& light : m.scene.lights) views += light.kind == Light::Kind::Point ? 6 : 1;
  size_t texels = static_cast<size_t>(std::max(s.shadowMapSize, 0)) * std::max(s.shadowMapSize, 0);
  return views * texels * sizeof(float);
}

// Embree's BVH over the scene's triangles plus the refitted vertex copies, an upper bound
// (Embree documents about 64-100 bytes per triangle for its default BVH).
constexpr size_t kRaySceneBytesPerTriangle = 128;

size_t raySceneBytes(const Manifest& m, const FilterSettings& s) {
  bool shadowRays = s.reshade != ReshadeMode::Never && resolveShadowMode(s.shadows, m.shadowMapSize > 0) == ShadowMode::Rays;
  // t0's ray scene, for edge rays, shadow rays and top-up alike.
  size_t scenes = s.edgeRays > 0 || shadowRays || s.topUp > 0 ? 1 : 0;
  size_t triangles = 0;
  for (const Object& o : m.scene.objects) triangles += m.scene.meshes[o.mesh].triangles.size();
  return scenes * triangles * kRaySceneBytesPerTriangle;
}

}  // namespace

std::string MemoryEstimate::describe() const {
  auto mb = [](size_t bytes) { return bytes / 1e6; };
  return fmt::format("about {:.0f} MB ({} G-buffer frames x {:.1f} MB + flow buffers {:.0f} MB + shadow maps {:.0f} MB "
                     "+ work {:.0f} MB + ray scene {:.0f} MB)",
                     mb(total()), frames, mb(frameBytes), mb(flowBytes), mb(shadowMapBytes), mb(workBytes),
                     mb(raySceneBytes));
}

MemoryEstimate estimateFilterMemory(const Manifest& m, const FilterSettings& s, int framesAhead) {
  const size_t pixels = static_cast<size_t>(m.width) * static_cast<size_t>(m.height);
  const size_t tracedPaths = tracedPathCount(s, m.slots);
  MemoryEstimate e;
  // A loaded frame's PrimaryHits take the storage of the channels no tracing reads again
  // (primaryStorageFor); frames not yet loaded (framesAhead) still hold those.
  const bool secondarySlots = m.storedSlots.size() > 1;
  const PrimaryStorage given = primaryStorageFor(secondarySlots, m.scene);
  const size_t givenToHits = (given.offsets ? kTopLevelBytes : 0) + (given.uv ? kUvBytes : 0);
  size_t perPixel = kTopLevelBytes + (secondarySlots ? kPixelColourBytes : 0) + kPrimaryHitBytes - givenToHits;
  for (uint32_t slot : m.storedSlots) perPixel += nodeBytes(slot);
  size_t targetPerPixel = kDerivedBytes;  // the hiding maps, held for t0 alone (frame_window.h)
  if (s.hiddenTest == HiddenTest::Neighbourhood9) targetPerPixel += kNeighbourhoodBytes * (secondarySlots ? 2 : 1);
  if (secondarySlots) {
    perPixel += 2 * sizeof(float) + kPencilBytes;  // sample positions + one path
    targetPerPixel += kMirroredBytes;
  }
  e.frameBytes = pixels * perPixel + meshBytesPerFrame(m.scene);
  int window = s.window > 0 ? s.window : autoWindow(m.fps);
  e.frames = std::min(window, static_cast<int>(m.frames.size())) + std::max(framesAhead, 0);
  size_t fineBytes = s.strata == SubpixelStrata::Fine ? kMaxFlows * kFineStrata * 4 * sizeof(float) : 0;
  // Cells with a second surface take a block of the overflow pool: edges and what shows
  // through them, measured at 2-20% of the pixels; a quarter keeps the estimate an upper bound.
  size_t overflowBytes = sizeof(FlowOverflow) / 4;
  e.flowBytes = pixels * (sizeof(FlowCell) + overflowBytes + fineBytes) * tracedPaths;
  e.shadowMapBytes = shadowMapBytes(m, s);
  e.raySceneBytes = raySceneBytes(m, s);
  // The samples filed outside the region of the gather they were traced in (flows.h,
  // gatherRegionRows): those that move across a region's edge, 9-17% of a 16-frame window on
  // checker at 720p, counted as a quarter of the window; and for a kernel wider than a pixel,
  // the share of a region's rows whose footprint reaches past its edges. Per list (window
  // frame, region, band) its header, and per region and frame two lists' spare block tails.
  const size_t filedFrames = (static_cast<size_t>(window) + 3) / 4;
  const int reach = kernelRows(s.kernel, 0.5f).second - kernelRows(s.kernel, 0.5f).first;  // rows beyond the sample's
  const size_t regionRows = static_cast<size_t>(gatherRegionRows(m.height));
  const size_t edgeFrames = (static_cast<size_t>(window) * reach + regionRows - 1) / regionRows;
  const size_t regions = (static_cast<size_t>(m.height) + regionRows - 1) / regionRows;
  const size_t bands = (static_cast<size_t>(m.height) + kFlowBandRows - 1) / kFlowBandRows;
  const size_t lists = static_cast<size_t>(window) * regions * bands;
  // Also t0's hiding maps, fallback RGBA per slot, output colour and coverage.
  e.workBytes = pixels * (tracedSampleBytes(s.kernel, m) * (filedFrames + edgeFrames) + targetPerPixel +
                          tracedPaths * kImageBytes + 2 * kImageBytes + std::max(framesAhead, 0) * givenToHits) +
                lists * std::max(sizeof(BoxSampleList), sizeof(SampleList)) + static_cast<size_t>(window) * regions * kSampleBlockBytes;
  return e;
}

void enforceMemoryLimit(const MemoryEstimate& estimate, size_t limitBytes, const std::string& name) {
  if (limitBytes == 0 || estimate.total() <= limitBytes) return;
  std::string limit = limitBytes < 1000000 ? fmt::format("{:.0f} KB", limitBytes / 1e3) : fmt::format("{:.0f} MB", limitBytes / 1e6);
  throw Error(name, fmt::format("the filter needs {}, more than the memory limit of {}: lower --window or "
                                "the image size, or raise --max-memory",
                                estimate.describe(), limit));
}

}  // namespace pixtrace
