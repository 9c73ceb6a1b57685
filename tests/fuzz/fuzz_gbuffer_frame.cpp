// libFuzzer target: bytes as a G-buffer frame file (frame_%06d.exr) read by readGBufferFrame.
#include "fuzz_support.h"
#include "pixtrace/gbuffer/gbuffer_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::string path = pixtrace::fuzz::writeScratchFile(data, size, ".exr");
  pixtrace::fuzz::expectCleanOutcome([&] { pixtrace::readGBufferFrame(path); });
  return 0;
}
