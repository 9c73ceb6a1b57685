// Reading and writing G-buffer sequences: one OpenEXR file per frame plus manifest.json
// and geometry.bin in one directory. Layout and channel names: docs/FORMAT.md.
#pragma once

#include <string>

#include "pixtrace/gbuffer/gbuffer.h"

namespace pixtrace {

/// Lossless EXR compression of G-buffer frames: ZIP (smaller) or none (faster to read and write).
enum class GBufferCompression { Zip, None };
/// Parses "zip" | "none"; throws Error otherwise.
GBufferCompression parseGBufferCompression(const std::string& name);

/// Writes one frame as a multi-channel EXR (written to a temporary name, then renamed).
void writeGBufferFrame(const std::string& path, const GBufferFrame& frame,
                       GBufferCompression compression = GBufferCompression::Zip);
/// Reads one frame; throws Error naming the file if it is missing, truncated, corrupt,
/// lacks a required channel, or holds NaN/Inf where finite values are required.
GBufferFrame readGBufferFrame(const std::string& path);

/// Writes manifest.json and geometry.bin into dir (each atomically).
void writeManifest(const std::string& dir, const Manifest& manifest);
/// Reads dir/manifest.json and dir/geometry.bin; throws Error naming the file on any problem.
Manifest readManifest(const std::string& dir);

/// Full path of frame f of the sequence in dir.
std::string frameFilePath(const std::string& dir, int frame);

}  // namespace pixtrace
