#include "pixtrace/filter/filter.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <optional>

#include <fmt/format.h>
#include <tbb/parallel_for.h>

#include "pixtrace/core/error.h"
#include "pixtrace/filter/flows.h"
#include "pixtrace/filter/pencil.h"
#include "pixtrace/filter/frame_window.h"
#include "pixtrace/filter/relight.h"
#include "pixtrace/filter/sample_lists.h"
#include "pixtrace/filter/ray_tree.h"
#include "pixtrace/filter/trace.h"
#include "pixtrace/render/embree_scene.h"
#include "pixtrace/render/renderer.h"
#include "pixtrace/shade/shadow_buffers.h"
#include "pixtrace/shade/shading.h"

namespace pixtrace {

namespace {

// An optical path showing through more than this share of a pixel decides its top-up too.
constexpr float kTopUpPathShare = 0.25f;
// The surface class (flows.h) through whose share of the pixel each traced path shows:
// reflections off mirrors and glass (1), what is seen into glass (2).
constexpr int kPathSurfaceClass[kTracedPaths] = {0, 1, 2, 2};

// The samples of a gather that land outside the region of rows they were traced in
// (flows.h, gatherRegionRows), per gathered frame, source region and output band of
// kFlowBandRows rows that their kernel reaches. After every region has splatted its own
// samples, one task per band adds these in frame order, source region by region, each in
// source order: the sums do not depend on the thread count.
struct ForeignSamples {
  int regions = 0, bands = 0;
  std::vector<SampleList> lists;        ///< (frame * regions + region) * bands + band; blocks from one pool.
  std::vector<BoxSampleList> boxLists;  ///< Likewise, the box kernel's packed samples.

  /// Empties the lists for a gather of `frames` frames; only the box kernel's (`box`) or only
  /// the others are kept (a window at 720p has some 70 000 lists of each kind).
  void reset(size_t frames, int regionCount, int bandCount, bool box) {
    regions = regionCount;
    bands = bandCount;
    const size_t n = frames * regions * bands;
    if (box) {
      std::vector<SampleList>().swap(lists);
      if (boxLists.size() < n) boxLists.resize(n);
      for (size_t k = 0; k < n; ++k) boxLists[k].clear();
    } else {
      std::vector<BoxSampleList>().swap(boxLists);
      if (lists.size() < n) lists.resize(n);
      for (size_t k = 0; k < n; ++k) lists[k].clear();
    }
  }
  size_t index(size_t frame, int region, int band) const { return (frame * regions + region) * bands + band; }
  SampleList& of(size_t frame, int region, int band) { return lists[index(frame, region, band)]; }
  BoxSampleList& boxesOf(size_t frame, int region, int band) { return boxLists[index(frame, region, band)]; }
};

}  // namespace

struct PixelTracingFilter::Impl {
  std::shared_ptr<GBufferSource> source;
  FilterSettings pending, settings;
  bool committed = false;
  std::unique_ptr<FrameWindow> window;
  TraceGeometry geometry;
  /// Per traced path (kTracedPathSlot): the primary, reflections (beam- or pencil-traced),
  /// refractions and internal reflections (pencil-traced).
  std::array<FlowBuffer, kTracedPaths> flows;
  /// The gather's samples that land outside the region they were traced in, in blocks of samplePool.
  ForeignSamples foreign;
  SampleBlockPool samplePool;  ///< Recycled at each gather: holds one gather's foreign samples at most.
  std::array<Image, kTracedPaths> fallback;  ///< t0's own sample per traced path, where no sample landed.
  /// t0's scene for shadow rays, edge rays and top-up's shading: one ray scene for all three.
  std::unique_ptr<Renderer> renderer;
  /// The renderer's ray scene positioned at t0 (`positionsT0`: t0's vertices, when known).
  const RayScene& raySceneAt(const FrameState& t0, const FramePositions* positionsT0 = nullptr);
  /// --edge-rays, per traced path: what t0's rays saw in the pixels where the path's flows hold
  /// several objects: directly (the primary), through planar mirrors (the reflected image, at
  /// its own silhouettes); none for the pencil-traced paths.
  std::array<EdgeVisibility, kTracedPaths> edges;
  /// Blends full samples shaded at t0 into the pixels where fewer than settings.topUp x T landed.
  void topUp(const FrameState& t0, int framesGathered, FilteredFrame& result);
  /// Casts `path`'s edge rays at t0 (`target`) through the pixels where its flows hold several objects.
  void castEdgeRays(uint32_t path, const LoadedFrame& target, FilterStats& stats);
  std::vector<ShadowMap> spareShadowMaps;  ///< The last output frame's maps, whose storage the next reuses.

  const Manifest& manifest() const { return source->manifest(); }
  void resolveSettings();
  void prepareGeometryAt(const FrameState& t0, FramePositions& positionsT0);
  std::unique_ptr<Relighter> makeRelighter(const FrameState& t0, const FramePositions& positionsT0,
                                           std::unique_ptr<ShadowMapSet>& maps);
  /// Traces `path`'s nodes of every frame of the window to t0 and splats them.
  void gatherFrames(const std::vector<const LoadedFrame*>& frames, const LoadedFrame& target,
                    const Relighter* relighter, uint32_t path, FilterStats& stats);
  /// Paths traced separately (the first of kTracedPathSlot): the primary, and the optical
  /// paths the settings turn on and the sequence's ray tree holds.
  uint32_t tracedPaths() const { return tracedPathCount(settings, manifest().slots); }
  void fillFallback(const GBufferFrame& g);
  /// Fills frameWeights with the temporal weight of each of `frames` in `range`.
  void weighFrames(const std::vector<const LoadedFrame*>& frames, WindowRange range);
  std::vector<float> frameWeights;  ///< Per gathered frame of the current output frame.
  int regionRows = 0;               ///< setGatherRegionRows' value; 0 = gatherRegionRows(height).
  /// Blends the flows into t0's colour and coverage (their storage reused).
  void resolve(const LoadedFrame& target, Image& colour, Image& coverage);
  Image pathImage, pathCoverage;                         ///< One optical path's image, before blending.
  /// Per pixel: the least sample weight per gathered frame of the optical paths that show
  /// through more than kTopUpPathShare of it (infinity where none does); for --top-up.
  std::vector<float> pathWeight;
  std::array<std::vector<float>, kSurfaceClasses> share;  ///< Per pixel: how much shows a mirror or glass.
};

PixelTracingFilter::PixelTracingFilter(const std::string& directory)
    : PixelTracingFilter(std::make_shared<DirectorySource>(directory)) {}

PixelTracingFilter::PixelTracingFilter(std::shared_ptr<GBufferSource> source) : impl_(std::make_unique<Impl>()) {
  impl_->source = std::move(source);
  impl_->geometry = TraceGeometry::of(impl_->manifest().scene);
}

PixelTracingFilter::~PixelTracingFilter() = default;

void PixelTracingFilter::setSettings(const FilterSettings& settings) {
  impl_->pending = settings;
  impl_->committed = false;
}

void PixelTracingFilter::commit() {
  const FilterSettings& s = impl_->pending;
  if (s.window < 0) throw Error("--window must be at least 1 frame, or auto (got " + std::to_string(s.window) + ")");
  if (s.maxFlows < 1 || s.maxFlows > kMaxFlows)
    throw Error("maxFlows must be between 1 and " + std::to_string(kMaxFlows));
  if (s.shadowMapSize != 0 && (s.shadowMapSize < 16 || s.shadowMapSize > 16384))
    throw Error("--shadow-map-size must be 0 (auto) or in [16, 16384]");
  if (!(s.flowDepthTolerance > 0)) throw Error("flowDepthTolerance must be positive");
  if (!(s.topUp >= 0 && s.topUp <= 1)) throw Error("--top-up must be in [0, 1] (got " + std::to_string(s.topUp) + ")");
  if (!validEdgeRayCount(s.edgeRays))
    throw Error("--edge-rays must be 0 or a square from 1 to 64 (got " + std::to_string(s.edgeRays) + ")");
  if (s.shadows == ShadowMode::Stored && impl_->manifest().shadowMapSize == 0)
    throw Error(impl_->source->name(),
                "--shadows stored: the sequence has no shadow buffers (render it with --shadow-buffers)");
  impl_->settings = s;
  impl_->resolveSettings();
  // What the frames derive depends on the settings: new settings may need new frames.
  const FrameNeeds needs{impl_->tracedPaths() > kInternalPath, s.hiddenTest == HiddenTest::Neighbourhood9};
  if (!impl_->window || !(impl_->window->needs() == needs))
    impl_->window = std::make_unique<FrameWindow>(*impl_->source, needs);
  impl_->committed = true;
}

// Every automatic choice becomes a value here, so settings() and the logs show what ran.
void PixelTracingFilter::Impl::resolveSettings() {
  const Manifest& m = manifest();
  if (settings.window == 0) settings.window = autoWindow(m.fps);
  if (settings.shadowMapSize == 0) settings.shadowMapSize = autoShadowMapSize(m.width, m.height);
  settings.shadows = resolveShadowMode(settings.shadows, m.shadowMapSize > 0);
  if (settings.shadows == ShadowMode::Stored) settings.shadowMapSize = m.shadowMapSize;
  // The plane's sample positions are 4x4 cells of the pixel: the wider kernels' samples lie
  // outside it, so those kernels keep the quadrants.
  if (settings.strata == SubpixelStrata::Plane && settings.kernel != FilterKernel::Box)
    settings.strata = SubpixelStrata::Quadrants;
}

const FilterSettings& PixelTracingFilter::settings() const {
  if (!impl_->committed) throw Error("PixelTracingFilter::settings called before commit()");
  return impl_->settings;
}

const Manifest& PixelTracingFilter::manifest() const { return impl_->manifest(); }
size_t PixelTracingFilter::flowBufferBytes() const {
  size_t bytes = 0;
  for (const FlowBuffer& f : impl_->flows) bytes += f.bytes();
  return bytes;
}

WindowRange PixelTracingFilter::windowFor(int t0) const {
  const Manifest& m = impl_->manifest();
  return windowAround(t0, settings().window, m.frames.front(), m.frames.back(), impl_->settings.windowEnds);
}

void PixelTracingFilter::setGatherRegionRows(int rows) {
  if (rows < 0 || rows % kFlowBandRows != 0)
    throw Error(fmt::format("gather regions are whole bands of {} rows (got {})", kFlowBandRows, rows));
  impl_->regionRows = rows;
}

int PixelTracingFilter::peakFramesResident() const { return impl_->window ? impl_->window->peakResident() : 0; }

void PixelTracingFilter::Impl::prepareGeometryAt(const FrameState& t0, FramePositions& positionsT0) {
  const Scene& scene = manifest().scene;
  positionsT0 = FramePositions(scene, t0.time);
  geometry.positionsT0 = &positionsT0;
  geometry.faceNormalsT0.assign(scene.objects.size(), {});
  for (uint32_t o = 0; o < scene.objects.size(); ++o) {
    if (!scene.objects[o].deformer.active()) continue;
    geometry.faceNormalsT0[o] = faceNormals(scene.meshes[scene.objects[o].mesh], positionsT0.of(o));
  }
}

std::unique_ptr<Relighter> PixelTracingFilter::Impl::makeRelighter(const FrameState& t0,
                                                                   const FramePositions& positionsT0,
                                                                   std::unique_ptr<ShadowMapSet>& maps) {
  if (settings.reshade == ReshadeMode::Never) return nullptr;
  if (settings.shadows == ShadowMode::Rays) {
    const RayScene* scene = &raySceneAt(t0, &positionsT0);
    const FrameState* state = &t0;
    auto query = [scene, state](Vec3 p, Vec3 n) { return unshadowedLights(*scene, p, n, state->lights); };
    return std::make_unique<Relighter>(manifest().scene, t0, positionsT0, settings.reshade, query);
  }
  if (settings.shadows == ShadowMode::Stored)
    maps = std::make_unique<ShadowMapSet>(t0, source->shadowBuffers(t0.frame, t0.lights, settings.shadowMapSize));
  else
    maps = std::make_unique<ShadowMapSet>(
        t0, buildShadowMaps(manifest().scene, t0, settings.shadowMapSize, std::move(spareShadowMaps)));
  const ShadowMapSet* set = maps.get();
  return std::make_unique<Relighter>(manifest().scene, t0, positionsT0, settings.reshade,
                                     [set](Vec3 p, Vec3 n) { return set->visibleLights(p, n); });
}

void PixelTracingFilter::Impl::gatherFrames(const std::vector<const LoadedFrame*>& frames, const LoadedFrame& target,
                                            const Relighter* relighter, uint32_t path, FilterStats& stats) {
  const FilterKernel kernel = settings.kernel;
  const int width = target.gbuffer.width, height = target.gbuffer.height;
  const int bands = (height + kFlowBandRows - 1) / kFlowBandRows;
  const int regionBands = (regionRows > 0 ? regionRows : gatherRegionRows(height)) / kFlowBandRows;
  const int regions = (bands + regionBands - 1) / regionBands;
  // The box kernel's samples are packed (24 bytes, not 32) wherever their keys fit.
  const std::optional<BoxSampleLayout> box =
      kernel == FilterKernel::Box ? BoxSampleLayout::of(width, height, manifest().scene.objects.size()) : std::nullopt;
  const size_t count = frames.size();
  samplePool.recycle();  // the last gather's lists are splatted: their blocks are free
  foreign.reset(count, regions, bands, box.has_value());
  std::vector<NodeTracer> tracers;
  tracers.reserve(count);
  for (const LoadedFrame* source : frames) {
    if (source->gbuffer.width != width || source->gbuffer.height != height)
      throw Error(fmt::format("frame {} is {}x{}, frame {} {}x{}: a sequence's frames are one size", source->frame,
                              source->gbuffer.width, source->gbuffer.height, target.frame, width, height));
    tracers.emplace_back(geometry, *source, target, relighter, kTracedPathSlot[path], tracedPaths(), settings.hiddenTest);
  }
  // One task per region traces the region's source pixels of every frame in window order and
  // splats at once what lands in the region's own rows: their cells stay in cache for the
  // whole window, and the samples never go to memory. What lands elsewhere waits in `foreign`.
  FlowBuffer& buffer = flows[path];
  std::vector<TraceCounts> counts(regions * count);
  tbb::parallel_for(0, regions, [&](int r) {
    const int ownBegin = r * regionBands, ownEnd = std::min(bands, ownBegin + regionBands);
    const int rowBegin = ownBegin * kFlowBandRows, rowEnd = std::min(height, ownEnd * kFlowBandRows);
    const size_t begin = static_cast<size_t>(rowBegin) * width, end = static_cast<size_t>(rowEnd) * width;
    auto own = [&](int band) { return band >= ownBegin && band < ownEnd; };
    for (size_t g = 0; g < count; ++g) {
      const int frameIndex = static_cast<int>(g);
      TraceCounts& counted = counts[r * count + g];
      if (box) {
        counted = tracers[g].traceBoxes(
            begin, end, *box,
            [&](int band, const PackedBoxSample& s) {
              if (own(band)) buffer.splatBoxes(BoxSampleColumns::of(s), 1, frameIndex, band, *box);
              else foreign.boxesOf(g, r, band).push(s, samplePool);
            },
            [&](int band, const SimdTraceBlock& block, size_t from, size_t to) {
              const BoxSampleColumns run = NodeTracer::lanesColumns(block, from);
              if (own(band)) buffer.splatBoxes(run, to - from, frameIndex, band, *box);
              else foreign.boxesOf(g, r, band).pushColumns(to - from, run, samplePool);
            });
        continue;
      }
      counted = tracers[g].trace(begin, end, [&](const TracedSample& s) {
        buffer.splat(kernelFootprint(kernel, s.x, s.y), s.weight, s.object, s.depth, {s.r, s.g, s.b}, frameIndex,
                     rowBegin, rowEnd);
        const auto [first, last] = kernelRows(kernel, s.y);
        const int b0 = std::clamp(first / kFlowBandRows, 0, bands - 1), b1 = std::clamp(last / kFlowBandRows, 0, bands - 1);
        for (int b = b0; b <= b1; ++b)
          if (!own(b)) foreign.of(g, r, b).push(s, samplePool);
      });
    }
  });
  TraceCounts total;
  for (const TraceCounts& c : counts) total += c;
  stats.samplesTraced += total.traced();
  stats.samplesSplatted += total.landed;
  stats.samplesOffscreen += total.offscreen;
  stats.samplesHidden += total.hidden;
  stats.samplesReshaded += total.reshaded;
  // Then one task per band adds the foreign samples, frame by frame, region by region.
  tbb::parallel_for(0, bands, [&](int b) {
    const int rowBegin = b * kFlowBandRows, rowEnd = rowBegin + kFlowBandRows;
    for (size_t g = 0; g < count; ++g) {
      const int frameIndex = static_cast<int>(g);
      for (int r = 0; r < regions; ++r) {
        if (box) {
          foreign.boxesOf(g, r, b).forEachRun([&](const BoxSampleColumns& samples, size_t n) {
            buffer.splatBoxes(samples, n, frameIndex, b, *box);
          });
          continue;
        }
        foreign.of(g, r, b).forEachRun<TracedSample>([&](const TracedSample* samples, size_t n) {
          for (const TracedSample* s = samples; s != samples + n; ++s)
            buffer.splat(kernelFootprint(kernel, s->x, s->y), s->weight, s->object, s->depth, {s->r, s->g, s->b},
                         frameIndex, rowBegin, rowEnd);
        });
      }
    }
  });
}

const RayScene& PixelTracingFilter::Impl::raySceneAt(const FrameState& t0, const FramePositions* positionsT0) {
  if (!renderer) renderer = std::make_unique<Renderer>(manifest().scene);
  if (!renderer->positionedAt(t0)) renderer->setFrame(t0, positionsT0);
  return renderer->rayScene();
}

void PixelTracingFilter::Impl::castEdgeRays(uint32_t path, const LoadedFrame& target, FilterStats& stats) {
  EdgeVisibility& cast = edges[path];
  cast = EdgeVisibility{};
  const bool throughMirrors = kTracedPathSlot[path] == kMirrorSlot;
  if (path != 0 && !throughMirrors) return;  // the pencil-traced paths have no rays of their own yet
  // The reflected image splits only where it is beam-traced: off the planar mirrors, the
  // objects t0's frame holds a mirror matrix for.
  std::vector<uint8_t> planarMirror;
  if (throughMirrors) {
    planarMirror.assign(manifest().scene.objects.size(), 0);
    for (const OpticalMatrix& m : target.gbuffer.matrices)
      if (m.kind == OpticalMatrix::Kind::Mirror && m.objectId < planarMirror.size()) planarMirror[m.objectId] = 1;
    if (std::find(planarMirror.begin(), planarMirror.end(), 1) == planarMirror.end()) return;
  }
  // Found row by row in parallel (the scan reads every cell: 88 MB at 720p), kept in pixel order.
  const int width = target.gbuffer.width, height = target.gbuffer.height;
  std::vector<std::vector<uint32_t>> rows(height);
  tbb::parallel_for(0, height, [&](int y) {
    for (uint32_t i = static_cast<uint32_t>(y) * width, end = i + width; i < end; ++i)
      if (flows[path].holdsSeveralObjects(i)) rows[y].push_back(i);
  });
  std::vector<uint32_t> pixels;
  for (const std::vector<uint32_t>& row : rows) pixels.insert(pixels.end(), row.begin(), row.end());
  const FrameState& t0 = *target.state;
  if (throughMirrors)
    cast.castThroughMirrors(raySceneAt(t0), t0.camera, t0.frame, settings.edgeRays, std::move(pixels), planarMirror);
  else
    cast.cast(raySceneAt(t0), t0.camera, t0.frame, settings.edgeRays, std::move(pixels));
  stats.edgeRays += cast.rayCount();
}

void PixelTracingFilter::Impl::topUp(const FrameState& t0, int framesGathered, FilteredFrame& result) {
  // The coverage AOV's R is the pixel's total sample weight per gathered frame; a mirror's
  // or glass's image counts with its own samples where it shows through the pixel.
  const Image& coverage = result.coverage;
  const bool paths = tracedPaths() > 1;  // resolve() filled pathWeight then
  std::vector<uint32_t> pixels;
  std::vector<int> missing;
  std::vector<float> landed;
  const float wanted = settings.topUp * static_cast<float>(framesGathered);
  for (size_t i = 0; i < coverage.pixelCount(); ++i) {
    float weight = paths ? std::min(coverage.rgba[4 * i], pathWeight[i]) : coverage.rgba[4 * i];
    float count = weight * static_cast<float>(framesGathered);
    if (!(count < wanted)) continue;
    pixels.push_back(static_cast<uint32_t>(i));
    missing.push_back(std::max(1, static_cast<int>(std::ceil(wanted - count))));
    landed.push_back(std::max(count, 0.f));
  }
  if (pixels.empty()) return;
  raySceneAt(t0);
  // Seeded apart from the sequence's own jitter, so the new samples are independent of it.
  std::vector<Vec4> shaded = renderer->renderReferencePixels(t0, pixels, missing, manifest().seed ^ 0x7f4a7c15u);
  for (size_t k = 0; k < pixels.size(); ++k) {
    float* p = &result.color.rgba[4 * static_cast<size_t>(pixels[k])];
    const float own = landed[k], added = static_cast<float>(missing[k]);
    const float s[4] = {shaded[k].x, shaded[k].y, shaded[k].z, shaded[k].w};
    for (int c = 0; c < 4; ++c) p[c] = (own * p[c] + added * s[c]) / (own + added);
    result.stats.topUpSamples += missing[k];
  }
}

void PixelTracingFilter::Impl::weighFrames(const std::vector<const LoadedFrame*>& frames, WindowRange range) {
  // Centred on the window, not on t0: a slid end window keeps the weights of a full one.
  const float centre = 0.5f * static_cast<float>(range.first + range.last);
  frameWeights.resize(frames.size());
  for (size_t k = 0; k < frames.size(); ++k)
    frameWeights[k] = temporalWeightAt(settings.temporalWeight, static_cast<float>(frames[k]->frame) - centre, range.count());
}

// Where no sample landed, t0's own sample stands in, split like the traced nodes; its
// alpha is whether it hit a surface.
void PixelTracingFilter::Impl::fillFallback(const GBufferFrame& g) {
  const uint32_t paths = tracedPaths();
  for (uint32_t path = 0; path < paths; ++path)
    if (fallback[path].width != g.width || fallback[path].height != g.height) fallback[path] = Image(g.width, g.height);
  tbb::parallel_for(0, g.height, [&](int y) {
    for (int x = 0; x < g.width; ++x) {
      size_t i = static_cast<size_t>(y) * g.width + x;
      Vec3 primary = g.pixelColour(i);
      for (uint32_t path = 1; path < paths; ++path) {
        // The split the tracer makes (NodeTracer::nodeColour): the rest rides with the primary.
        Vec3 colour{0, 0, 0};
        tracedPathColour(g, i, kTracedPathSlot[path], colour);
        fallback[path].set(x, y, colour);
        primary = primary - colour;
      }
      fallback[0].set(x, y, primary, g.nodes[0].objectId[i] == kNone ? 0.f : 1.f);
    }
  });
}

void PixelTracingFilter::Impl::resolve(const LoadedFrame& target, Image& colour, Image& coverage) {
  const uint32_t paths = tracedPaths();
  fillFallback(target.gbuffer);
  const bool edgeRays = settings.edgeRays > 0;
  if (paths == 1) {
    flows[0].resolve(fallback[0], colour, coverage);
    if (edgeRays) flows[0].resolveEdges(edges[0], colour);
    return;
  }
  // The reflected (refracted) image shows through the part of the pixel the mirror
  // (glass) covers at t0: that share comes from the primary flows.
  const Scene& scene = manifest().scene;
  std::vector<uint8_t> surfaceClass(scene.objects.size(), 0);
  for (size_t o = 0; o < surfaceClass.size(); ++o) {
    const Material& m = scene.materials[scene.objects[o].material];
    // Glass reflects too (Fresnel, total internal reflection): its reflections are pencil-traced like a curved mirror's.
    surfaceClass[o] = (m.mirror > 0 || m.transmission > 0 ? 1u << kPathSurfaceClass[1] : 0u) |
                      (m.transmission > 0 ? 1u << kPathSurfaceClass[2] : 0u);
  }
  flows[0].resolve(fallback[0], colour, coverage, &surfaceClass, &share);
  if (edgeRays) flows[0].resolveEdges(edges[0], colour, &surfaceClass, &share);
  pathWeight.assign(colour.pixelCount(), INFINITY);  // colour is sized by now
  for (uint32_t path = 1; path < paths; ++path) {
    flows[path].resolve(fallback[path], pathImage, pathCoverage);
    if (edgeRays) flows[path].resolveEdges(edges[path], pathImage);
    const std::vector<float>& through = share[kPathSurfaceClass[path]];
    for (size_t i = 0; i < colour.pixelCount(); ++i) {
      for (int c = 0; c < 3; ++c) colour.rgba[4 * i + c] += through[i] * pathImage.rgba[4 * i + c];
      // A path that shows through much of the pixel counts for its top-up with its own samples.
      if (through[i] > kTopUpPathShare) pathWeight[i] = std::min(pathWeight[i], pathCoverage.rgba[4 * i]);
    }
  }
}

FilteredFrame PixelTracingFilter::execute(int t0) {
  FilteredFrame result;
  execute(t0, result);
  return result;
}

void PixelTracingFilter::execute(int t0, FilteredFrame& result) {
  if (!impl_->committed) throw Error("PixelTracingFilter::execute called before commit()");
  Impl& d = *impl_;
  auto start = std::chrono::steady_clock::now();
  if (d.manifest().indexOf(t0) < 0)
    throw Error(d.source->name(), "output frame " + std::to_string(t0) + " is not in the sequence");
  WindowRange range = d.window->rangeFor(t0, d.settings.window, d.settings.windowEnds);
  std::vector<const LoadedFrame*> frames = d.window->acquire(range, t0);
  d.weighFrames(frames, range);
  const LoadedFrame* target = nullptr;
  for (const LoadedFrame* f : frames)
    if (f->frame == t0) target = f;

  FramePositions positionsT0;
  d.prepareGeometryAt(*target->state, positionsT0);
  std::unique_ptr<ShadowMapSet> shadowMaps;
  std::unique_ptr<Relighter> relighter = d.makeRelighter(*target->state, positionsT0, shadowMaps);

  result.stats = FilterStats{};
  result.stats.outputFrame = t0;
  result.stats.window = d.settings.window;
  result.stats.firstFrame = range.first;
  result.stats.lastFrame = range.last;
  for (uint32_t path = 0; path < d.tracedPaths(); ++path) {
    d.flows[path].reset(target->gbuffer.width, target->gbuffer.height, static_cast<int>(frames.size()),
                        d.settings.maxFlows, d.settings.flowDepthTolerance, d.frameWeights, d.settings.strata,
                        d.settings.flowCoverage);
    d.gatherFrames(frames, *target, relighter.get(), path, result.stats);
    if (d.settings.edgeRays > 0) d.castEdgeRays(path, *target, result.stats);
  }
  d.resolve(*target, result.color, result.coverage);
  if (d.settings.topUp > 0) d.topUp(*target->state, static_cast<int>(frames.size()), result);
  relighter.reset();
  d.geometry.positionsT0 = nullptr;  // positionsT0 ends with this call
  if (shadowMaps) d.spareShadowMaps = shadowMaps->release();
  result.stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace pixtrace
