// libFuzzer target: bytes as a sequence's manifest.json and geometry.bin, decoded by
// decodeManifest. The first NUL byte separates the two (JSON text holds no NUL).
#include <algorithm>

#include "fuzz_support.h"
#include "pixtrace/gbuffer/gbuffer_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const uint8_t* end = data + size;
  const uint8_t* split = std::find(data, end, uint8_t{0});
  pixtrace::EncodedManifest encoded;
  encoded.json.assign(reinterpret_cast<const char*>(data), split - data);
  if (split != end) encoded.geometry.assign(reinterpret_cast<const char*>(split + 1), end - split - 1);
  pixtrace::fuzz::expectCleanOutcome([&] { pixtrace::decodeManifest(encoded, ".", "manifest.json"); });
  return 0;
}
