// Pieces every pixtrace command shares: common options, frame ranges, and registration.
#pragma once

#include <string>

#include <CLI/CLI.hpp>

#include "pixtrace/pipeline/sequence.h"

namespace pixtrace::cli {

/// Options every command accepts.
struct CommonOptions {
  bool quiet = false;
  int threads = 0;  ///< 0 = all cores.
};
/// Adds --quiet and --threads to a command.
void addCommonOptions(CLI::App* command, CommonOptions& options);
/// Adds --force (redo frames whose records say they are complete) to a resumable command.
void addForceFlag(CLI::App* command, bool& force);
/// Writes a --json summary: to stdout when path is "-", else atomically to the file.
void writeJsonSummary(const std::string& path, const std::string& json);
/// Applies the thread limit for the lifetime of the returned object.
struct ThreadScope {
  explicit ThreadScope(const CommonOptions& options);
  ~ThreadScope();
  void* control = nullptr;
};

using pixtrace::FrameRange;
/// Parses "A:B" (half-open), "A" (one frame) or "" (use fallback). Throws Error when the
/// text is malformed, empty, or outside [0, limit) when limit >= 0.
FrameRange parseFrameRange(const std::string& text, FrameRange fallback, int limit = -1);

// Command groups, one registration function per file.
void registerSceneCommands(CLI::App& app);   ///< render, reference, scenes (cmd_render.cpp)
void registerFilterCommands(CLI::App& app);  ///< filter (cmd_filter.cpp)
void registerEvalCommands(CLI::App& app);    ///< eval, taa, flicker-stimulus, bench (cmd_eval.cpp)
void registerDemoCommand(CLI::App& app);     ///< demo (cmd_demo.cpp)
void registerBenchCommands(CLI::App& app);   ///< bench table1|speedup|complexity (cmd_bench.cpp)
void registerMaskCommand(CLI::App& app);     ///< mask (cmd_mask.cpp)
void registerMontageCommand(CLI::App& app);  ///< montage (cmd_montage.cpp)
void registerRunCommand(CLI::App& app);      ///< run (cmd_run.cpp)
void registerReportCommand(CLI::App& app);   ///< report (cmd_report.cpp)
void registerFarmCommand(CLI::App& app);     ///< farm (cmd_farm.cpp)

}  // namespace pixtrace::cli
