// Render and filter shards as Slurm array jobs (issue 14). A job (scene, frames, size, window,
// options, shard sizes, a shared directory every node mounts) becomes two sbatch scripts: a
// render array (one task per shard of frames, all writing one G-buffer directory) and a filter
// array whose task k waits only for the render tasks holding the G-buffer frames its outputs'
// windows read (Section 3.5: outputs A:B need frames A - T/2 .. B - 1 - T/2 + T - 1). Every
// task is a plain `pixtrace render|filter --frames A:B` run, resumable from per-frame records
// (frame_records.h), so a requeued task does only what is missing and the scripts also run
// without Slurm (`bash render.sbatch TASK`), which is how the tests check the bits.
#pragma once

#include <string>
#include <vector>

#include "pixtrace/pipeline/sequence.h"

namespace pixtrace {

/// Everything a farm job needs to know; the tasks get it all on their command lines.
struct FarmJob {
  std::string pixtrace;                 ///< The pixtrace executable every node runs (an absolute path).
  std::string scene;                    ///< SCENE as `pixtrace render` takes it (a file: an absolute path).
  FrameRange frames;                    ///< The whole sequence; also the output frames.
  int width = 0, height = 0;
  uint64_t seed = 1;
  int window = 0;                       ///< T, resolved (> 0): the dependencies depend on it.
  /// Frames rendered beyond each end of `frames` (a shot's handles, resolved: >= 0): the first
  /// and last render tasks render them, the filter gathers them and never outputs them, so
  /// the end frames get whole windows, as in `pixtrace run`.
  int handles = 0;
  int renderShard = 0, filterShard = 0; ///< Frames per render task and per filter task (> 0).
  std::vector<std::string> renderArgs;  ///< Further `render` options, passed through as given.
  std::vector<std::string> filterArgs;  ///< Further `filter` options, passed through as given.
  std::string jobDir;                   ///< Shared: gbuffer/, out/, logs/ and the scripts.
  std::vector<std::string> sbatchArgs;  ///< Further sbatch options for both arrays (partition, time...).
};

/// One filter task: its output frames and the render tasks it waits for.
struct FilterShard {
  FrameRange outputs;
  std::vector<int> renderTasks;  ///< Indices into FarmPlan::renderShards, ascending.
};

/// The tasks of a job and how they depend on each other.
struct FarmPlan {
  std::vector<FrameRange> renderShards;
  std::vector<FilterShard> filterShards;
  /// Filter task k needs exactly render task k: one filter array with aftercorr suffices.
  bool oneToOne = false;
};

/// Splits the job into shards and maps each filter shard to the render shards its windows read.
/// Throws Error when the job is incomplete (no frames, shard size or window below 1).
FarmPlan planFarm(const FarmJob& job);

/// The render array's sbatch script (task i renders renderShards[i]).
std::string renderScript(const FarmJob& job, const FarmPlan& plan);
/// The filter array's sbatch script (task k filters filterShards[k]).
std::string filterScript(const FarmJob& job, const FarmPlan& plan);

/// The sbatch command lines that submit the job once the render array has id renderJobId
/// (the first line submits the render array itself).
std::vector<std::vector<std::string>> submissionCommands(const FarmJob& job, const FarmPlan& plan,
                                                         const std::string& renderJobId);

/// Writes render.sbatch, filter.sbatch and farm.json into job.jobDir (atomically) and makes logs/.
void writeFarmScripts(const FarmJob& job, const FarmPlan& plan);

/// What a submission created.
struct FarmSubmission {
  std::string renderJobId;
  std::vector<std::string> filterJobIds;
};

/// Submits the written scripts with sbatch (core/process.h) and lists the job ids with each
/// filter job's dependency in jobDir/submitted.txt; throws Error with sbatch's last line when
/// a submission fails.
FarmSubmission submitFarm(const FarmJob& job, const FarmPlan& plan);

/// The text `pixtrace farm --dry-run` prints: both scripts and the submission commands.
std::string farmDryRun(const FarmJob& job, const FarmPlan& plan);

/// Where the job's G-buffer, filtered frames and task logs go.
std::string farmGBufferDir(const FarmJob& job);
std::string farmOutputDir(const FarmJob& job);   ///< The filtered frames.
std::string farmLogDir(const FarmJob& job);      ///< One log per task, appended across requeues.

}  // namespace pixtrace
