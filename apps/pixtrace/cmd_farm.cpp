// `pixtrace farm`: a job (scene, frames, size, window, shard sizes, a shared directory) as
// Slurm render and filter arrays (the library's pipeline/farm.h plans and writes them).
#include <filesystem>
#include <sstream>
#include <unistd.h>

#include <fmt/format.h>

#include "cli_common.h"
#include "cli_options.h"
#include "pixtrace/core/error.h"
#include "pixtrace/filter/settings.h"
#include "pixtrace/pipeline/farm.h"
#include "pixtrace/pipeline/sequence.h"
#include "pixtrace/scene/scene_io.h"

namespace fs = std::filesystem;

namespace pixtrace::cli {

namespace {

struct FarmOptions {
  CommonOptions common;
  SceneOptions scene;
  std::string jobDir, window = "auto", renderArgs, filterArgs, sbatchArgs;
  int shard = 0, filterShard = 0, handles = kDefaultRunHandles;
  bool dryRun = false, submit = false;
};

std::vector<std::string> words(const std::string& text) {
  std::istringstream in(text);
  std::vector<std::string> out;
  for (std::string w; in >> w;) out.push_back(w);
  return out;
}

// The executable running now, so every node runs the same build (the job dir is shared, so is it).
std::string thisExecutable() {
  std::error_code ec;
  fs::path self = fs::read_symlink("/proc/self/exe", ec);
  if (ec) throw Error("/proc/self/exe", "cannot find the pixtrace executable (" + ec.message() + ")");
  return self.string();
}

int parseWindowFrames(const std::string& text) {
  size_t used = 0;
  int value = 0;
  try {
    value = std::stoi(text, &used);
  } catch (const std::exception&) {
  }
  if (used != text.size() || value < 1)
    throw Error("--window '" + text + "': expected a number of frames (at least 1) or 'auto'");
  return value;
}

FarmJob farmJobOf(const FarmOptions& o) {
  Scene scene = loadScene(o.scene.scene, o.scene.load);
  FarmJob job;
  job.pixtrace = thisExecutable();
  std::error_code ec;
  job.scene = fs::is_regular_file(o.scene.scene, ec) ? fs::absolute(o.scene.scene).string() : o.scene.scene;
  job.frames = parseFrameRange(o.scene.frames, {0, scene.frameCount}, scene.frameCount);
  job.width = o.scene.width > 0 ? o.scene.width : scene.defaultWidth;
  job.height = o.scene.height > 0 ? o.scene.height : scene.defaultHeight;
  job.seed = o.scene.seed;
  job.window = o.window == "auto" ? autoWindow(scene.fps) : parseWindowFrames(o.window);
  job.handles = resolveHandles(o.handles, job.window);
  job.renderShard = o.shard;
  job.filterShard = o.filterShard > 0 ? o.filterShard : o.shard;
  // The scene as this command loaded it: the tasks must play the same clip at the same rate.
  if (!o.scene.load.animation.empty()) job.renderArgs.insert(job.renderArgs.end(), {"--animation", o.scene.load.animation});
  if (o.scene.load.fps > 0) job.renderArgs.insert(job.renderArgs.end(), {"--fps", fmt::format("{}", o.scene.load.fps)});
  for (const std::string& w : words(o.renderArgs)) job.renderArgs.push_back(w);
  job.filterArgs = words(o.filterArgs);
  job.sbatchArgs = words(o.sbatchArgs);
  job.jobDir = fs::absolute(o.jobDir).lexically_normal().string();
  return job;
}

void runFarm(const FarmOptions& o) {
  FarmJob job = farmJobOf(o);
  FarmPlan plan = planFarm(job);
  if (o.dryRun) {
    fmt::print("{}", farmDryRun(job, plan));
    return;
  }
  writeFarmScripts(job, plan);
  fmt::print("farm: {} render tasks of {} frames, {} filter tasks of {} frames (T={}) -> {}\n",
             plan.renderShards.size(), job.renderShard, plan.filterShards.size(), job.filterShard, job.window,
             job.jobDir);
  if (!o.submit) return;
  FarmSubmission s = submitFarm(job, plan);
  fmt::print("farm: submitted render array {} and filter job(s) {}\n", s.renderJobId, fmt::join(s.filterJobIds, " "));
}

}  // namespace

void registerFarmCommand(CLI::App& app) {
  auto o = std::make_shared<FarmOptions>();
  CLI::App* cmd = app.add_subcommand("farm", "Write (and submit) a job as Slurm render and filter array jobs");
  addSceneOptions(cmd, o->scene);
  cmd->add_option("--job-dir", o->jobDir, "Shared directory every node mounts: scripts, gbuffer/, out/, logs/")
      ->required();
  cmd->add_option("--shard", o->shard, "Frames per render task")->required()->check(CLI::PositiveNumber);
  cmd->add_option("--filter-shard", o->filterShard, "Frames per filter task (default: --shard)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("-T,--window", o->window, settings_help::kWindow)->capture_default_str();
  addHandlesOption(cmd, o->handles);
  cmd->add_option("--render-args", o->renderArgs, "Further `render` options, as one string (e.g. \"--shadow-buffers\")");
  cmd->add_option("--filter-args", o->filterArgs, "Further `filter` options, as one string (e.g. \"--kernel gaussian\")");
  cmd->add_option("--sbatch-args", o->sbatchArgs, "Further sbatch options for every task (e.g. \"--partition=render\")");
  CLI::Option* dryRun =
      cmd->add_flag("--dry-run", o->dryRun, "Print the scripts and sbatch commands; write and submit nothing");
  cmd->add_flag("--submit", o->submit, "Submit the arrays with sbatch after writing the scripts")->excludes(dryRun);
  addCommonOptions(cmd, o->common);
  cmd->callback([o] { runFarm(*o); });
}

}  // namespace pixtrace::cli
