#include "pixtrace/core/files.h"

#include <atomic>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <unistd.h>

#include "pixtrace/core/error.h"

namespace fs = std::filesystem;

namespace pixtrace {

void writeAtomically(const std::string& path, const std::function<void(const std::string&)>& write) {
  static std::atomic<unsigned> counter{0};
  fs::path target(path);
  // A leading dot and a ".tmp" suffix keep a partial file from looking like a finished frame.
  std::string name = ".";
  name += target.filename().string();
  name += ".tmp-" + std::to_string(getpid()) + "-" + std::to_string(counter++);
  std::string tmp = (target.parent_path() / name).string();
  try {
    write(tmp);
    std::error_code ec;
    fs::rename(tmp, target, ec);
    if (ec) throw Error(path, "cannot move finished file into place (" + ec.message() + ")");
  } catch (const Error&) {
    std::error_code ignored;
    fs::remove(tmp, ignored);
    throw;
  } catch (const std::exception& e) {
    std::error_code ignored;
    fs::remove(tmp, ignored);
    throw Error(path, std::string("cannot write (") + e.what() + ")");
  }
}

void writeFileAtomically(const std::string& path, const std::string& bytes) {
  writeAtomically(path, [&](const std::string& tmp) {
    std::ofstream file(tmp, std::ios::binary);
    file.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    if (!file.flush()) throw Error(path, "cannot write");
  });
}

void ensureWritableDirectory(const std::string& dir) {
  std::error_code ec;
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec)) throw Error(dir, "exists and is not a directory");
  fs::create_directories(dir, ec);
  if (ec) throw Error(dir, "cannot create output directory (" + ec.message() + ")");
  if (access(dir.c_str(), W_OK | X_OK) != 0) throw Error(dir, "output directory is not writable");
}

void ensureDistinctDirectories(const std::string& in, const std::string& out) {
  std::error_code ec;
  fs::path a = fs::weakly_canonical(fs::absolute(in), ec);
  fs::path b = fs::weakly_canonical(fs::absolute(out), ec);
  auto [endA, endB] = std::mismatch(a.begin(), a.end(), b.begin(), b.end());
  if (endA == a.end()) throw Error(out, "output directory must not be the input directory " + in + " or inside it");
}

namespace {
constexpr const char* kFrameNumberFormat = "%06d";  // the one spelling of a frame number in a file name
}  // namespace

std::string sequenceFileName(int frame, const std::string& extension, const std::string& stem) {
  char number[16];
  std::snprintf(number, sizeof number, kFrameNumberFormat, frame);
  return stem + "_" + number + "." + extension;
}

std::string sequenceFilePattern(const std::string& dir, const std::string& extension, const std::string& stem) {
  return (fs::path(dir) / (stem + "_" + kFrameNumberFormat + "." + extension)).string();
}

std::string sequenceFilePath(const std::string& dir, int frame, const std::string& extension, const std::string& stem) {
  return (fs::path(dir) / sequenceFileName(frame, extension, stem)).string();
}

std::string readTextFile(const std::string& path) {
  std::ifstream file(path, std::ios::binary);
  if (!file) throw Error(path, "cannot open file");
  std::ostringstream text;
  text << file.rdbuf();
  if (file.bad()) throw Error(path, "cannot read file");
  return text.str();
}

}  // namespace pixtrace
