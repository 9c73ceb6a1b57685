#include "fuzz_support.h"

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>

#include "pixtrace/core/error.h"

namespace pixtrace::fuzz {

std::string writeScratchFile(const uint8_t* data, size_t size, const std::string& extension) {
  // One file per process, so parallel fuzzing jobs (-jobs=N) do not overwrite each other's input.
  std::string path = (std::filesystem::temp_directory_path() /
                      ("pixtrace-fuzz-" + std::to_string(getpid()) + extension)).string();
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  return path;
}

void expectCleanOutcome(const std::function<void()>& read) {
  try {
    read();
  } catch (const pixtrace::Error&) {
    // The reader rejected the input with a message: the outcome we want.
  } catch (const std::exception& e) {
    std::fprintf(stderr, "pixtrace fuzz finding: exception other than pixtrace::Error: %s\n", e.what());
    std::abort();
  } catch (...) {
    std::fprintf(stderr, "pixtrace fuzz finding: non-standard exception\n");
    std::abort();
  }
}

}  // namespace pixtrace::fuzz
