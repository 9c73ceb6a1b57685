#include "pixtrace/gbuffer/gbuffer_io.h"

#include <cmath>
#include <filesystem>

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfIntAttribute.h>
#include <ImfOutputFile.h>
#include <ImfStringAttribute.h>
#include <nlohmann/json.hpp>

#include "pixtrace/core/error.h"
#include "pixtrace/core/files.h"
#include "pixtrace/gbuffer/channels.h"
#include "pixtrace/gbuffer/json_state.h"

namespace pixtrace {

using namespace gbuffer_channels;

namespace {

constexpr const char* kFormatAttribute = "pixtrace.format";
constexpr const char* kFormatName = "pixtrace-gbuffer/1";

template <typename T>
Imf::Slice sliceOf(std::vector<T>& data, Imf::PixelType type, int width) {
  return Imf::Slice(type, reinterpret_cast<char*>(data.data()), sizeof(T), sizeof(T) * width);
}

// Visits every channel of a frame with (name, pixel type, data vector); the one place
// the frame layout is enumerated for both reading and writing.
template <typename Frame, typename Visit>
void forEachChannel(Frame& frame, Visit&& visit) {
  visit("R", frame.r, true);
  visit("G", frame.g, true);
  visit("B", frame.b, true);
  visit("A", frame.a, true);
  visit("sample.x", frame.sampleX, true);
  visit("sample.y", frame.sampleY, true);
  for (size_t s = 0; s < frame.nodes.size(); ++s) {
    auto& layer = frame.nodes[s];
    for (const FloatChannel& c : nodeFloatChannels()) visit(nodeChannelName(s, c.suffix), layer.*c.member, c.mustBeFinite);
    for (const UintChannel& c : nodeUintChannels()) visit(nodeChannelName(s, c.suffix), layer.*c.member, false);
  }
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

std::vector<OpticalMatrix> matricesFromJson(const nlohmann::json& list) {
  std::vector<OpticalMatrix> matrices;
  for (const auto& item : list) {
    OpticalMatrix m;
    m.kind = item.at("kind").get<std::string>() == "mirror" ? OpticalMatrix::Kind::Mirror : OpticalMatrix::Kind::System;
    m.objectId = item.at("object").get<uint32_t>();
    m.matrix = mat4FromJson(item.at("matrix"));
    matrices.push_back(m);
  }
  return matrices;
}

void checkFinite(const std::string& path, const std::string& channel, const std::vector<float>& data, int width) {
  for (size_t i = 0; i < data.size(); ++i)
    if (!std::isfinite(data[i]))
      throw Error(path, "channel " + channel + " holds " + (std::isnan(data[i]) ? "NaN" : "Inf") + " at pixel (" +
                            std::to_string(i % width) + ", " + std::to_string(i / width) + ")");
}

}  // namespace

std::string frameFilePath(const std::string& dir, int frame) {
  return (std::filesystem::path(dir) / Manifest::frameFileName(frame)).string();
}

GBufferCompression parseGBufferCompression(const std::string& name) {
  if (name == "zip") return GBufferCompression::Zip;
  if (name == "none") return GBufferCompression::None;
  throw Error("unknown compression '" + name + "' (expected zip or none)");
}

void writeGBufferFrame(const std::string& path, const GBufferFrame& frame, GBufferCompression compression) {
  writeAtomically(path, [&](const std::string& tmp) {
    Imf::Header header(frame.width, frame.height);
    header.compression() = compression == GBufferCompression::Zip ? Imf::ZIP_COMPRESSION : Imf::NO_COMPRESSION;
    header.insert(kFormatAttribute, Imf::StringAttribute(kFormatName));
    header.insert("pixtrace.slots", Imf::IntAttribute(static_cast<int>(frame.nodes.size())));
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
  if (!std::filesystem::exists(path)) throw Error(path, "G-buffer frame is missing");
  GBufferFrame frame;
  try {
    Imf::InputFile file(path.c_str());
    const Imf::Header& header = file.header();
    auto* format = header.findTypedAttribute<Imf::StringAttribute>(kFormatAttribute);
    if (!format || format->value() != kFormatName) throw Error(path, "not a pixtrace G-buffer frame (no pixtrace.format attribute)");
    auto* slots = header.findTypedAttribute<Imf::IntAttribute>("pixtrace.slots");
    if (!slots || slots->value() < 1 || slots->value() > 64) throw Error(path, "missing or invalid pixtrace.slots attribute");
    Imath::Box2i dw = header.dataWindow();
    if (dw.min.x != 0 || dw.min.y != 0) throw Error(path, "data window must start at (0,0)");
    frame.allocate(dw.max.x + 1, dw.max.y + 1, static_cast<uint32_t>(slots->value()));
    if (auto* m = header.findTypedAttribute<Imf::StringAttribute>("pixtrace.matrices"))
      frame.matrices = matricesFromJson(nlohmann::json::parse(m->value()));
    Imf::FrameBuffer fb;
    forEachChannel(frame, [&](const std::string& name, auto& data, bool) {
      using T = typename std::decay_t<decltype(data)>::value_type;
      const Imf::Channel* channel = header.channels().findChannel(name);
      if (!channel) throw Error(path, "required channel " + name + " is missing");
      if (channel->type != pixelTypeOf<T>()) throw Error(path, "channel " + name + " has the wrong pixel type");
      fb.insert(name, sliceOf(data, pixelTypeOf<T>(), frame.width));
    });
    file.setFrameBuffer(fb);
    if (!file.isComplete()) throw Error(path, "G-buffer frame is truncated (incomplete pixel data)");
    file.readPixels(0, frame.height - 1);
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    throw Error(path, std::string("truncated or corrupt G-buffer frame (") + e.what() + ")");
  }
  forEachChannel(frame, [&](const std::string& name, auto& data, bool mustBeFinite) {
    if constexpr (std::is_same_v<typename std::decay_t<decltype(data)>::value_type, float>)
      if (mustBeFinite) checkFinite(path, name, data, frame.width);
  });
  return frame;
}

}  // namespace pixtrace
