// Where the filter's G-buffer frames come from (Section 3.5's sliding window reads them in
// order, once each). Two implementations: a sequence directory on disk, and frames handed
// over in memory by a renderer running in the same process (`pixtrace run`). The filter
// sees no difference, so both give bit-identical output.
#pragma once

#include <future>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "pixtrace/gbuffer/gbuffer.h"
#include "pixtrace/shade/shadow_map.h"

namespace pixtrace {

/// A G-buffer sequence the filter can read frame by frame.
class GBufferSource {
 public:
  virtual ~GBufferSource() = default;
  /// The sequence's manifest: size, frames, exact animation states, scene.
  virtual const Manifest& manifest() const = 0;
  /// Puts frame f (listed in the manifest) into `frame`, reusing its storage where possible.
  /// Throws Error naming the file (or source) when the frame is missing or invalid.
  virtual void read(int frame, GBufferFrame& into) = 0;
  /// The shadow buffers stored for frame f at `size` texels (manifest().shadowMapSize > 0).
  virtual std::vector<ShadowMap> shadowBuffers(int frame, const std::vector<LightState>& lights, int size) = 0;
  /// Names the source in error messages: the directory, or "in-memory sequence".
  virtual std::string name() const = 0;
};

/// G-buffer frames a DirectorySource holds besides those handed out: the one it reads ahead.
constexpr int kDirectoryFramesReadAhead = 1;

/// A sequence directory written by `pixtrace render` (docs/FORMAT.md). After handing out
/// frame f it reads the next listed frame on a thread of its own, so that decoding overlaps
/// the filter's work on f's window as rendering does in `pixtrace run`; a read in any other
/// order is served directly. An invalid frame read ahead is reported only when asked for.
class DirectorySource final : public GBufferSource {
 public:
  /// Reads the manifest and geometry now; frames as they are asked for, and the next one ahead
  /// when `readAhead` (kDirectoryFramesReadAhead more frames in memory).
  explicit DirectorySource(std::string directory, bool readAhead = true);
  /// Waits for a read ahead still in flight.
  ~DirectorySource() override;
  DirectorySource(const DirectorySource&) = delete;
  DirectorySource& operator=(const DirectorySource&) = delete;
  const Manifest& manifest() const override { return manifest_; }
  void read(int frame, GBufferFrame& into) override;
  std::vector<ShadowMap> shadowBuffers(int frame, const std::vector<LightState>& lights, int size) override;
  std::string name() const override { return directory_; }
  /// How many frames were read ahead and then handed out (the rest were read when asked for).
  int framesServedAhead() const { return servedAhead_; }

 private:
  /// Reads frame f from its file into `into` and checks it against the manifest.
  void readFile(int frame, GBufferFrame& into) const;
  /// Starts reading the frame listed after `frame`, if any, into ahead_.
  void readAheadOf(int frame);

  std::string directory_;
  Manifest manifest_;
  bool readAhead_;
  int aheadFrame_ = -1;            ///< The frame being read ahead (valid while aheadDone_ is).
  GBufferFrame ahead_;             ///< Its storage: the storage of the frame last handed out, reused.
  std::future<void> aheadDone_;    ///< Ready when ahead_ holds aheadFrame_, or holds its error.
  int servedAhead_ = 0;
};

/// Frames rendered in this process, handed to the filter without a file in between. The
/// producer puts each frame once; the filter's window reads it once and recycles its storage,
/// which the producer takes back for a later frame, so a long run allocates nothing per frame.
/// Thread safe: the renderer takes spare frames while the filter reads.
class MemorySource final : public GBufferSource {
 public:
  /// `manifest` lists every frame the producer will put, with its state.
  explicit MemorySource(Manifest manifest);
  const Manifest& manifest() const override { return manifest_; }
  void read(int frame, GBufferFrame& into) override;
  std::vector<ShadowMap> shadowBuffers(int frame, const std::vector<LightState>& lights, int size) override;
  std::string name() const override { return "in-memory sequence"; }

  /// Hands over frame f (and its shadow buffers, if the manifest stores them).
  void put(int frame, GBufferFrame&& gbuffer, std::vector<ShadowMap> shadows = {});
  /// Storage to render the next frame into: a recycled frame, or an empty one.
  GBufferFrame spareFrame();
  /// Frames put and not yet read.
  size_t pending() const;

 private:
  mutable std::mutex mutex_;
  Manifest manifest_;
  std::map<int, GBufferFrame> frames_;
  std::map<int, std::vector<ShadowMap>> shadows_;
  std::vector<GBufferFrame> spare_;
};

}  // namespace pixtrace
