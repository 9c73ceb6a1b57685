#include "pixtrace/pipeline/frame_records.h"

#include <cstdio>
#include <filesystem>
#include <fstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "pixtrace/core/error.h"
#include "pixtrace/core/files.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace pixtrace {

namespace {

constexpr uint64_t kFnvOffset = 14695981039346656037ull;
constexpr uint64_t kFnvPrime = 1099511628211ull;

uint64_t fnv1a(uint64_t hash, const char* data, size_t size) {
  for (size_t i = 0; i < size; ++i) hash = (hash ^ static_cast<unsigned char>(data[i])) * kFnvPrime;
  return hash;
}

std::string hex(uint64_t hash) { return fmt::format("{:016x}", hash); }

// The record as written, or null when it is missing or unreadable (both mean "not complete").
json readRecord(const std::string& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) return nullptr;
  try {
    json record = json::parse(readTextFile(path));
    if (record.is_object() && record.contains("key") && record.contains("files") && record["files"].is_array())
      return record;
  } catch (const std::exception&) {
  }
  return nullptr;
}

bool fileMatches(const std::string& dir, const json& file) {
  if (!file.is_object() || !file["name"].is_string() || !file["bytes"].is_number_unsigned() || !file["hash"].is_string())
    return false;
  std::string path = (fs::path(dir) / file["name"].get<std::string>()).string();
  std::error_code ec;
  uintmax_t size = fs::file_size(path, ec);
  if (ec || size != file["bytes"].get<uint64_t>()) return false;
  return fileContentHash(path) == file["hash"].get<std::string>();
}

bool isTemporaryOf(const std::string& entry, const std::string& fileName) {
  std::string prefix = "." + fileName + ".tmp-";
  return entry.rfind(prefix, 0) == 0;
}

void removeQuietly(const fs::path& path) {
  std::error_code ignored;
  fs::remove(path, ignored);
}

}  // namespace

std::string contentHash(const std::string& bytes) { return hex(fnv1a(kFnvOffset, bytes.data(), bytes.size())); }

std::string fileContentHash(const std::string& path) {
  std::ifstream file(path, std::ios::binary);
  if (!file) throw Error(path, "cannot open file");
  uint64_t hash = kFnvOffset;
  std::vector<char> buffer(1 << 16);
  while (file) {
    file.read(buffer.data(), static_cast<std::streamsize>(buffer.size()));
    hash = fnv1a(hash, buffer.data(), static_cast<size_t>(file.gcount()));
  }
  if (file.bad()) throw Error(path, "cannot read file");
  return hex(hash);
}

std::string frameRecordPath(const std::string& dir, int frame) { return sequenceFilePath(dir, frame, "json", "record"); }

bool frameIsComplete(const std::string& dir, int frame, const std::string& key) {
  json record = readRecord(frameRecordPath(dir, frame));
  if (record.is_null() || record["key"] != key) return false;
  for (const json& file : record["files"])
    if (!fileMatches(dir, file)) return false;
  return true;
}

void writeFrameRecord(const std::string& dir, int frame, const std::string& key, const std::string& manifestHash,
                      const std::vector<std::string>& fileNames, const json& details) {
  json files = json::array();
  for (const std::string& name : fileNames) {
    std::string path = (fs::path(dir) / name).string();
    std::error_code ec;
    uintmax_t size = fs::file_size(path, ec);
    if (ec) throw Error(path, "missing after it was written (" + ec.message() + ")");
    files.push_back({{"name", name}, {"bytes", static_cast<uint64_t>(size)}, {"hash", fileContentHash(path)}});
  }
  json record{{"frame", frame}, {"key", key}, {"manifest", manifestHash}, {"files", files}, {"details", details}};
  writeFileAtomically(frameRecordPath(dir, frame), record.dump(1) + "\n");
}

json recordedDetails(const std::string& dir, int frame) {
  json record = readRecord(frameRecordPath(dir, frame));
  return record.is_null() ? json() : record.value("details", json());
}

void forgetFrame(const std::string& dir, int frame, const std::vector<std::string>& fileNames) {
  removeQuietly(frameRecordPath(dir, frame));
  for (const std::string& name : fileNames) removeQuietly(fs::path(dir) / name);
}

int forgetFramesOfOtherSequences(const std::string& dir, const std::string& manifestHash) {
  int forgotten = 0;
  std::error_code ec;
  for (const fs::directory_entry& entry : fs::directory_iterator(dir, ec)) {
    std::string name = entry.path().filename().string();
    if (name.rfind("record_", 0) != 0 || entry.path().extension() != ".json") continue;
    json record = readRecord(entry.path().string());
    if (record.is_null() || record.value("manifest", json()) == manifestHash) continue;
    removeQuietly(entry.path());  // the record first: its files never outlive it as "complete"
    for (const json& file : record["files"])
      if (file.is_object() && file["name"].is_string())
        removeQuietly(fs::path(dir) / fs::path(file["name"].get<std::string>()).filename());
    forgotten++;
  }
  return forgotten;
}

std::string inputFrameIdentity(const std::string& dir, int frame, const std::vector<std::string>& fileNames) {
  std::string recordPath = frameRecordPath(dir, frame);
  std::error_code ec;
  if (fs::is_regular_file(recordPath, ec)) return "record " + contentHash(readTextFile(recordPath));
  std::string identity = "files";
  for (const std::string& name : fileNames) {
    std::string path = (fs::path(dir) / name).string();
    identity += ' ';
    identity += fs::exists(path, ec) ? fileContentHash(path) : std::string("-");
  }
  return identity;
}

int removeOrphanedTemporaries(const std::string& dir, const std::vector<std::string>& fileNames) {
  int removed = 0;
  std::error_code ec;
  for (const fs::directory_entry& entry : fs::directory_iterator(dir, ec)) {
    std::string name = entry.path().filename().string();
    for (const std::string& fileName : fileNames)
      if (isTemporaryOf(name, fileName)) {
        removeQuietly(entry.path());
        removed++;
        break;
      }
  }
  return removed;
}

int removeAllOrphanedTemporaries(const std::string& dir) {
  int removed = 0;
  std::error_code ec;
  for (const fs::directory_entry& entry : fs::directory_iterator(dir, ec)) {
    std::string name = entry.path().filename().string();
    if (name.size() > 1 && name[0] == '.' && name.find(".tmp-") != std::string::npos) {
      removeQuietly(entry.path());
      removed++;
    }
  }
  return removed;
}

}  // namespace pixtrace
