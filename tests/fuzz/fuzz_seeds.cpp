// Writes the seed corpora of the fuzz targets from pixtrace's own output, so that no large
// binary is committed: a tiny rendered G-buffer sequence (its frames, its manifest and
// geometry), every built-in scene as JSON, and the glTF files of data/gltf.
// Usage: fuzz_seeds CORPUS_DIR (creates CORPUS_DIR/<target>/ for each target).
#include <cstdio>
#include <filesystem>
#include <fstream>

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

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: fuzz_seeds CORPUS_DIR\n");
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
        writeSeed(corpus / "fuzz_gltf" / entry.path().filename(), readTextFile(entry.path().string()));
  } catch (const Error& e) {
    std::fprintf(stderr, "fuzz_seeds: %s\n", e.what());
    return 1;
  }
  fs::remove_all(scratch);
  return 0;
}
