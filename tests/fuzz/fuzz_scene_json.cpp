// libFuzzer target: bytes as a JSON scene (docs/SCENES.md) given to sceneFromJson. Text that
// is not JSON is skipped: parsing it is nlohmann::json's job, loadScene reports it.
#include <nlohmann/json.hpp>

#include "fuzz_support.h"
#include "pixtrace/scene/scene_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  nlohmann::json scene = nlohmann::json::parse(data, data + size, nullptr, false);
  if (scene.is_discarded()) return 0;
  pixtrace::fuzz::expectCleanOutcome([&] { pixtrace::sceneFromJson(scene, ".", "scene.json"); });
  return 0;
}
