// libFuzzer target: bytes as a glTF scene loaded by loadScene: a .glb file when they start
// with the binary container's magic "glTF", else a .gltf (JSON) file.
#include <cstring>

#include "fuzz_support.h"
#include "pixtrace/scene/scene_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  bool binary = size >= 4 && std::memcmp(data, "glTF", 4) == 0;
  std::string path = pixtrace::fuzz::writeScratchFile(data, size, binary ? ".glb" : ".gltf");
  pixtrace::fuzz::expectCleanOutcome([&] { pixtrace::loadScene(path); });
  return 0;
}
