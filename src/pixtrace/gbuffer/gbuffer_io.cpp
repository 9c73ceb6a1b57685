#include "pixtrace/gbuffer/gbuffer_io.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfIntAttribute.h>
#include <ImfOutputFile.h>
#include <ImfStringAttribute.h>
#include <nlohmann/json.hpp>
#include <openexr.h>
#include <tbb/parallel_for.h>

#include "pixtrace/core/error.h"
#include "pixtrace/core/exr_attributes.h"
#include "pixtrace/core/files.h"
#include "pixtrace/gbuffer/channels.h"
#include "pixtrace/gbuffer/json_state.h"

namespace pixtrace {

using namespace gbuffer_channels;

namespace {

constexpr const char* kFormatAttribute = "pixtrace.format";
constexpr const char* kFormatName = "pixtrace-gbuffer/2";
constexpr const char* kOlderFormatName = "pixtrace-gbuffer/1";
constexpr int kMaxSide = 16384;

template <typename T>
Imf::Slice sliceOf(std::vector<T>& data, Imf::PixelType type, int width) {
  return Imf::Slice(type, reinterpret_cast<char*>(data.data()), sizeof(T), sizeof(T) * width);
}

// Visits every stored channel of a frame with (name, data vector, must be finite); the one
// place the frame layout is enumerated for both reading and writing.
template <typename Frame, typename Visit>
void forEachChannel(Frame& frame, Visit&& visit) {
  visit("sample.x", frame.sampleX, true);
  visit("sample.y", frame.sampleY, true);
  for (uint32_t s = 0; s < frame.nodes.size(); ++s) {
    if (!frame.hasSlot(s)) continue;
    auto& layer = frame.nodes[s];
    for (const FloatChannel& c : nodeFloatChannels())
      if (storedFor(c.storedIn, s)) visit(nodeChannelName(s, c.suffix), layer.*c.member, c.mustBeFinite);
    for (const UintChannel& c : nodeUintChannels())
      if (storedFor(c.storedIn, s)) visit(nodeChannelName(s, c.suffix), layer.*c.member, false);
  }
  if (frame.aovs.present())
    for (const AovChannel& c : aovChannels()) visit(std::string(c.name), frame.aovs.*c.member, true);
}

std::string slotListText(const std::vector<uint32_t>& slots) {
  std::string text;
  for (uint32_t s : slots) {
    if (!text.empty()) text += ',';
    text += std::to_string(s);
  }
  return text;
}

std::vector<uint32_t> parseSlotList(const std::string& path, const std::string& text, uint32_t slots) {
  std::vector<uint32_t> list;
  size_t start = 0;
  while (start <= text.size()) {
    size_t end = text.find(',', start);
    std::string item = text.substr(start, end == std::string::npos ? std::string::npos : end - start);
    char* rest = nullptr;
    unsigned long value = std::strtoul(item.c_str(), &rest, 10);
    if (item.empty() || *rest != '\0' || value >= slots || (!list.empty() && value <= list.back()))
      throw Error(path, "invalid pixtrace.storedSlots attribute '" + text + "'");
    list.push_back(static_cast<uint32_t>(value));
    if (end == std::string::npos) break;
    start = end + 1;
  }
  if (list.empty() || list.front() != 0) throw Error(path, "pixtrace.storedSlots must start with slot 0");
  return list;
}

Imf::Compression exrCompression(GBufferCompression c) {
  switch (c) {
    case GBufferCompression::None: return Imf::NO_COMPRESSION;
    case GBufferCompression::Rle: return Imf::RLE_COMPRESSION;
    case GBufferCompression::Zips: return Imf::ZIPS_COMPRESSION;
    case GBufferCompression::Zip: return Imf::ZIP_COMPRESSION;
    case GBufferCompression::Piz: return Imf::PIZ_COMPRESSION;
  }
  return Imf::ZIP_COMPRESSION;
}

template <typename T>
constexpr Imf::PixelType pixelTypeOf() {
  if constexpr (std::is_same_v<T, float>) return Imf::FLOAT;
  else return Imf::UINT;
}

nlohmann::json matricesToJson(const std::vector<OpticalMatrix>& matrices) {
  nlohmann::json list = nlohmann::json::array();
  for (const OpticalMatrix& m : matrices)
    list.push_back({{"kind", m.kind == OpticalMatrix::Kind::Mirror ? "mirror" : "system"},
                    {"object", m.objectId},
                    {"matrix", mat4ToJson(m.matrix)}});
  return list;
}

std::vector<OpticalMatrix> matricesFromJson(const std::string& path, const std::string& text) {
  nlohmann::json list = nlohmann::json::parse(text, nullptr, false);
  if (!list.is_array()) throw Error(path, "pixtrace.matrices: expected a JSON array of matrices");
  std::vector<OpticalMatrix> matrices;
  for (size_t i = 0; i < list.size(); ++i) {
    const nlohmann::json& item = list[i];
    std::string where = "pixtrace.matrices[" + std::to_string(i) + "]";
    if (!item.is_object() || !item.contains("kind") || !item.contains("object") || !item.contains("matrix"))
      throw Error(path, where + ": expected {\"kind\", \"object\", \"matrix\"}");
    OpticalMatrix m;
    const nlohmann::json& kind = item["kind"];
    if (kind == "mirror") m.kind = OpticalMatrix::Kind::Mirror;
    else if (kind == "system") m.kind = OpticalMatrix::Kind::System;
    else throw Error(path, where + ".kind: " + kind.dump() + " is neither \"mirror\" nor \"system\"");
    const nlohmann::json& object = item["object"];
    if (!object.is_number_unsigned() || object.get<uint64_t>() > kNone)
      throw Error(path, where + ".object: " + object.dump() + " is not an object index");
    m.objectId = object.get<uint32_t>();
    try {
      m.matrix = mat4FromJson(item["matrix"], where + ".matrix");
    } catch (const Error& e) {
      throw Error(path, e.what());
    }
    matrices.push_back(m);
  }
  return matrices;
}

// The first index of `data` whose key(value) is at least `limit`, or data.size(). Each block
// of values takes the maximum of its keys first, a reduction that vectorises; a frame's
// reader checks 10-20 channels of a million values each.
template <class Key>
size_t firstAtLeast(const std::vector<float>& data, Key&& key, uint32_t limit) {
  constexpr size_t kBlock = 1024;
  for (size_t start = 0; start < data.size(); start += kBlock) {
    const size_t end = std::min(data.size(), start + kBlock);
    uint32_t most = 0;
    for (size_t i = start; i < end; ++i) most = std::max(most, key(data[i]));
    if (most >= limit)
      for (size_t i = start; i < end; ++i)
        if (key(data[i]) >= limit) return i;
  }
  return data.size();
}

void checkFinite(const std::string& path, const std::string& channel, const std::vector<float>& data, int width) {
  // NaN and Inf are the values whose exponent bits are all set.
  const size_t i = firstAtLeast(data, [](float v) { return std::bit_cast<uint32_t>(v) & 0x7F800000u; }, 0x7F800000u);
  if (i < data.size())
    throw Error(path, "channel " + channel + " holds " + (std::isnan(data[i]) ? "NaN" : "Inf") + " at pixel (" +
                          std::to_string(i % width) + ", " + std::to_string(i / width) + ")");
}

}  // namespace

std::string frameFilePath(const std::string& dir, int frame) {
  return (std::filesystem::path(dir) / Manifest::frameFileName(frame)).string();
}

const std::vector<NamedValue<GBufferCompression>>& gbufferCompressionNames() {
  static const std::vector<NamedValue<GBufferCompression>> names = {
      {"none", GBufferCompression::None, "no compression (fastest to read and write, largest)"},
      {"rle", GBufferCompression::Rle, "run-length"},
      {"zips", GBufferCompression::Zips, "zlib per scan line"},
      {"zip", GBufferCompression::Zip, "zlib per 16 scan lines (smallest, slowest)"},
      {"piz", GBufferCompression::Piz, "wavelet"}};
  return names;
}

void writeGBufferFrame(const std::string& path, const GBufferFrame& frame, GBufferCompression compression,
                       double framesPerSecond) {
  writeAtomically(path, [&](const std::string& tmp) {
    Imf::Header header(frame.width, frame.height);
    header.compression() = exrCompression(compression);
    insertStandardExrAttributes(header, framesPerSecond);
    header.insert(kFormatAttribute, Imf::StringAttribute(kFormatName));
    header.insert("pixtrace.slots", Imf::IntAttribute(static_cast<int>(frame.nodes.size())));
    header.insert("pixtrace.storedSlots", Imf::StringAttribute(slotListText(frame.storedSlots())));
    header.insert("pixtrace.matrices", Imf::StringAttribute(matricesToJson(frame.matrices).dump()));
    Imf::FrameBuffer fb;
    auto& mutableFrame = const_cast<GBufferFrame&>(frame);  // Imf slices take char*; we only read.
    forEachChannel(mutableFrame, [&](const std::string& name, auto& data, bool) {
      using T = typename std::decay_t<decltype(data)>::value_type;
      header.channels().insert(name, Imf::Channel(pixelTypeOf<T>()));
      fb.insert(name, sliceOf(data, pixelTypeOf<T>(), frame.width));
    });
    Imf::OutputFile file(tmp.c_str(), header);
    file.setFrameBuffer(fb);
    file.writePixels(frame.height);
  });
}

GBufferFrame readGBufferFrame(const std::string& path) {
  GBufferFrame frame;
  readGBufferFrame(path, frame);
  return frame;
}

namespace {

// True when the frame stores the AOV set, false when it stores none of it; a partial set is an
// error, since a reader could not tell which AOVs the renderer meant to leave out.
bool hasAovChannels(const std::string& path, const Imf::Header& header) {
  const std::vector<AovChannel>& channels = aovChannels();
  size_t found = 0;
  const char* missing = nullptr;
  for (const AovChannel& c : channels) {
    if (header.channels().findChannel(c.name)) ++found;
    else if (!missing) missing = c.name;
  }
  if (found > 0 && missing) throw Error(path, std::string("AOV channel ") + missing + " is missing (the frame has only part of the AOV set)");
  return found == channels.size();
}

// Sizes `frame` like GBufferFrame::allocate, but without clearing what the read overwrites:
// readPixels fills every stored channel and derivePixelColour the colour, so those are only
// resized (nothing at all on a recycled frame of the same size, which is the window's steady
// state). Only the channels the file implies get their value here, the one an absent node has
// (NodeLayer::resize): slot 0 holds no weight, the slots without beam matrices no matrix ids.
void sizeForReading(GBufferFrame& frame, int width, int height, uint32_t slots, const std::vector<uint32_t>& stored,
                    bool aovs) {
  frame.width = width;
  frame.height = height;
  const size_t n = frame.pixelCount();
  // The channels are sized in parallel: a new frame's storage is page-faulted as it is
  // zero-filled, which took 27 ms of a 1280x720 frame's 45 ms read on one thread (issue 8).
  std::vector<std::function<void()>> sizing;
  for (auto* channel : {&frame.sampleX, &frame.sampleY})
    sizing.emplace_back([channel, n] { channel->resize(n); });  // r, g, b: derivePixelColour's
  frame.nodes.resize(slots);
  std::vector<bool> keep(slots, false);
  for (uint32_t s : stored) keep[s] = true;
  for (uint32_t s = 0; s < slots; ++s) {
    NodeLayer& layer = frame.nodes[s];
    if (!keep[s]) {
      layer = NodeLayer{};
      continue;
    }
    NodeLayer absent;
    absent.resize(1, s);
    // An unstored channel takes the absent node's value, or stays empty where the slot holds none.
    auto size = [&](auto& data, const auto& absentData, bool isStored) {
      if (!isStored && absentData.empty()) return data.clear();
      const auto value = isStored ? 0 : absentData[0];
      sizing.emplace_back([&data, n, isStored, value] {
        if (isStored) data.resize(n);
        else data.assign(n, value);
      });
    };
    for (const FloatChannel& c : nodeFloatChannels()) size(layer.*c.member, absent.*c.member, storedFor(c.storedIn, s));
    for (const UintChannel& c : nodeUintChannels()) size(layer.*c.member, absent.*c.member, storedFor(c.storedIn, s));
  }
  frame.matrices.clear();
  if (!aovs) frame.aovs.clear();
  else
    for (const AovChannel& c : aovChannels()) sizing.emplace_back([&frame, &c, n] { (frame.aovs.*c.member).resize(n); });
  tbb::parallel_for(size_t(0), sizing.size(), [&](size_t k) { sizing[k](); });
}

// Reads the header and sizes `frame` for it; every size is checked before allocating.
void allocateFromHeader(const std::string& path, const Imf::Header& header, GBufferFrame& frame, int expectedWidth,
                        int expectedHeight) {
  auto* format = header.findTypedAttribute<Imf::StringAttribute>(kFormatAttribute);
  if (format && format->value() == kOlderFormatName)
    throw Error(path, "written by an older pixtrace (G-buffer format 1); render the sequence again");
  if (!format || format->value() != kFormatName) throw Error(path, "not a pixtrace G-buffer frame (no pixtrace.format attribute)");
  auto* slots = header.findTypedAttribute<Imf::IntAttribute>("pixtrace.slots");
  if (!slots || slots->value() < 1 || slots->value() > static_cast<int>(slotCount(8)))
    throw Error(path, "missing or invalid pixtrace.slots attribute");
  auto* stored = header.findTypedAttribute<Imf::StringAttribute>("pixtrace.storedSlots");
  if (!stored) throw Error(path, "missing pixtrace.storedSlots attribute");
  std::vector<uint32_t> storedSlots = parseSlotList(path, stored->value(), static_cast<uint32_t>(slots->value()));
  Imath::Box2i dw = header.dataWindow();
  if (dw.min.x != 0 || dw.min.y != 0) throw Error(path, "data window must start at (0,0)");
  if (dw.max.x < 0 || dw.max.y < 0 || dw.max.x >= kMaxSide || dw.max.y >= kMaxSide)
    throw Error(path, "data window of " + std::to_string(int64_t(dw.max.x) + 1) + "x" + std::to_string(int64_t(dw.max.y) + 1) +
                          " pixels is outside 1..16384 per side");
  if (expectedWidth > 0 && (dw.max.x + 1 != expectedWidth || dw.max.y + 1 != expectedHeight))
    throw Error(path, "frame is " + std::to_string(dw.max.x + 1) + "x" + std::to_string(dw.max.y + 1) +
                          " but the sequence is " + std::to_string(expectedWidth) + "x" + std::to_string(expectedHeight));
  std::vector<OpticalMatrix> matrices;
  if (auto* m = header.findTypedAttribute<Imf::StringAttribute>("pixtrace.matrices"))
    matrices = matricesFromJson(path, m->value());
  sizeForReading(frame, dw.max.x + 1, dw.max.y + 1, static_cast<uint32_t>(slots->value()), storedSlots,
                 hasAovChannels(path, header));
  frame.matrices = std::move(matrices);
}

// Bytes of OpenEXR's attribute types of a fixed size, or 0 for the others. OpenEXR reads these
// by their type whatever the size field says (TypedAttribute<T>::readValueFrom), so a size
// that differs would put its reading somewhere our check is not (fuzz_gbuffer_frame: a
// lineOrder claiming 256 bytes; OpenEXR went on at the next byte into an "attribute" of 1.69 GB).
int fixedAttributeSize(const std::string& type) {
  static const std::map<std::string, int> sizes = {
      {"box2i", 16},  {"box2f", 16},  {"compression", 1}, {"lineOrder", 1},      {"float", 4},
      {"double", 8},  {"int", 4},     {"v2i", 8},         {"v2f", 8},            {"v2d", 16},
      {"v3i", 12},    {"v3f", 12},    {"v3d", 24},        {"m33f", 36},          {"m33d", 72},
      {"m44f", 64},   {"m44d", 128},  {"chromaticities", 32}, {"envmap", 1},     {"keycode", 28},
      {"timecode", 8}, {"rational", 8}, {"tiledesc", 9},  {"deepImageState", 1}};
  auto it = sizes.find(type);
  return it == sizes.end() ? 0 : it->second;
}

// OpenEXR allocates every header attribute at the size the file claims before reading it, so
// a file of a few bytes can make it allocate 2 GB; each claimed size is checked against the
// bytes the file has first, and against the type's own size where OpenEXR reads by the type.
// Anything else malformed is left to OpenEXR to report.
void checkHeaderAttributeSizes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  uint64_t fileSize = std::filesystem::file_size(path);
  char start[8];
  if (!in.read(start, 8) || std::memcmp(start, "\x76\x2f\x31\x01", 4) != 0) return;
  auto readName = [&](std::string& name) {
    name.clear();
    for (char c; in.get(c) && c != '\0';)
      if (name.size() < 256) name += c;
    return bool(in);
  };
  bool multiPart = (static_cast<unsigned char>(start[5]) & 0x10) != 0;  // version flag 0x1000: a list of headers
  std::string name, type;
  bool headerEmpty = true;
  for (int attribute = 0; attribute < 100000; ++attribute) {
    if (!readName(name)) return;
    if (name.empty()) {  // the end of one header; the end of the list after an empty one
      if (!multiPart || headerEmpty) return;
      headerEmpty = true;
      continue;
    }
    headerEmpty = false;
    if (!readName(type)) return;
    unsigned char sizeBytes[4];
    if (!in.read(reinterpret_cast<char*>(sizeBytes), 4)) return;
    int32_t size = int32_t(uint32_t(sizeBytes[0]) | uint32_t(sizeBytes[1]) << 8 | uint32_t(sizeBytes[2]) << 16 |
                           uint32_t(sizeBytes[3]) << 24);
    uint64_t left = fileSize - std::min<uint64_t>(fileSize, static_cast<uint64_t>(in.tellg()));
    if (size < 0 || static_cast<uint64_t>(size) > left)
      throw Error(path, "header attribute " + name + " claims " + std::to_string(size) + " bytes but the file has " +
                            std::to_string(left) + " left (truncated or corrupt)");
    if (int fixed = fixedAttributeSize(type); fixed > 0 && size != fixed)
      throw Error(path, "header attribute " + name + " of type " + type + " claims " + std::to_string(size) +
                            " bytes; the type has " + std::to_string(fixed) + " (corrupt)");
    if (type == "preview") {
      // Read as width, height and 4 bytes per pixel, whatever the size says.
      unsigned char extent[8] = {};
      if (size >= 8 && !in.read(reinterpret_cast<char*>(extent), 8)) return;
      auto le32 = [&](int at) {
        return uint64_t(extent[at]) | uint64_t(extent[at + 1]) << 8 | uint64_t(extent[at + 2]) << 16 | uint64_t(extent[at + 3]) << 24;
      };
      uint64_t pixels = le32(0) * le32(4);  // below 2^64: each side is below 2^32
      if (size < 8 || (size - 8) % 4 != 0 || pixels != static_cast<uint64_t>(size - 8) / 4)
        throw Error(path, "header attribute " + name + ": a preview of " + std::to_string(le32(0)) + "x" +
                              std::to_string(le32(4)) + " pixels in " + std::to_string(size) + " bytes (corrupt)");
      in.seekg(size - 8, std::ios::cur);
      continue;
    }
    if (type == "chlist") {
      // OpenEXR reads a channel list entry by entry up to its empty name, whatever the size
      // field says; follow it there, or the next "attribute" it reads is not the one checked.
      std::streamoff end = static_cast<std::streamoff>(in.tellg()) + size;
      for (std::string channel; readName(channel) && !channel.empty();) in.seekg(16, std::ios::cur);  // type, linear, reserved, sampling
      if (!in || static_cast<std::streamoff>(in.tellg()) != end)
        throw Error(path, "header attribute " + name + ": its channel list does not end where its size says (corrupt)");
      continue;
    }
    in.seekg(size, std::ios::cur);
  }
}

// OpenEXRCore's messages for the current thread's read: the library calls the handler
// before it returns the code, so the Error can say what OpenEXR found.
thread_local std::string exrCoreMessage;

void keepExrCoreMessage(exr_const_context_t, exr_result_t, const char* message) {
  try {
    exrCoreMessage = message ? message : "";
  } catch (...) {  // nothing may unwind through OpenEXRCore's C frames
  }
}

// Throws the Error of a failed OpenEXRCore call on `path`.
void checkExrCore(const std::string& path, exr_result_t result) {
  if (result == EXR_ERR_SUCCESS) return;
  std::string what = exrCoreMessage.empty() ? exr_get_error_code_as_string(result) : exrCoreMessage;
  exrCoreMessage.clear();
  throw Error(path, "truncated or corrupt G-buffer frame (" + what + ")");
}

// One OpenEXRCore read context, finished however the read ends.
struct ExrCoreFile {
  exr_context_t context = nullptr;
  ExrCoreFile(const std::string& path) {
    exr_context_initializer_t init = EXR_DEFAULT_CONTEXT_INITIALIZER;
    init.error_handler_fn = keepExrCoreMessage;
    checkExrCore(path, exr_start_read(&context, path.c_str(), &init));
  }
  ~ExrCoreFile() { exr_finish(&context); }
  ExrCoreFile(const ExrCoreFile&) = delete;
  ExrCoreFile& operator=(const ExrCoreFile&) = delete;
};

// One thread's decode pipeline, destroyed however its chunks end.
struct ExrCoreDecoder {
  exr_const_context_t context;
  exr_decode_pipeline_t pipeline = EXR_DECODE_PIPELINE_INITIALIZER;
  bool initialised = false;
  explicit ExrCoreDecoder(exr_const_context_t c) : context(c) {}
  ~ExrCoreDecoder() {
    if (initialised) exr_decoding_destroy(context, &pipeline);
  }
  ExrCoreDecoder(const ExrCoreDecoder&) = delete;
  ExrCoreDecoder& operator=(const ExrCoreDecoder&) = delete;
};

// The C library numbers the pixel types as the C++ one does, so pixelTypeOf serves both.
static_assert(static_cast<int>(Imf::UINT) == EXR_PIXEL_UINT && static_cast<int>(Imf::FLOAT) == EXR_PIXEL_FLOAT);

// Where one channel of the frame goes: a whole image of 4-byte values, row-major.
struct ChannelTarget {
  uint8_t* data;
  exr_pixel_type_t type;
};

// Whether OpenEXRCore reads this file's pixels: scan lines in one of the codecs pixtrace
// writes, every channel at full resolution. Anything else is left to Imf::InputFile.
bool coreReadsPixels(const Imf::Header& header) {
  if (header.hasTileDescription()) return false;
  switch (header.compression()) {
    case Imf::NO_COMPRESSION:
    case Imf::RLE_COMPRESSION:
    case Imf::ZIPS_COMPRESSION:
    case Imf::ZIP_COMPRESSION:
    case Imf::PIZ_COMPRESSION: break;
    default: return false;
  }
  for (auto c = header.channels().begin(); c != header.channels().end(); ++c)
    if (c.channel().xSampling != 1 || c.channel().ySampling != 1) return false;
  return true;
}

// Reads the scan lines of `path` into `targets` (by channel name; channels not listed are
// skipped) with OpenEXRCore, chunks in parallel. Imf::InputFile converts every value byte by
// byte from the file's order; OpenEXRCore copies whole lines: a 1280x720 frame read 7x faster
// (bench_gbuffer_io, docs/RESULTS.md).
void readPixelsWithCore(const std::string& path, int width, int height,
                        const std::map<std::string, ChannelTarget>& targets) {
  ExrCoreFile file(path);
  int32_t linesPerChunk = 0, chunks = 0;
  checkExrCore(path, exr_get_scanlines_per_chunk(file.context, 0, &linesPerChunk));
  checkExrCore(path, exr_get_chunk_count(file.context, 0, &chunks));
  if (linesPerChunk < 1 || static_cast<int64_t>(chunks) * linesPerChunk < height)
    throw Error(path, "truncated or corrupt G-buffer frame (its chunks do not cover its scan lines)");
  const size_t rowBytes = static_cast<size_t>(width) * 4;
  tbb::parallel_for(tbb::blocked_range<int>(0, chunks, 8), [&](const tbb::blocked_range<int>& range) {
    exrCoreMessage.clear();  // a message this thread kept from an earlier file is not this one's
    ExrCoreDecoder decoder(file.context);
    exr_decode_pipeline_t& pipe = decoder.pipeline;
    for (int chunk = range.begin(); chunk != range.end(); ++chunk) {
      const int y = chunk * linesPerChunk;
      if (y >= height) break;
      exr_chunk_info_t info;
      checkExrCore(path, exr_read_scanline_chunk_info(file.context, 0, y, &info));
      auto corruptChunk = [&](const std::string& what) {
        return Error(path, "truncated or corrupt G-buffer frame (chunk at line " + std::to_string(y) + " " + what + ")");
      };
      if (info.start_y != y || info.width != width || info.height < 1 || info.start_y + info.height > height)
        throw corruptChunk("does not fit the image");
      // OpenEXRCore 3.1 would take such a chunk and unpack a buffer nothing filled.
      if (info.packed_size == 0 || (info.compression == EXR_COMPRESSION_NONE && info.packed_size != info.unpacked_size))
        throw corruptChunk("holds " + std::to_string(info.packed_size) + " bytes where " +
                           std::to_string(info.unpacked_size) + " are expected");
      if (!decoder.initialised) {
        checkExrCore(path, exr_decoding_initialize(file.context, 0, &info, &pipe));
        decoder.initialised = true;
      } else {
        checkExrCore(path, exr_decoding_update(file.context, 0, &info, &pipe));
      }
      size_t filled = 0;
      for (int16_t c = 0; c < pipe.channel_count; ++c) {
        exr_coding_channel_info_t& channel = pipe.channels[c];
        auto target = targets.find(channel.channel_name);
        if (target == targets.end() || channel.data_type != target->second.type || channel.bytes_per_element != 4) {
          channel.decode_to_ptr = nullptr;  // not one the frame reads: skipped
          continue;
        }
        ++filled;
        channel.decode_to_ptr = target->second.data + static_cast<size_t>(info.start_y) * rowBytes;
        channel.user_pixel_stride = 4;
        channel.user_line_stride = static_cast<int32_t>(rowBytes);
        channel.user_bytes_per_element = 4;
        channel.user_data_type = channel.data_type;
      }
      // Every channel the header promised (and Imf checked) must be in the file the chunks come
      // from: it is opened a second time, and could have been replaced in between.
      if (filled != targets.size())
        throw corruptChunk("lacks channels its header listed");
      checkExrCore(path, exr_decoding_choose_default_routines(file.context, 0, &pipe));
      checkExrCore(path, exr_decoding_run(file.context, 0, &pipe));
    }
  });
}

// Runs `checks` in parallel (a frame's reader checks 10-20 channels of a million values) and
// throws the error of the first that failed in list order: the same one for any thread count.
void runChecks(const std::vector<std::function<void()>>& checks) {
  std::vector<std::exception_ptr> errors(checks.size());
  tbb::parallel_for(size_t(0), checks.size(), [&](size_t k) {
    try {
      checks[k]();
    } catch (...) {
      errors[k] = std::current_exception();
    }
  });
  for (const std::exception_ptr& error : errors)
    if (error) std::rethrow_exception(error);
}

void checkSampleOffsets(const std::string& path, const GBufferFrame& frame) {
  for (const auto* channel : {&frame.sampleX, &frame.sampleY})
    // As unsigned bits the floats in [0, 1) lie below 1's, and every negative one and NaN above
    // (-0, which is >= 0, counts as 0).
    if (size_t i = firstAtLeast(
            *channel, [](float v) { return std::bit_cast<uint32_t>(v) == 0x80000000u ? 0u : std::bit_cast<uint32_t>(v); },
            std::bit_cast<uint32_t>(1.f));
        i < channel->size())
      throw Error(path, std::string("channel ") + (channel == &frame.sampleX ? "sample.x" : "sample.y") + " holds " +
                            std::to_string((*channel)[i]) + " at pixel (" + std::to_string(i % frame.width) + ", " +
                            std::to_string(i / frame.width) + "); sample offsets lie in [0, 1)");
}

}  // namespace

void readGBufferFrame(const std::string& path, GBufferFrame& frame, int expectedWidth, int expectedHeight) {
  if (!std::filesystem::exists(path)) throw Error(path, "G-buffer frame is missing");
  // OpenEXR sizes its line-offset tables from the header before any check of ours can run;
  // its own limit makes a header claiming 2^30 lines fail there instead of allocating for it.
  static const bool limited = (Imf::Header::setMaxImageSize(kMaxSide, kMaxSide), Imf::Header::setMaxTileSize(kMaxSide, kMaxSide), true);
  (void)limited;
  checkHeaderAttributeSizes(path);
  try {
    Imf::InputFile file(path.c_str());
    const Imf::Header& header = file.header();
    // Before allocating: a header can claim 16384 x 16384 pixels in a file of a few bytes.
    if (!file.isComplete()) throw Error(path, "G-buffer frame is truncated (incomplete pixel data)");
    allocateFromHeader(path, header, frame, expectedWidth, expectedHeight);
    Imf::FrameBuffer fb;
    std::map<std::string, ChannelTarget> targets;
    forEachChannel(frame, [&](const std::string& name, auto& data, bool) {
      using T = typename std::decay_t<decltype(data)>::value_type;
      const Imf::Channel* channel = header.channels().findChannel(name);
      if (!channel) throw Error(path, "required channel " + name + " is missing");
      if (channel->type != pixelTypeOf<T>()) throw Error(path, "channel " + name + " has the wrong pixel type");
      fb.insert(name, sliceOf(data, pixelTypeOf<T>(), frame.width));
      targets[name] = {reinterpret_cast<uint8_t*>(data.data()), static_cast<exr_pixel_type_t>(pixelTypeOf<T>())};
    });
    if (coreReadsPixels(header)) {
      readPixelsWithCore(path, frame.width, frame.height, targets);
    } else {
      file.setFrameBuffer(fb);
      file.readPixels(0, frame.height - 1);
    }
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    throw Error(path, std::string("truncated or corrupt G-buffer frame (") + e.what() + ")");
  }
  std::vector<std::function<void()>> checks;
  forEachChannel(frame, [&](const std::string& name, auto& data, bool mustBeFinite) {
    if constexpr (std::is_same_v<typename std::decay_t<decltype(data)>::value_type, float>)
      if (mustBeFinite)
        checks.emplace_back([&path, name, &data, width = frame.width] { checkFinite(path, name, data, width); });
  });
  checks.emplace_back([&] { checkSampleOffsets(path, frame); });
  runChecks(checks);
  frame.derivePixelColour();
}

Image pixelColourImage(const GBufferFrame& frame) {
  Image image(frame.width, frame.height);
  for (size_t i = 0; i < frame.pixelCount(); ++i) {
    const Vec3 colour = frame.pixelColour(i);
    image.rgba[4 * i + 0] = colour.x;
    image.rgba[4 * i + 1] = colour.y;
    image.rgba[4 * i + 2] = colour.z;
    image.rgba[4 * i + 3] = 1;
  }
  return image;
}

Image readFrameImage(const std::string& path) {
  bool gbuffer = false;
  if (std::filesystem::path(path).extension() == ".exr" && std::filesystem::exists(path)) {
    try {
      Imf::InputFile file(path.c_str());
      gbuffer = file.header().findTypedAttribute<Imf::StringAttribute>(kFormatAttribute) != nullptr;
    } catch (const std::exception&) {
      // not readable as EXR: readImage names the problem
    }
  }
  return gbuffer ? pixelColourImage(readGBufferFrame(path)) : readImage(path);
}

}  // namespace pixtrace
