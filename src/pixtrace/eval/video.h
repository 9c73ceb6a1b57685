// H.264 MP4 videos of frame sequences, made by the `ffmpeg` command: one sequence, or several
// side by side for comparison. Videos are for viewing only; metrics always use the frames.
#pragma once

#include <string>
#include <vector>

namespace pixtrace {

/// Throws Error with one line ("ffmpeg: not found on PATH ...") when ffmpeg cannot be run, so a
/// command asked for --video can fail before it spends time on frames.
void requireFfmpeg();

/// Writes dir's frame_NNNNNN.png (consecutive numbers, any first one) as an H.264 MP4 (yuv420p,
/// `fps` frames per second, odd sizes padded to even) to outPath, atomically.
void writeSequenceVideo(const std::string& dir, double fps, const std::string& outPath);

/// Writes the PNG sequences of `dirs` side by side, left to right (ffmpeg hstack), as one MP4 like
/// writeSequenceVideo's; every directory must hold the same frame numbers at the same height.
void writeComparisonVideo(const std::vector<std::string>& dirs, double fps, const std::string& outPath);

}  // namespace pixtrace
