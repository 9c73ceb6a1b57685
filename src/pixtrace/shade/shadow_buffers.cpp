#include "pixtrace/shade/shadow_buffers.h"

#include <cstdio>
#include <filesystem>

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfOutputFile.h>
#include <ImfStringAttribute.h>
#include <nlohmann/json.hpp>

#include "pixtrace/core/error.h"
#include "pixtrace/core/files.h"

namespace pixtrace {

namespace {

std::string channelName(size_t light, size_t view) {
  return "light" + std::to_string(light) + ".view" + std::to_string(view) + ".Z";
}

// Per light, per view: the projection the depths were taken with.
nlohmann::json describe(const std::vector<ShadowMap>& maps) {
  nlohmann::json lights = nlohmann::json::array();
  for (const ShadowMap& map : maps) {
    nlohmann::json views = nlohmann::json::array();
    for (const ShadowMap::View& v : map.views())
      views.push_back({{"worldToLight", v.worldToLight.m}, {"orthographic", v.orthographic}, {"halfExtent", v.halfExtent}});
    lights.push_back(views);
  }
  return lights;
}

}  // namespace

int autoShadowMapSize(int width, int height) {
  int size = 512;
  while (size < 4 * std::max(width, height) && size < 2048) size *= 2;
  return size;
}

std::string shadowBufferFileName(int frame) { return sequenceFileName(frame, "exr", "shadows"); }

std::vector<ShadowMap> buildShadowMaps(const Scene& scene, const FrameState& state, int size,
                                       std::vector<ShadowMap> storage) {
  std::vector<std::vector<Vec3>> positions;
  for (uint32_t o = 0; o < scene.objects.size(); ++o) positions.push_back(scene.objectPositions(o, state.time));
  std::vector<ShadowMap> maps;
  for (size_t l = 0; l < state.lights.size(); ++l)
    maps.emplace_back(scene, state, positions, state.lights[l], size, l < storage.size() ? &storage[l] : nullptr);
  return maps;
}

void writeShadowBuffers(const std::string& path, const std::vector<ShadowMap>& maps) {
  int size = maps.empty() ? 1 : maps.front().size();
  writeAtomically(path, [&](const std::string& tmp) {
    Imf::Header header(size, size);
    header.compression() = Imf::ZIP_COMPRESSION;
    header.insert("pixtrace.shadowViews", Imf::StringAttribute(describe(maps).dump()));
    Imf::FrameBuffer fb;
    for (size_t l = 0; l < maps.size(); ++l)
      for (size_t v = 0; v < maps[l].views().size(); ++v) {
        const std::vector<float>& depth = maps[l].views()[v].depth;
        header.channels().insert(channelName(l, v), Imf::Channel(Imf::FLOAT));
        fb.insert(channelName(l, v), Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(const_cast<float*>(depth.data())),
                                                sizeof(float), sizeof(float) * size));
      }
    Imf::OutputFile file(tmp.c_str(), header);
    file.setFrameBuffer(fb);
    file.writePixels(size);
  });
}

std::vector<ShadowMap> readShadowBuffers(const std::string& path, const std::vector<LightState>& lights, int size) {
  if (!std::filesystem::exists(path)) throw Error(path, "shadow buffer is missing");
  try {
    Imf::InputFile file(path.c_str());
    const Imf::Header& header = file.header();
    Imath::Box2i dw = header.dataWindow();
    int width = dw.max.x - dw.min.x + 1, height = dw.max.y - dw.min.y + 1;
    if (width != size || height != size)
      throw Error(path, "shadow buffer is " + std::to_string(width) + "x" + std::to_string(height) +
                            " but the manifest says " + std::to_string(size) + "x" + std::to_string(size));
    auto* views = header.findTypedAttribute<Imf::StringAttribute>("pixtrace.shadowViews");
    if (!views) throw Error(path, "no pixtrace.shadowViews attribute: not a pixtrace shadow buffer");
    nlohmann::json description = nlohmann::json::parse(views->value());
    if (description.size() != lights.size())
      throw Error(path, "holds " + std::to_string(description.size()) + " lights' maps but the frame has " +
                            std::to_string(lights.size()) + " lights");
    std::vector<std::vector<ShadowMap::View>> perLight(lights.size());
    Imf::FrameBuffer fb;
    for (size_t l = 0; l < lights.size(); ++l) {
      for (const auto& v : description[l]) {
        ShadowMap::View view;
        for (int k = 0; k < 16; ++k) view.worldToLight.m[k] = v.at("worldToLight").at(k).get<float>();
        view.orthographic = v.at("orthographic").get<bool>();
        view.halfExtent = v.at("halfExtent").get<float>();
        view.depth.resize(static_cast<size_t>(size) * size);
        perLight[l].push_back(std::move(view));
      }
      for (size_t v = 0; v < perLight[l].size(); ++v) {
        if (!header.channels().findChannel(channelName(l, v))) throw Error(path, "channel " + channelName(l, v) + " is missing");
        fb.insert(channelName(l, v), Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(perLight[l][v].depth.data()),
                                                sizeof(float), sizeof(float) * size));
      }
    }
    file.setFrameBuffer(fb);
    if (!file.isComplete()) throw Error(path, "shadow buffer is truncated");
    file.readPixels(dw.min.y, dw.max.y);
    std::vector<ShadowMap> maps;
    for (size_t l = 0; l < lights.size(); ++l) maps.emplace_back(lights[l], size, std::move(perLight[l]));
    return maps;
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    throw Error(path, std::string("truncated or corrupt shadow buffer (") + e.what() + ")");
  }
}

}  // namespace pixtrace
