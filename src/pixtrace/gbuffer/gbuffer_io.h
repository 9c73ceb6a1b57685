// Reading and writing G-buffer sequences: one OpenEXR file per frame plus manifest.json
// and geometry.bin in one directory. Layout and channel names: docs/FORMAT.md.
#pragma once

#include <string>
#include <vector>

#include "pixtrace/core/image.h"
#include "pixtrace/core/names.h"
#include "pixtrace/gbuffer/gbuffer.h"

namespace pixtrace {

/// Lossless EXR compression of G-buffer frames (docs/RESULTS.md measures each on real frames).
enum class GBufferCompression { None, Rle, Zips, Zip, Piz };
/// The codec `render` writes by default: none. Read with OpenEXRCore, a 1280x720 frame takes
/// 21 ms uncompressed against 74 ms with RLE, whose byte predictor is undone serially, and is
/// written in 2.5x less time; RLE's file is 30% smaller (docs/RESULTS.md, bench_gbuffer_io).
constexpr GBufferCompression kDefaultGBufferCompression = GBufferCompression::None;
/// The names of the compressions, for parsing, printing and help.
const std::vector<NamedValue<GBufferCompression>>& gbufferCompressionNames();

/// Writes one frame as a multi-channel EXR (written to a temporary name, then renamed), its AOV
/// channels when it has them, with the standard attributes of every output (framesPerSecond when > 0).
void writeGBufferFrame(const std::string& path, const GBufferFrame& frame,
                       GBufferCompression compression = kDefaultGBufferCompression, double framesPerSecond = 0);
/// Reads one frame into `frame`, reusing its storage, its AOVs when it stores them (the filter
/// ignores them); throws as the other overload. With an expected size (a sequence's, > 0)
/// a header of any other size is refused before anything is allocated for its pixels: a
/// compressible frame of a few KB can claim 16384 x 16384 pixels.
void readGBufferFrame(const std::string& path, GBufferFrame& frame, int expectedWidth = 0, int expectedHeight = 0);
/// Reads one frame; throws Error naming the file if it is missing, truncated, corrupt,
/// lacks a required channel, or holds NaN/Inf where finite values are required.
GBufferFrame readGBufferFrame(const std::string& path);

/// A manifest as its two files' contents.
struct EncodedManifest {
  std::string json;      ///< manifest.json
  std::string geometry;  ///< geometry.bin
};
/// Encodes a manifest as the contents of manifest.json and geometry.bin.
EncodedManifest encodeManifest(const Manifest& manifest);
/// Decodes and validates them; `dir` resolves relative paths, `path` names the source in errors.
Manifest decodeManifest(const EncodedManifest& encoded, const std::string& dir, const std::string& path);
/// The manifest as a reader of its files would see it (every value through its stored
/// form), so frames filtered from memory and from disk see the same bits.
Manifest normalisedManifest(const Manifest& manifest);

/// The 1-spp image a G-buffer frame carries (the colour of its one sample per pixel), alpha 1.
Image pixelColourImage(const GBufferFrame& frame);
/// Reads any frame file as an image: a G-buffer frame gives its pixel colour, other EXR and
/// PNG files are read as images. Throws Error naming the file.
Image readFrameImage(const std::string& path);

/// Writes manifest.json and geometry.bin into dir (each atomically).
void writeManifest(const std::string& dir, const Manifest& manifest);
/// Reads dir/manifest.json and dir/geometry.bin; throws Error naming the file on any problem.
Manifest readManifest(const std::string& dir);

/// Full path of frame f of the sequence in dir.
std::string frameFilePath(const std::string& dir, int frame);

}  // namespace pixtrace
