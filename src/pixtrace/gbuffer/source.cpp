#include "pixtrace/gbuffer/source.h"

#include <filesystem>

#include "pixtrace/core/error.h"
#include "pixtrace/gbuffer/gbuffer_io.h"
#include "pixtrace/shade/shadow_buffers.h"

namespace pixtrace {

namespace {

// Every id a frame holds must name something the manifest has: the filter indexes with them.
void checkAgainstManifest(const std::string& path, const GBufferFrame& g, const Manifest& manifest) {
  if (g.width != manifest.width || g.height != manifest.height)
    throw Error(path, "frame is " + std::to_string(g.width) + "x" + std::to_string(g.height) + " but the sequence is " +
                          std::to_string(manifest.width) + "x" + std::to_string(manifest.height));
  const Scene& scene = manifest.scene;
  for (size_t i = 0; i < g.matrices.size(); ++i)
    if (g.matrices[i].objectId >= scene.objects.size())
      throw Error(path, "pixtrace.matrices[" + std::to_string(i) + "].object: " + std::to_string(g.matrices[i].objectId) +
                            " is not an object of the manifest (" + std::to_string(scene.objects.size()) + " objects)");
  for (uint32_t s = 0; s < g.nodes.size(); ++s) {
    const NodeLayer& layer = g.nodes[s];
    if (!g.hasSlot(s)) continue;
    for (size_t i = 0; i < g.pixelCount(); ++i) {
      uint32_t o = layer.objectId[i];
      if (o == kNone) continue;
      if (o >= scene.objects.size() || layer.faceId[i] >= scene.meshes[scene.objects[o].mesh].triangles.size())
        throw Error(path, "pixel " + std::to_string(i) + " refers to an object or face that the manifest lacks");
      if (!layer.matrixId.empty() && layer.matrixId[i] != kNone && layer.matrixId[i] >= g.matrices.size())
        throw Error(path, "channel node" + std::to_string(s) + ".matrixId holds " + std::to_string(layer.matrixId[i]) +
                              " at pixel " + std::to_string(i) + " but the frame has " + std::to_string(g.matrices.size()) +
                              " matrices");
    }
  }
}

}  // namespace

DirectorySource::DirectorySource(std::string directory, bool readAhead)
    : directory_(std::move(directory)), manifest_(readManifest(directory_)), readAhead_(readAhead) {}

DirectorySource::~DirectorySource() {
  if (aheadDone_.valid()) aheadDone_.wait();
}

void DirectorySource::readFile(int frame, GBufferFrame& into) const {
  std::string path = frameFilePath(directory_, frame);
  int index = manifest_.indexOf(frame);
  if (index < 0) throw Error(path, "frame " + std::to_string(frame) + " is not listed in the manifest");
  readGBufferFrame(path, into, manifest_.width, manifest_.height);
  checkAgainstManifest(path, into, manifest_);
}

void DirectorySource::read(int frame, GBufferFrame& into) {
  if (aheadDone_.valid()) {
    aheadDone_.wait();
    if (aheadFrame_ == frame) {
      aheadDone_.get();  // the read's own error, if the frame is invalid
      std::swap(into, ahead_);
      ++servedAhead_;
      readAheadOf(frame);
      return;
    }
    aheadDone_ = {};  // read ahead in vain: its result, and any error, are dropped
  }
  readFile(frame, into);
  readAheadOf(frame);
}

void DirectorySource::readAheadOf(int frame) {
  int index = manifest_.indexOf(frame);
  if (!readAhead_ || index < 0 || index + 1 >= static_cast<int>(manifest_.frames.size())) return;
  aheadFrame_ = manifest_.frames[index + 1];
  aheadDone_ = std::async(std::launch::async, [this, next = aheadFrame_] { readFile(next, ahead_); });
}

std::vector<ShadowMap> DirectorySource::shadowBuffers(int frame, const std::vector<LightState>& lights, int size) {
  return readShadowBuffers((std::filesystem::path(directory_) / shadowBufferFileName(frame)).string(), lights, size);
}

MemorySource::MemorySource(Manifest manifest) : manifest_(std::move(manifest)) {}

void MemorySource::read(int frame, GBufferFrame& into) {
  std::lock_guard lock(mutex_);
  auto it = frames_.find(frame);
  if (it == frames_.end()) throw Error(name(), "frame " + std::to_string(frame) + " was not rendered yet");
  std::swap(into, it->second);
  spare_.push_back(std::move(it->second));
  frames_.erase(it);
}

std::vector<ShadowMap> MemorySource::shadowBuffers(int frame, const std::vector<LightState>&, int) {
  std::lock_guard lock(mutex_);
  auto it = shadows_.find(frame);
  if (it == shadows_.end()) throw Error(name(), "frame " + std::to_string(frame) + " has no shadow buffers");
  std::vector<ShadowMap> maps = std::move(it->second);
  shadows_.erase(it);
  return maps;
}

void MemorySource::put(int frame, GBufferFrame&& gbuffer, std::vector<ShadowMap> shadows) {
  std::lock_guard lock(mutex_);
  frames_[frame] = std::move(gbuffer);
  if (!shadows.empty()) shadows_[frame] = std::move(shadows);
}

size_t MemorySource::pending() const {
  std::lock_guard lock(mutex_);
  return frames_.size();
}

GBufferFrame MemorySource::spareFrame() {
  std::lock_guard lock(mutex_);
  if (spare_.empty()) return {};
  GBufferFrame frame = std::move(spare_.back());
  spare_.pop_back();
  return frame;
}

}  // namespace pixtrace
