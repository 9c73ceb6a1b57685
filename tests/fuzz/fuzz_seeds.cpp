// Writes the seed corpora of the fuzz targets from pixtrace's own output, so that no large
// binary is committed: a tiny rendered G-buffer sequence (its frames, its manifest and
// geometry), every built-in scene as JSON, and the glTF files of data/gltf with their
// embedded images shrunk to a few pixels.
// Usage: fuzz_seeds CORPUS_DIR (creates CORPUS_DIR/<target>/ for each target).
//        fuzz_seeds --tiny-images DIR   shrinks the images of every .glb in DIR in place (a
//                                       corpus grown from older seeds; then merge it again).
#include <algorithm>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>
#include <stb_image.h>
#include <stb_image_write.h>

#include "pixtrace/core/error.h"
#include "pixtrace/core/files.h"
#include "pixtrace/pipeline/sequence.h"
#include "pixtrace/scene/meshgen.h"
#include "pixtrace/scene/scene_io.h"

namespace fs = std::filesystem;
using namespace pixtrace;

namespace {

// Seeds beyond this size make every mutation slow; scenes with huge meshes are left out.
constexpr size_t kMaxSeedBytes = 64 * 1024;

void writeSeed(const fs::path& file, const std::string& bytes) {
  if (bytes.size() > kMaxSeedBytes) return;
  fs::create_directories(file.parent_path());
  std::ofstream(file, std::ios::binary) << bytes;
}

// A small sequence of a scene: frames, manifest.json + NUL + geometry.bin.
void sequenceSeeds(const std::string& sceneName, const fs::path& corpus, const fs::path& scratch) {
  Scene scene = builtinScene(sceneName);
  GBufferRenderSettings settings;
  settings.frames = {0, 2};
  settings.width = 8;
  settings.height = 6;
  fs::path dir = scratch / sceneName;
  fs::remove_all(dir);
  fs::create_directories(dir);
  renderGBufferSequence(scene, settings, dir.string());
  for (int f = settings.frames.begin; f < settings.frames.end; ++f)
    writeSeed(corpus / "fuzz_gbuffer_frame" / (sceneName + "_" + std::to_string(f) + ".exr"),
              readTextFile(frameFilePath(dir.string(), f)));
  EncodedManifest encoded = encodeManifest(readManifest(dir.string()));
  writeSeed(corpus / "fuzz_manifest" / (sceneName + ".bin"), encoded.json + std::string(1, '\0') + encoded.geometry);
}

constexpr int kSeedImageSide = 4;

uint32_t readLe32(const std::string& bytes, size_t at) {
  uint32_t v = 0;
  for (int i = 3; i >= 0; --i) v = v << 8 | static_cast<unsigned char>(bytes[at + i]);
  return v;
}

void appendLe32(std::string& bytes, uint32_t v) {
  for (int i = 0; i < 4; ++i) bytes += static_cast<char>(v >> (8 * i) & 0xFF);
}

// The image scaled (nearest) to at most kSeedImageSide pixels per side, as PNG; empty when
// stb cannot decode it.
std::string tinyPng(const std::string& encoded) {
  int w = 0, h = 0, n = 0;
  unsigned char* pixels = stbi_load_from_memory(reinterpret_cast<const unsigned char*>(encoded.data()),
                                                static_cast<int>(encoded.size()), &w, &h, &n, 0);
  if (!pixels) return {};
  int tw = std::min(w, kSeedImageSide), th = std::min(h, kSeedImageSide);
  std::vector<unsigned char> tiny(static_cast<size_t>(tw) * th * n);
  for (int y = 0; y < th; ++y)
    for (int x = 0; x < tw; ++x)
      std::memcpy(&tiny[(static_cast<size_t>(y) * tw + x) * n],
                  &pixels[(static_cast<size_t>(y * h / th) * w + x * w / tw) * n], n);
  stbi_image_free(pixels);
  std::string png;
  stbi_write_png_to_func([](void* out, void* data, int size) { static_cast<std::string*>(out)->append(static_cast<char*>(data), size); },
                         &png, tw, th, n, tiny.data(), tw * n);
  return png;
}

// A .glb whose embedded images (a 1024x1024 JPEG in MorphPrimitivesTest) are decoded at every
// execution: 0.11 s of the fuzz build's 0.12 s per run, in a third-party decoder that is not
// instrumented. The seed keeps every image, as a PNG of at most 4x4 pixels, and the binary
// chunk is rebuilt without the old bytes; everything else is unchanged. A file that is not a
// two-chunk .glb with images in its own buffer is returned as it is.
std::string withTinyImages(const std::string& glb) {
  if (glb.size() < 28 || glb.compare(0, 4, "glTF") != 0) return glb;
  size_t jsonLength = readLe32(glb, 12), binAt = 20 + jsonLength;
  if (glb.compare(16, 4, "JSON") != 0 || binAt + 8 > glb.size() || glb.compare(binAt + 4, 4, std::string("BIN\0", 4)) != 0)
    return glb;
  std::string bin = glb.substr(binAt + 8, readLe32(glb, binAt));
  nlohmann::json json = nlohmann::json::parse(glb.substr(20, jsonLength), nullptr, false);
  if (!json.is_object() || !json.contains("images") || !json.contains("bufferViews")) return glb;
  nlohmann::json& views = json["bufferViews"];
  std::vector<std::string> viewBytes;
  for (const nlohmann::json& view : views) {
    size_t offset = view.value("byteOffset", size_t(0)), length = view.value("byteLength", size_t(0));
    if (view.value("buffer", 0) != 0 || offset + length > bin.size()) return glb;
    viewBytes.push_back(bin.substr(offset, length));
  }
  for (nlohmann::json& image : json["images"]) {
    if (!image.contains("bufferView") || !image["bufferView"].is_number_unsigned()) continue;
    size_t view = image["bufferView"].get<size_t>();
    if (view >= viewBytes.size()) return glb;
    std::string png = tinyPng(viewBytes[view]);
    if (png.empty()) continue;
    viewBytes[view] = png;
    image["mimeType"] = "image/png";
  }
  std::string newBin;
  for (size_t v = 0; v < viewBytes.size(); ++v) {
    newBin.resize((newBin.size() + 3) / 4 * 4, '\0');  // every accessor's component stays aligned
    views[v]["byteOffset"] = newBin.size();
    views[v]["byteLength"] = viewBytes[v].size();
    newBin += viewBytes[v];
  }
  newBin.resize((newBin.size() + 3) / 4 * 4, '\0');
  json["buffers"][0]["byteLength"] = newBin.size();
  std::string text = json.dump();
  text.resize((text.size() + 3) / 4 * 4, ' ');
  std::string out = "glTF";
  appendLe32(out, 2);
  appendLe32(out, static_cast<uint32_t>(12 + 8 + text.size() + 8 + newBin.size()));
  appendLe32(out, static_cast<uint32_t>(text.size()));
  out += "JSON" + text;
  appendLe32(out, static_cast<uint32_t>(newBin.size()));
  out += std::string("BIN\0", 4) + newBin;
  return out;
}

// Rewrites each two-chunk .glb in `dir` with tiny images; returns how many changed.
int shrinkImagesIn(const fs::path& dir) {
  int changed = 0;
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (!entry.is_regular_file()) continue;
    std::string bytes = readTextFile(entry.path().string());
    std::string tiny = withTinyImages(bytes);
    if (tiny == bytes) continue;
    std::ofstream(entry.path(), std::ios::binary | std::ios::trunc) << tiny;
    ++changed;
  }
  return changed;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc == 3 && std::string(argv[1]) == "--tiny-images") {
    std::printf("fuzz_seeds: %d inputs rewritten with tiny images\n", shrinkImagesIn(argv[2]));
    return 0;
  }
  if (argc != 2) {
    std::fprintf(stderr, "usage: fuzz_seeds CORPUS_DIR | fuzz_seeds --tiny-images DIR\n");
    return 2;
  }
  fs::path corpus = argv[1];
  fs::path scratch = corpus / ".scratch";
  try {
    for (const char* name : {"checker", "mirror", "glass", "wave-flag"}) sequenceSeeds(name, corpus, scratch);
    for (const BuiltinSceneInfo& info : builtinScenes()) {
      if (info.name.rfind("complexity", 0) == 0) continue;  // the same scene as complexity-1k
      Scene scene = builtinScene(info.name);
      // Whole, where the meshes are small; and with every mesh a generated box, so that the
      // materials, motions, deformers and lights of the large scenes are seeds too.
      writeSeed(corpus / "fuzz_scene_json" / (info.name + ".json"), sceneToJson(scene).dump());
      nlohmann::json light = sceneToJson(scene, false);
      light["meshes"] = nlohmann::json::array();
      for (const Mesh& m : scene.meshes) light["meshes"].push_back({{"name", m.name}, {"generator", "box"}});
      writeSeed(corpus / "fuzz_scene_json" / (info.name + "-boxes.json"), light.dump());
    }
    for (const auto& entry : fs::recursive_directory_iterator(fs::path(dataDirectory()) / "gltf"))
      if (entry.path().extension() == ".glb" || entry.path().extension() == ".gltf")
        writeSeed(corpus / "fuzz_gltf" / entry.path().filename(), withTinyImages(readTextFile(entry.path().string())));
  } catch (const Error& e) {
    std::fprintf(stderr, "fuzz_seeds: %s\n", e.what());
    return 1;
  }
  fs::remove_all(scratch);
  return 0;
}
