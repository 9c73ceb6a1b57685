// File-system helpers: atomic writes and output-directory checks.
#pragma once

#include <functional>
#include <string>

namespace pixtrace {

/// Calls write(tmpPath) and renames tmpPath to path on success; on failure removes the
/// temporary file and rethrows, so a partial file never appears under its final name.
void writeAtomically(const std::string& path, const std::function<void(const std::string& tmpPath)>& write);

/// Writes `bytes` to path atomically (temporary name, then rename); throws Error naming it.
void writeFileAtomically(const std::string& path, const std::string& bytes);

/// Creates dir (and parents) if needed and checks it is writable; throws Error naming it.
void ensureWritableDirectory(const std::string& dir);

/// Throws Error if `out` is the same directory as, or inside, `in` (outputs never overwrite inputs).
void ensureDistinctDirectories(const std::string& in, const std::string& out);

/// The one file-name pattern of every per-frame file: dir/<stem>_<frame, 6 digits>.<extension>
/// ("frame_000012.exr", "coverage_000012.exr", "shadows_000012.exr").
std::string sequenceFilePath(const std::string& dir, int frame, const std::string& extension,
                             const std::string& stem = "frame");
/// The file name alone: <stem>_<frame, 6 digits>.<extension>.
std::string sequenceFileName(int frame, const std::string& extension, const std::string& stem = "frame");

/// The same pattern in printf form, "dir/frame_%06d.png", for tools that number files themselves (ffmpeg).
std::string sequenceFilePattern(const std::string& dir, const std::string& extension, const std::string& stem = "frame");

/// Reads a whole text file; throws Error naming the file if it cannot be read.
std::string readTextFile(const std::string& path);

}  // namespace pixtrace
