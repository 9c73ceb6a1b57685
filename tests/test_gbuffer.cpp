// G-buffer format: bit-identical round trips and clear errors on damaged files; the
// directory source's read ahead.
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfOutputFile.h>
#include <gtest/gtest.h>

#include "pixtrace/core/error.h"
#include "pixtrace/core/image.h"
#include "pixtrace/core/random.h"
#include "pixtrace/gbuffer/channels.h"
#include "pixtrace/filter/filter.h"
#include "pixtrace/gbuffer/gbuffer_io.h"
#include "pixtrace/gbuffer/source.h"
#include "pixtrace/pipeline/sequence.h"
#include "pixtrace/scene/scene_io.h"
#include "support/test_support.h"

namespace fs = std::filesystem;
using namespace pixtrace;

namespace {

// Random values in every stored channel; what a reader derives (the colour) is set as the
// writer leaves it, slot 0 holds no weight, and refraction slots hold no matrix ids.
GBufferFrame randomFrame(int w, int h, uint32_t slots, uint64_t seed, std::vector<uint32_t> stored = {}) {
  if (stored.empty())
    for (uint32_t s = 0; s < slots; ++s) stored.push_back(s);
  GBufferFrame f;
  f.allocate(w, h, slots, stored);
  Rng rng(seed);
  for (auto* c : {&f.sampleX, &f.sampleY})
    for (float& v : *c) v = std::min(rng.uniform(), 0.999f);
  for (uint32_t s : stored) {
    NodeLayer& layer = f.nodes[s];
    for (const auto& c : gbuffer_channels::nodeFloatChannels())
      if (gbuffer_channels::storedFor(c.storedIn, s))
        for (float& v : layer.*c.member) v = rng.uniform() * 100.f - 50.f;
    for (const auto& c : gbuffer_channels::nodeUintChannels())
      if (gbuffer_channels::storedFor(c.storedIn, s))
        for (uint32_t& v : layer.*c.member) v = static_cast<uint32_t>(rng.bits());
  }
  f.derivePixelColour();
  f.nodes[0].z[3] = INFINITY;  // misses may store +inf depth
  OpticalMatrix m;
  m.matrix = mirrorMatrix(normalize(Vec3{0.3f, 1.f, 0.1f}), 0.7f);
  m.objectId = 2;
  f.matrices.push_back(m);
  return f;
}

template <typename T>
bool bitIdentical(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

// Every node channel of every slot of `read` holds `original`'s bits.
void expectNodesBitIdentical(const GBufferFrame& read, const GBufferFrame& original) {
  ASSERT_EQ(read.nodes.size(), original.nodes.size());
  for (size_t s = 0; s < original.nodes.size(); ++s) {
    for (const auto& c : gbuffer_channels::nodeFloatChannels())
      EXPECT_TRUE(bitIdentical(read.nodes[s].*c.member, original.nodes[s].*c.member)) << "node" << s << "." << c.suffix;
    for (const auto& c : gbuffer_channels::nodeUintChannels())
      EXPECT_TRUE(bitIdentical(read.nodes[s].*c.member, original.nodes[s].*c.member)) << "node" << s << "." << c.suffix;
  }
}

}  // namespace

TEST(GBuffer, FrameRoundTripIsBitIdentical) {
  std::string dir = test::scratchDir("roundtrip");
  GBufferFrame original = randomFrame(13, 7, 3, 42);
  std::string path = frameFilePath(dir, 5);
  writeGBufferFrame(path, original);
  GBufferFrame read = readGBufferFrame(path);
  ASSERT_EQ(read.width, 13);
  ASSERT_EQ(read.height, 7);
  ASSERT_EQ(read.nodes.size(), 3u);
  EXPECT_TRUE(bitIdentical(read.r, original.r));
  EXPECT_TRUE(bitIdentical(read.sampleY, original.sampleY));
  expectNodesBitIdentical(read, original);
  ASSERT_EQ(read.matrices.size(), 1u);
  EXPECT_EQ(read.matrices[0].matrix, original.matrices[0].matrix);
  EXPECT_EQ(read.matrices[0].objectId, 2u);
}

TEST(GBuffer, OpenExrsThreadPoolWritesTheSameBytesAndReadsTheSameFrame) {
  std::string dir = test::scratchDir("exr-threads");
  GBufferFrame original = randomFrame(40, 90, 2, 11);  // 90 rows: several line blocks of every codec
  for (const auto& [name, compression, help] : gbufferCompressionNames()) {
    SCOPED_TRACE(name);
    setExrThreads(0);
    writeGBufferFrame(frameFilePath(dir, 0), original, compression);
    setExrThreads(2);
    writeGBufferFrame(frameFilePath(dir, 1), original, compression);
    GBufferFrame read = readGBufferFrame(frameFilePath(dir, 1));
    setExrThreads(0);
    EXPECT_EQ(test::fileBytes(frameFilePath(dir, 0)), test::fileBytes(frameFilePath(dir, 1)));
    EXPECT_TRUE(bitIdentical(read.nodes[1].u, original.nodes[1].u));
    EXPECT_TRUE(bitIdentical(read.nodes[0].objectId, original.nodes[0].objectId));
  }
}

// The pixels are read with OpenEXRCore chunk by chunk, in parallel (gbuffer_io.cpp): every
// channel of every line block must land at its own rows, whatever the codec's block height.
TEST(GBuffer, EveryCodecReadsBackEveryChannelBitForBitAcrossItsLineBlocks) {
  std::string dir = test::scratchDir("every-codec");
  GBufferFrame original = randomFrame(37, 93, 3, 23);  // 93 rows: a partial last block of 16 and of 32
  for (const auto& [name, compression, help] : gbufferCompressionNames()) {
    SCOPED_TRACE(name);
    writeGBufferFrame(frameFilePath(dir, 0), original, compression);
    GBufferFrame read;
    readGBufferFrame(frameFilePath(dir, 0), read, 37, 93);
    EXPECT_TRUE(bitIdentical(read.sampleX, original.sampleX));
    EXPECT_TRUE(bitIdentical(read.sampleY, original.sampleY));
    expectNodesBitIdentical(read, original);
  }
}

TEST(GBuffer, UncompressedFrameRoundTripsAndIsLarger) {
  std::string dir = test::scratchDir("uncompressed");
  GBufferFrame original = randomFrame(16, 16, 2, 9);
  for (int i = 0; i < 256; ++i) original.nodes[1].objectId[i] = kNone;  // compressible content
  writeGBufferFrame(frameFilePath(dir, 0), original, GBufferCompression::Zip);
  writeGBufferFrame(frameFilePath(dir, 1), original, GBufferCompression::None);
  GBufferFrame read = readGBufferFrame(frameFilePath(dir, 1));
  EXPECT_TRUE(bitIdentical(read.nodes[0].u, original.nodes[0].u));
  EXPECT_TRUE(bitIdentical(read.nodes[1].objectId, original.nodes[1].objectId));
  EXPECT_GT(fs::file_size(frameFilePath(dir, 1)), fs::file_size(frameFilePath(dir, 0)));
  EXPECT_THROW(parseNamed(gbufferCompressionNames(), "lzma", "compression"), Error);
}

TEST(GBuffer, OnlyTheStoredSlotsAreWrittenAndReadBack) {
  std::string dir = test::scratchDir("stored_slots");
  GBufferFrame original = randomFrame(8, 6, 7, 5, {0, 1, 3});  // a mirror-only tree: reflections of reflections
  writeGBufferFrame(frameFilePath(dir, 0), original);
  GBufferFrame read = readGBufferFrame(frameFilePath(dir, 0));
  EXPECT_EQ(read.storedSlots(), (std::vector<uint32_t>{0, 1, 3}));
  EXPECT_FALSE(read.hasSlot(2));
  EXPECT_TRUE(bitIdentical(read.nodes[3].weight, original.nodes[3].weight));
  EXPECT_TRUE(bitIdentical(read.r, original.r)) << "the pixel colour is derived the same way on both sides";
}

TEST(GBuffer, AFrameOfSlotZeroAloneHoldsNoColourOfItsOwnAndGivesTheSumsBits) {
  std::string dir = test::scratchDir("slot0_colour");
  GBufferFrame original = randomFrame(9, 5, 1, 11);
  writeGBufferFrame(frameFilePath(dir, 0), original);
  GBufferFrame read = readGBufferFrame(frameFilePath(dir, 0));
  for (const GBufferFrame* f : {&original, &read}) {
    EXPECT_TRUE(f->r.empty() && f->g.empty() && f->b.empty());
    EXPECT_TRUE(f->nodes[0].weight.empty()) << "slot 0's weight is 1 and not held";
    for (size_t i = 0; i < f->pixelCount(); ++i) {
      const NodeLayer& node = f->nodes[0];
      float sum[3] = {0, 0, 0};  // derivePixelColour's sum over one slot
      sum[0] += node.r[i] * 1.f;
      sum[1] += node.g[i] * 1.f;
      sum[2] += node.b[i] * 1.f;
      const Vec3 colour = f->pixelColour(i);
      EXPECT_EQ(std::memcmp(&colour, sum, sizeof(sum)), 0) << "pixel " << i;
    }
  }
  // With a second slot the colour is held again, and is the sum.
  GBufferFrame two = randomFrame(9, 5, 3, 11, {0, 1});
  ASSERT_EQ(two.r.size(), two.pixelCount());
  EXPECT_FLOAT_EQ(two.pixelColour(2).x, two.nodes[0].r[2] * 1.f + two.nodes[1].r[2] * two.nodes[1].weight[2]);
}

TEST(GBuffer, ProducibleSlotsFollowTheMaterials) {
  Scene scene;
  scene.maxDepth = 3;
  scene.materials.push_back(Material{});
  EXPECT_EQ(producibleSlots(scene), (std::vector<uint32_t>{0}));
  scene.materials[0].mirror = 0.5f;
  EXPECT_EQ(producibleSlots(scene), (std::vector<uint32_t>{0, 1, 3}));
  scene.materials[0].transmission = 0.5f;
  EXPECT_EQ(producibleSlots(scene), (std::vector<uint32_t>{0, 1, 2, 3, 4, 5, 6}));
}

TEST(GBuffer, SampleOffsetsOutsideThePixelAreAnErrorNamingTheChannel) {
  std::string dir = test::scratchDir("sample_range");
  GBufferFrame frame = randomFrame(4, 4, 1, 2);
  frame.sampleX[5] = -5.f;
  writeGBufferFrame(frameFilePath(dir, 0), frame);
  try {
    readGBufferFrame(frameFilePath(dir, 0));
    FAIL() << "a sample offset of -5 was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("sample.x"), std::string::npos) << e.what();
  }
}

TEST(GBuffer, NoTemporaryFileRemainsAfterWriting) {
  std::string dir = test::scratchDir("tmp");
  writeGBufferFrame(frameFilePath(dir, 0), randomFrame(4, 4, 1, 1));
  for (const auto& entry : fs::directory_iterator(dir))
    EXPECT_EQ(entry.path().filename().string(), "frame_000000.exr");
}

TEST(GBuffer, TruncatedFileIsAnErrorNamingTheFile) {
  std::string dir = test::scratchDir("truncated");
  std::string path = frameFilePath(dir, 0);
  writeGBufferFrame(path, randomFrame(32, 32, 2, 3));
  fs::resize_file(path, fs::file_size(path) / 2);
  try {
    readGBufferFrame(path);
    FAIL() << "a truncated file was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
}

TEST(GBuffer, CorruptBytesAreAnError) {
  std::string dir = test::scratchDir("corrupt");
  std::string path = frameFilePath(dir, 0);
  {
    std::ofstream out(path, std::ios::binary);
    out << "this is not an EXR file at all";
  }
  EXPECT_THROW(readGBufferFrame(path), Error);
}

TEST(GBuffer, NaNInAChannelIsAnError) {
  std::string dir = test::scratchDir("nan");
  GBufferFrame f = randomFrame(8, 8, 1, 4);
  f.nodes[0].u[10] = NAN;
  std::string path = frameFilePath(dir, 0);
  writeGBufferFrame(path, f);
  try {
    readGBufferFrame(path);
    FAIL() << "NaN accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("node0.u"), std::string::npos) << e.what();
  }
}

TEST(GBuffer, MissingFrameIsAnError) {
  std::string dir = test::scratchDir("missing");
  EXPECT_THROW(readGBufferFrame(frameFilePath(dir, 3)), Error);
}

namespace {

// Random values in every AOV channel of `frame`.
void addRandomAovs(GBufferFrame& frame, uint64_t seed) {
  frame.aovs.resize(frame.pixelCount());
  Rng rng(seed);
  for (const auto& c : gbuffer_channels::aovChannels())
    for (float& v : frame.aovs.*c.member) v = rng.uniform() * 20.f - 10.f;
}

// Copies the EXR at `from` to `to` without channel `dropped`, and with a float channel `added`
// of its own when one is named (files another tool could write).
void copyWithoutChannel(const std::string& from, const std::string& to, const std::string& dropped,
                        const std::string& added = "") {
  Imf::InputFile in(from.c_str());
  Imf::Header header = in.header();
  Imath::Box2i dw = header.dataWindow();
  size_t n = static_cast<size_t>(dw.max.x + 1) * (dw.max.y + 1);
  Imf::ChannelList kept;
  Imf::FrameBuffer fb;
  std::vector<std::vector<uint32_t>> storage;
  storage.reserve(64);
  for (auto it = in.header().channels().begin(); it != in.header().channels().end(); ++it) {
    if (dropped == it.name()) continue;
    kept.insert(it.name(), it.channel());
    storage.emplace_back(n);
    fb.insert(it.name(), Imf::Slice(it.channel().type, reinterpret_cast<char*>(storage.back().data()), 4, 4 * (dw.max.x + 1)));
  }
  in.setFrameBuffer(fb);
  in.readPixels(dw.min.y, dw.max.y);
  if (!added.empty()) {
    kept.insert(added, Imf::Channel(Imf::FLOAT));
    storage.emplace_back(n, 0x3F000000u);  // 0.5 everywhere
    fb.insert(added, Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(storage.back().data()), 4, 4 * (dw.max.x + 1)));
  }
  header.channels() = kept;
  Imf::OutputFile out(to.c_str(), header);
  out.setFrameBuffer(fb);
  out.writePixels(dw.max.y + 1);
}

}  // namespace

TEST(GBuffer, AChannelTheReaderDoesNotKnowIsSkippedInEveryCodec) {
  // The pixels are unpacked by channel name (gbuffer_io.cpp, OpenEXRCore): a channel another
  // tool added must neither land in the frame nor shift the channels after it.
  std::string dir = test::scratchDir("extra-channel");
  GBufferFrame original = randomFrame(21, 40, 2, 29);
  for (GBufferCompression compression : {GBufferCompression::None, GBufferCompression::Rle, GBufferCompression::Zip}) {
    writeGBufferFrame(frameFilePath(dir, 0), original, compression);
    copyWithoutChannel(frameFilePath(dir, 0), frameFilePath(dir, 1), "", "node0.extra");  // sorts among slot 0's
    GBufferFrame read = readGBufferFrame(frameFilePath(dir, 1));
    expectNodesBitIdentical(read, original);
    EXPECT_TRUE(bitIdentical(read.sampleX, original.sampleX));
  }
}

TEST(GBuffer, AovChannelsRoundTripAndAFrameWithoutThemStillReads) {
  std::string dir = test::scratchDir("aovs");
  GBufferFrame original = randomFrame(9, 5, 1, 17);
  addRandomAovs(original, 18);
  writeGBufferFrame(frameFilePath(dir, 0), original);
  GBufferFrame plain = randomFrame(9, 5, 1, 19);
  writeGBufferFrame(frameFilePath(dir, 1), plain);

  GBufferFrame read = readGBufferFrame(frameFilePath(dir, 0));
  ASSERT_TRUE(read.aovs.present());
  for (const auto& c : gbuffer_channels::aovChannels())
    EXPECT_TRUE(bitIdentical(read.aovs.*c.member, original.aovs.*c.member)) << c.name;
  EXPECT_TRUE(bitIdentical(read.nodes[0].u, original.nodes[0].u)) << "the node channels are unaffected";
  readGBufferFrame(frameFilePath(dir, 1), read);  // reusing a frame that had AOVs
  EXPECT_FALSE(read.aovs.present()) << "a frame without AOVs reads without them";
  EXPECT_TRUE(bitIdentical(read.nodes[0].v, plain.nodes[0].v));
}

TEST(GBuffer, APartialAovSetIsAnErrorNamingTheMissingChannel) {
  std::string dir = test::scratchDir("partial_aovs");
  GBufferFrame frame = randomFrame(6, 4, 1, 21);
  addRandomAovs(frame, 22);
  writeGBufferFrame(frameFilePath(dir, 0), frame);
  copyWithoutChannel(frameFilePath(dir, 0), frameFilePath(dir, 1), "forward.v");
  try {
    readGBufferFrame(frameFilePath(dir, 1));
    FAIL() << "a frame lacking forward.v but holding the other AOVs was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("forward.v"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(frameFilePath(dir, 1)), std::string::npos) << e.what();
  }
}

TEST(GBuffer, NaNInAnAovChannelIsAnErrorNamingIt) {
  std::string dir = test::scratchDir("aov_nan");
  GBufferFrame frame = randomFrame(6, 4, 1, 23);
  addRandomAovs(frame, 24);
  frame.aovs.motionX[7] = NAN;
  writeGBufferFrame(frameFilePath(dir, 0), frame);
  try {
    readGBufferFrame(frameFilePath(dir, 0));
    FAIL() << "NaN motion accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("forward.u"), std::string::npos) << e.what();
  }
}

TEST(GBuffer, SlotHeapLayout) {
  EXPECT_EQ(reflectionSlot(0), 1u);
  EXPECT_EQ(refractionSlot(0), 2u);
  EXPECT_EQ(parentSlot(reflectionSlot(2)), 2u);
  EXPECT_EQ(parentSlot(refractionSlot(1)), 1u);
  EXPECT_EQ(slotCount(3), 7u);
}

TEST(GBuffer, MirrorMatrixReflectsAcrossThePlane) {
  Vec3 n = normalize(Vec3{0.f, 1.f, 0.f});
  Mat4 m = mirrorMatrix(n, 2.f);  // plane y = 2
  Vec3 p = m.point({1.f, 5.f, -3.f});
  EXPECT_FLOAT_EQ(p.x, 1.f);
  EXPECT_FLOAT_EQ(p.y, -1.f);
  EXPECT_FLOAT_EQ(p.z, -3.f);
  Vec3 q = (m * m).point({0.3f, 0.7f, 0.2f});  // an involution
  EXPECT_NEAR(q.x, 0.3f, 1e-6f);
  EXPECT_NEAR(q.y, 0.7f, 1e-6f);
}

namespace {

// Every channel of two frames, bit for bit (each difference named).
void expectSameBits(const GBufferFrame& a, const GBufferFrame& b) {
  ASSERT_EQ(a.width, b.width);
  ASSERT_EQ(a.height, b.height);
  ASSERT_EQ(a.storedSlots(), b.storedSlots());
  for (auto channel : {&GBufferFrame::r, &GBufferFrame::g, &GBufferFrame::b, &GBufferFrame::sampleX, &GBufferFrame::sampleY})
    EXPECT_TRUE(bitIdentical(a.*channel, b.*channel));
  for (uint32_t s : a.storedSlots()) {
    for (const auto& c : gbuffer_channels::nodeFloatChannels())
      EXPECT_TRUE(bitIdentical(a.nodes[s].*c.member, b.nodes[s].*c.member)) << "node" << s << "." << c.suffix;
    for (const auto& c : gbuffer_channels::nodeUintChannels())
      EXPECT_TRUE(bitIdentical(a.nodes[s].*c.member, b.nodes[s].*c.member)) << "node" << s << "." << c.suffix;
  }
  ASSERT_EQ(a.matrices.size(), b.matrices.size());
  for (size_t i = 0; i < a.matrices.size(); ++i) EXPECT_EQ(a.matrices[i].matrix, b.matrices[i].matrix);
}

// Every node channel of `frame`, the implied ones too, set to values no reader would leave;
// slot 0 is given a weight, which no frame holds.
void fillWithStaleValues(GBufferFrame& frame) {
  frame.nodes[0].weight.assign(frame.pixelCount(), 5.f);
  for (uint32_t s : frame.storedSlots()) {
    for (const auto& c : gbuffer_channels::nodeFloatChannels())
      std::fill((frame.nodes[s].*c.member).begin(), (frame.nodes[s].*c.member).end(), 5.f);
    for (const auto& c : gbuffer_channels::nodeUintChannels())
      std::fill((frame.nodes[s].*c.member).begin(), (frame.nodes[s].*c.member).end(), 9u);
  }
}

}  // namespace

// The reader only resizes the channels it overwrites (no clearing, issue 8) and sets those
// the file implies (slot 0 holds no weight, refraction slots no matrix ids): reading into storage
// that holds another frame's values, of the same size or of another, gives a fresh read's bits.
TEST(GBuffer, ReadingIntoRecycledStorageGivesTheBitsOfAFreshRead) {
  std::string dir = test::scratchDir("recycled_read");
  std::string path = frameFilePath(dir, 0);
  writeGBufferFrame(path, randomFrame(13, 7, 3, 42));  // slot 2 refracts: it references no matrix
  GBufferFrame fresh = readGBufferFrame(path);
  ASSERT_TRUE(fresh.nodes[0].weight.empty());  // slot 0's weight is 1: weightAt
  ASSERT_TRUE(fresh.nodes[2].matrixId.empty() && fresh.nodes[0].matrixId.empty());
  ASSERT_EQ(fresh.nodes[1].matrixId.size(), fresh.pixelCount());
  for (GBufferFrame recycled : {randomFrame(13, 7, 3, 7), randomFrame(20, 9, 7, 8)}) {
    fillWithStaleValues(recycled);
    readGBufferFrame(path, recycled);
    expectSameBits(recycled, fresh);
  }
}

namespace {

// A small rendered sequence of `scene` (glass: reflection and refraction slots) in `dir`.
void renderSmallSequence(const std::string& scene, const std::string& dir, int frames) {
  GBufferRenderSettings settings;
  settings.frames = {0, frames};
  settings.width = 12;
  settings.height = 8;
  renderGBufferSequence(builtinScene(scene), settings, dir);
}

}  // namespace

// DirectorySource reads the next listed frame on another thread while the caller works (issue
// 8); in order and out of order it hands out the bits of reading each frame when asked for.
TEST(GBufferSource, ReadingAheadGivesTheFramesReadOnDemand) {
  std::string dir = test::scratchDir("read_ahead");
  renderSmallSequence("glass", dir, 4);
  DirectorySource ahead(dir), onDemand(dir, false);
  GBufferFrame a, b;
  for (int f : {0, 1, 2, 3, 1, 0, 2}) {
    ahead.read(f, a);
    onDemand.read(f, b);
    expectSameBits(a, b);
  }
  EXPECT_EQ(ahead.framesServedAhead(), 3) << "frames 1, 2, 3 of the first pass come from the read ahead";
  EXPECT_EQ(onDemand.framesServedAhead(), 0);
}

// A frame read ahead that is invalid is no error until it is asked for; then it is the error
// reading it gives, naming the file.
TEST(GBufferSource, AnInvalidFrameReadAheadIsAnErrorOnlyWhenAskedFor) {
  std::string dir = test::scratchDir("read_ahead_invalid");
  renderSmallSequence("checker", dir, 3);
  std::string damaged = frameFilePath(dir, 2);
  fs::resize_file(damaged, fs::file_size(damaged) / 2);
  DirectorySource source(dir);
  GBufferFrame frame;
  EXPECT_NO_THROW(source.read(0, frame));
  EXPECT_NO_THROW(source.read(1, frame));  // frame 2 is now being read ahead, and fails
  try {
    source.read(2, frame);
    ADD_FAILURE() << "the damaged frame was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("frame_000002.exr"), std::string::npos) << e.what();
  }
  DirectorySource abandoned(dir);
  EXPECT_NO_THROW(abandoned.read(1, frame));  // destroyed with the failed read ahead pending
}

// The filter reading a directory gives the same bits whether its source reads ahead or not.
TEST(GBufferSource, TheFilterGivesTheSameBitsWithAndWithoutReadingAhead) {
  std::string dir = test::scratchDir("read_ahead_filter");
  renderSmallSequence("glass", dir, 6);
  auto filtered = [&](bool readAhead) {
    PixelTracingFilter filter(std::make_shared<DirectorySource>(dir, readAhead));
    FilterSettings settings;
    settings.window = 4;
    filter.setSettings(settings);
    filter.commit();
    std::vector<Image> images;
    for (int t0 = 0; t0 < 6; ++t0) images.push_back(filter.execute(t0).color);
    return images;
  };
  std::vector<Image> ahead = filtered(true), onDemand = filtered(false);
  for (size_t i = 0; i < ahead.size(); ++i) EXPECT_TRUE(bitIdentical(ahead[i].rgba, onDemand[i].rgba)) << "output " << i;
}
