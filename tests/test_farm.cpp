// Farm shards, resume and interruption (issues 13 and 14): shards rendered and filtered as
// separate processes give the same bytes as one process; reruns skip exactly the frames whose
// records match; --force redoes; kill -9 at random points then a rerun gives the same bytes and
// never leaves a frame that looks complete and is not; SIGTERM stops cleanly with one line.
#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <fcntl.h>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <set>
#include <spawn.h>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "pixtrace/core/files.h"
#include "pixtrace/filter/filter.h"
#include "pixtrace/gbuffer/gbuffer_io.h"
#include "pixtrace/pipeline/farm.h"
#include "pixtrace/pipeline/frame_records.h"
#include "pixtrace/pipeline/sequence.h"
#include "pixtrace/scene/scene_io.h"
#include "support/test_support.h"

extern char** environ;
namespace fs = std::filesystem;

namespace pixtrace {
namespace {

constexpr int kFrames = 8, kWindow = 4;

using test::fileBytes;

// Every final file of a sequence or output directory (not logs, not summaries with timings).
std::set<std::string> finalFiles(const std::string& dir) {
  std::set<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) {
    std::string n = e.path().filename().string();
    if (n.rfind("frame_", 0) == 0 || n.rfind("coverage_", 0) == 0 || n.rfind("shadows_", 0) == 0 ||
        n.rfind("record_", 0) == 0 || n == "manifest.json" || n == "geometry.bin")
      names.insert(n);
  }
  return names;
}

void expectSameFiles(const std::string& expected, const std::string& actual) {
  std::set<std::string> names = finalFiles(expected);
  ASSERT_FALSE(names.empty()) << expected;
  EXPECT_EQ(names, finalFiles(actual)) << actual;
  for (const std::string& n : names) EXPECT_TRUE(fileBytes(expected + "/" + n) == fileBytes(actual + "/" + n)) << actual << "/" << n;
}

GBufferRenderSettings smallSequence() {
  GBufferRenderSettings s;
  s.frames = {0, kFrames};
  s.width = 32;
  s.height = 24;
  s.seed = 5;
  return s;
}

FilterSettings smallFilter() {
  FilterSettings f;
  f.window = kWindow;
  return f;
}

void filterInto(const std::string& gbuffer, const std::string& out, FrameRange outputs, bool force = false,
                const FilteredOutputs& files = {}) {
  PixelTracingFilter filter(gbuffer);
  filter.setSettings(smallFilter());
  filter.commit();
  filterSequenceFrames(filter, gbuffer, outputFramesIn(filter.manifest(), outputs), out, force, {}, files);
}

// The reference: one render and one filter over the whole sequence, writing `files`.
std::string singleProcess(const std::string& base, const Scene& scene, const FilteredOutputs& files = {}) {
  renderGBufferSequence(scene, smallSequence(), base + "/gbuffer");
  ensureWritableDirectory(base + "/out");
  filterInto(base + "/gbuffer", base + "/out", {0, kFrames}, false, files);
  return base;
}

// smallSequence()'s job for the farm: 3-frame render and 2-frame filter shards into `jobDir`.
FarmJob smallFarmJob(const std::string& jobDir) {
  FarmJob job;
  job.pixtrace = PIXTRACE_CLI;
  job.scene = "checker";
  job.frames = {0, kFrames};
  job.width = 32;
  job.height = 24;
  job.seed = 5;
  job.window = kWindow;
  job.renderShard = 3;
  job.filterShard = 2;
  job.jobDir = jobDir;
  return job;
}

// Writes the job's scripts and runs every render task, then every filter task, as plain processes.
void runFarmScripts(const FarmJob& job, const FarmPlan& plan) {
  writeFarmScripts(job, plan);
  for (size_t i = 0; i < plan.renderShards.size(); ++i)
    ASSERT_EQ(std::system(("bash " + job.jobDir + "/render.sbatch " + std::to_string(i) + " >/dev/null").c_str()), 0);
  for (size_t k = 0; k < plan.filterShards.size(); ++k)
    ASSERT_EQ(std::system(("bash " + job.jobDir + "/filter.sbatch " + std::to_string(k) + " >/dev/null").c_str()), 0);
}

TEST(Farm, ShardedRenderAndFilterAreByteIdenticalToOneProcess) {
  std::string dir = test::scratchDir("farm_shards");
  Scene scene = builtinScene("checker");
  singleProcess(dir + "/single", scene);
  for (int shard : {1, 3, 5}) {
    std::string base = dir + "/shard" + std::to_string(shard);
    ensureWritableDirectory(base + "/out");
    // The shards run in reverse order: a filter shard needs only its neighbours' frames.
    for (int begin = kFrames - (kFrames - 1) % shard - 1; begin >= 0; begin -= shard) {
      GBufferRenderSettings s = smallSequence();
      s.sequence = s.frames;
      s.frames = {begin, std::min(begin + shard, kFrames)};
      renderGBufferSequence(scene, s, base + "/gbuffer");
    }
    for (int begin = 0; begin < kFrames; begin += shard) filterInto(base + "/gbuffer", base + "/out", {begin, std::min(begin + shard, kFrames)});
    expectSameFiles(dir + "/single/gbuffer", base + "/gbuffer");
    expectSameFiles(dir + "/single/out", base + "/out");
  }
}

TEST(Farm, HandlesInTheRenderArgumentsAreRefusedForTheFarmsOwnOption) {
  FarmJob job;
  job.frames = {0, 12};
  job.window = 4;
  job.renderShard = job.filterShard = 4;
  for (std::vector<std::string> args : {std::vector<std::string>{"--handles", "2"}, {"--shadow-buffers", "--handles=2"}}) {
    job.renderArgs = args;
    try {
      planFarm(job);
      ADD_FAILURE() << "planFarm accepted " << args.back();
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("--handles belongs to the farm itself"), std::string::npos) << e.what();
    }
  }
  job.renderArgs = {"--shadow-buffers"};
  EXPECT_NO_THROW(planFarm(job));
}

TEST(Farm, FilterShardsWaitOnlyForTheRenderShardsTheirWindowsRead) {
  FarmJob job;
  job.frames = {0, 12};
  job.window = 4;  // outputs t0 read t0-2 .. t0+1
  job.renderShard = job.filterShard = 4;
  FarmPlan plan = planFarm(job);
  ASSERT_EQ(plan.renderShards.size(), 3u);
  ASSERT_EQ(plan.filterShards.size(), 3u);
  EXPECT_EQ(plan.filterShards[0].renderTasks, (std::vector<int>{0, 1}));     // frames 0..4
  EXPECT_EQ(plan.filterShards[1].renderTasks, (std::vector<int>{0, 1, 2}));  // frames 2..8
  EXPECT_EQ(plan.filterShards[2].renderTasks, (std::vector<int>{1, 2}));     // frames 6..11
  EXPECT_FALSE(plan.oneToOne);
  job.window = 1;
  EXPECT_TRUE(planFarm(job).oneToOne);
  job.window = 4;
  job.jobDir = "/shared/job";
  auto commands = submissionCommands(job, plan, "77");
  ASSERT_EQ(commands.size(), 4u);
  EXPECT_EQ(commands[2][3], "--dependency=afterok:77_0:77_1:77_2");
  EXPECT_EQ(commands[3][2], "--array=2");
}

TEST(Farm, TheScriptsRunAsPlainProcessesAndGiveTheSameBytes) {
  std::string dir = test::scratchDir("farm_scripts");
  Scene scene = builtinScene("checker");
  singleProcess(dir + "/single", scene, kEveryFilteredOutput);  // the coverage AOV too
  FarmJob job = smallFarmJob(dir + "/job");
  job.filterArgs = {"--coverage-aov"};
  FarmPlan plan = planFarm(job);
  ASSERT_NO_FATAL_FAILURE(runFarmScripts(job, plan));
  EXPECT_TRUE(fs::exists(farmOutputDir(job) + "/" + sequenceFileName(0, "exr", "coverage")));
  expectSameFiles(dir + "/single/gbuffer", farmGBufferDir(job));
  expectSameFiles(dir + "/single/out", farmOutputDir(job));
}

TEST(Farm, HandlesGiveTheEndFramesTheWindowsOfRun) {
  // The first and last render tasks also render the handles; the filter tasks at the ends
  // wait for them, and the farm's frames are `pixtrace run`'s with the same handles.
  std::string dir = test::scratchDir("farm_handles");
  Scene scene = builtinScene("checker");
  FarmJob job = smallFarmJob(dir + "/job");  // t0 reads t0-2 .. t0+1
  job.handles = kWindow / 2;                 // render tasks: -2..2, 3..5, 6..9
  FarmPlan plan = planFarm(job);
  ASSERT_EQ(plan.filterShards.size(), 4u);
  EXPECT_EQ(plan.filterShards[0].renderTasks, (std::vector<int>{0}));     // frames -2..2
  EXPECT_EQ(plan.filterShards[1].renderTasks, (std::vector<int>{0, 1}));  // frames 0..4
  EXPECT_EQ(plan.filterShards[3].renderTasks, (std::vector<int>{1, 2}));  // frames 4..8
  ASSERT_NO_FATAL_FAILURE(runFarmScripts(job, plan));

  RunSettings run{smallSequence(), smallFilter(), dir + "/run", dir + "/run-gbuffer"};
  run.render.handles = job.handles;
  ASSERT_EQ(runPipeline(scene, run).framesFiltered, kFrames);
  // The frames, the manifest and the geometry; records differ in their details (render's count rays).
  std::set<std::string> names = finalFiles(run.keepGBufferDir);
  ASSERT_EQ(names, finalFiles(farmGBufferDir(job)));
  for (const std::string& n : names)
    if (n.rfind("record_", 0) != 0)
      EXPECT_TRUE(fileBytes(run.keepGBufferDir + "/" + n) == fileBytes(farmGBufferDir(job) + "/" + n)) << n;
  EXPECT_TRUE(fs::exists(frameFilePath(farmGBufferDir(job), -2)));
  EXPECT_TRUE(fs::exists(frameFilePath(farmGBufferDir(job), kFrames + 1)));
  singleProcess(dir + "/without", scene);
  for (int f = 0; f < kFrames; ++f)
    for (const std::string& name : filteredFrameFiles(f, FilteredOutputs{}))
      EXPECT_TRUE(fileBytes(run.outDir + "/" + name) == fileBytes(farmOutputDir(job) + "/" + name)) << name;
  // The handles matter: without them the first frame's window slides inward.
  const std::string first = sequenceFileName(0, "exr");
  EXPECT_FALSE(fileBytes(dir + "/without/out/" + first) == fileBytes(farmOutputDir(job) + "/" + first));
}

TEST(Farm, ARerunSkipsCompleteFramesAndRedoesOnlyWhatIsMissingOrStale) {
  std::string dir = test::scratchDir("farm_resume");
  Scene scene = builtinScene("checker");
  GBufferRenderSettings s = smallSequence();
  EXPECT_EQ(renderGBufferSequence(scene, s, dir).frames, kFrames);
  SequenceSummary again = renderGBufferSequence(scene, s, dir);
  EXPECT_EQ(again.frames, 0);
  EXPECT_EQ(again.framesSkipped, kFrames);
  // A frame whose file changed after its record (a truncated copy, say) is not complete.
  std::string frame3 = frameFilePath(dir, 3);
  std::string bytes = fileBytes(frame3);
  std::ofstream(frame3, std::ios::binary) << bytes.substr(0, bytes.size() / 2);
  fs::remove(frameFilePath(dir, 5));
  again = renderGBufferSequence(scene, s, dir);
  EXPECT_EQ(again.frames, 2);
  EXPECT_TRUE(fileBytes(frame3) == bytes) << "frame 3 redone";
  s.force = true;
  EXPECT_EQ(renderGBufferSequence(scene, s, dir).frames, kFrames);
  // Other settings: every frame is redone.
  s.force = false;
  s.seed = 6;
  EXPECT_EQ(renderGBufferSequence(scene, s, dir).frames, kFrames);
}

TEST(Farm, AnotherSequenceInTheSameDirectoryForgetsTheOldFrames) {
  std::string dir = test::scratchDir("farm_other_sequence");
  Scene scene = builtinScene("checker");
  GBufferRenderSettings s = smallSequence();
  renderGBufferSequence(scene, s, dir);
  s.frames = {0, 3};
  renderGBufferSequence(scene, s, dir);
  EXPECT_EQ(readManifest(dir).frames, (std::vector<int>{0, 1, 2}));
  // The 8-frame sequence's frames 3..7 and their records went with its manifest.
  EXPECT_FALSE(fs::exists(frameFilePath(dir, 3)));
  EXPECT_FALSE(fs::exists(frameRecordPath(dir, 7)));
  EXPECT_TRUE(fs::exists(frameRecordPath(dir, 2)));
}

TEST(Farm, FilteredFramesAreRedoneWhenTheirInputFramesChange) {
  std::string dir = test::scratchDir("farm_filter_resume");
  Scene scene = builtinScene("checker");
  singleProcess(dir, scene);
  PixelTracingFilter filter(dir + "/gbuffer");
  filter.setSettings(smallFilter());
  filter.commit();
  std::vector<int> all = outputFramesIn(filter.manifest(), {0, kFrames});
  EXPECT_EQ(filterSequenceFrames(filter, dir + "/gbuffer", all, dir + "/out", false).framesSkipped, kFrames);
  // Without its record, frame 7 is known by its bytes: another identity for the outputs that read it.
  fs::remove(frameRecordPath(dir + "/gbuffer", 7));
  FilterPass pass = filterSequenceFrames(filter, dir + "/gbuffer", all, dir + "/out", false);
  EXPECT_EQ(pass.framesFiltered, 2);  // outputs 6, 7 read frame 7 (window t0-2 .. t0+1)
  EXPECT_EQ(pass.framesSkipped, kFrames - 2);
  // The log still lists every output, the skipped ones with the counters their records kept.
  ASSERT_EQ(pass.frames.size(), static_cast<size_t>(kFrames));
  EXPECT_EQ(pass.frames[3].outputFrame, 3);
  EXPECT_GT(pass.frames[3].samplesTraced, 0u);
}

TEST(Farm, RunResumesAndMatchesRenderThenFilter) {
  std::string dir = test::scratchDir("farm_run_resume");
  Scene scene = builtinScene("checker");
  singleProcess(dir + "/single", scene);
  RunSettings run{smallSequence(), smallFilter(), dir + "/run", ""};
  EXPECT_EQ(runPipeline(scene, run).framesFiltered, kFrames);
  fs::remove(sequenceFilePath(run.outDir, 2, "png"));
  RunReport again = runPipeline(scene, run);
  EXPECT_EQ(again.framesFiltered, 1);
  EXPECT_EQ(again.framesSkipped, kFrames - 1);
  ASSERT_EQ(again.frames.size(), static_cast<size_t>(kFrames));  // run.json lists every output
  EXPECT_EQ(again.frames[5].outputFrame, 5);
  EXPECT_LE(again.framesRendered, kWindow);  // only frame 2's window
  for (int f = 0; f < kFrames; ++f)
    for (const std::string& name : filteredFrameFiles(f, FilteredOutputs{}))
      EXPECT_TRUE(fileBytes(dir + "/single/out/" + name) == fileBytes(run.outDir + "/" + name)) << name;
}

// ---- interruption --------------------------------------------------------------------------

pid_t startCli(const std::vector<std::string>& args) {
  std::vector<std::string> argv{PIXTRACE_CLI};
  argv.insert(argv.end(), args.begin(), args.end());
  argv.push_back("--quiet");
  std::vector<char*> raw;
  for (std::string& a : argv) raw.push_back(a.data());
  raw.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, "/dev/null", O_WRONLY, 0);
  pid_t pid = 0;
  EXPECT_EQ(posix_spawn(&pid, raw[0], &actions, nullptr, raw.data(), environ), 0);
  posix_spawn_file_actions_destroy(&actions);
  return pid;
}

int waitFor(pid_t pid) {
  int status = 0;
  waitpid(pid, &status, 0);
  return status;
}

// Every record in dir lists files that exist with the recorded size and hash: nothing that a
// reader would take for complete is partial. Temporaries may be left; the next run removes them.
// Returns how many frames are recorded complete.
int expectEveryRecordTrue(const std::string& dir) {
  int complete = 0;
  if (!fs::exists(dir)) return complete;
  for (const auto& e : fs::directory_iterator(dir)) {
    std::string n = e.path().filename().string();
    if (n.rfind("record_", 0) != 0 || n.find(".tmp-") != std::string::npos) continue;
    nlohmann::json record = nlohmann::json::parse(fileBytes(e.path().string()));
    bool ok = frameIsComplete(dir, record["frame"].get<int>(), record["key"].get<std::string>());
    EXPECT_TRUE(ok) << e.path();
    complete += ok;
  }
  return complete;
}

bool hasTemporaries(const std::string& dir) {
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().filename().string().find(".tmp-") != std::string::npos) return true;
  return false;
}

void expectNoTemporaries(const std::string& dir) {
  for (const auto& e : fs::directory_iterator(dir))
    EXPECT_EQ(e.path().filename().string().find(".tmp-"), std::string::npos) << e.path();
}

double secondsOf(const std::vector<std::string>& args) {
  auto start = std::chrono::steady_clock::now();
  waitFor(startCli(args));
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// kill -9 at uniformly random moments of a forced run's work (after its start-up, which a
// run with every frame already complete measures: under a sanitizer start-up is most of a
// small run), then a clean rerun.
void killAndRerun(const std::vector<std::string>& args, const std::string& outDir, const std::string& expected,
                  int rounds, unsigned seed) {
  secondsOf(args);  // leaves the finished outputs to be killed over
  const double startUp = secondsOf(args);  // every frame skipped
  std::vector<std::string> forced = args;
  forced.push_back("--force");  // every round redoes every frame, so kills land mid-work
  const double duration = std::max(secondsOf(forced), startUp + 1e-3);
  const int expectedFrames = static_cast<int>(finalFiles(expected).size()) > 0 ? expectEveryRecordTrue(expected) : 0;
  std::mt19937 random(seed);
  int midWork = 0, leftTemporaries = 0, round = 0;
  // On a loaded machine start-up can swallow most of the short forced run, so kills keep
  // coming (up to 3x the rounds) until a quarter of `rounds` have landed mid-work.
  for (; round < rounds || (midWork < rounds / 4 && round < 3 * rounds); ++round) {
    pid_t pid = startCli(forced);
    std::this_thread::sleep_for(
        std::chrono::duration<double>(std::uniform_real_distribution<>(startUp, duration)(random)));
    kill(pid, SIGKILL);
    waitFor(pid);
    midWork += expectEveryRecordTrue(outDir) < expectedFrames;  // --force forgets each frame before redoing it
    leftTemporaries += fs::exists(outDir) && hasTemporaries(outDir);
    ASSERT_EQ(WEXITSTATUS(waitFor(startCli(args))), 0) << "rerun after round " << round;
    expectNoTemporaries(outDir);
    expectSameFiles(expected, outDir);
  }
  // Most kills must land while frames are being redone, or the test shows nothing. Checked
  // in the Release build (18 of 20 measured); under ASan start-up and scheduling noise are
  // most of a small run (5-8 of 20), so there the count is only reported.
#ifndef __SANITIZE_ADDRESS__
  EXPECT_GE(midWork, rounds / 4) << "kills that landed mid-work";
#endif
  std::printf("%d of %d kills landed mid-work, %d left temporaries\n", midWork, round, leftTemporaries);
}

int killRounds() {
  const char* rounds = std::getenv("PIXTRACE_KILL_ROUNDS");
  return rounds ? std::atoi(rounds) : 20;
}

TEST(FarmKill, RenderKilledAtRandomPointsThenRerunGivesTheSameBytes) {
  std::string dir = test::scratchDir("farm_kill_render");
  // More and larger frames than elsewhere: the process's start must not dominate its duration.
  GBufferRenderSettings s = smallSequence();
  s.frames = {0, 24};
  s.width = 96;
  s.height = 64;
  renderGBufferSequence(builtinScene("checker"), s, dir + "/single");
  killAndRerun({"render", "checker", "--frames", "0:24", "--width", "96", "--height", "64", "--seed", "5", "--out",
                dir + "/gbuffer"},
               dir + "/gbuffer", dir + "/single", killRounds(), 1);
}

TEST(FarmKill, FilterKilledAtRandomPointsThenRerunGivesTheSameBytes) {
  std::string dir = test::scratchDir("farm_kill_filter");
  Scene scene = builtinScene("checker");
  singleProcess(dir + "/single", scene);
  killAndRerun({"filter", dir + "/single/gbuffer", "--window", "4", "--out", dir + "/out"}, dir + "/out",
               dir + "/single/out", killRounds(), 2);
}

TEST(FarmKill, SigtermStopsBetweenFramesWithOneLineAndTheRerunResumes) {
  std::string dir = test::scratchDir("farm_sigterm");
  std::string out = dir + "/gbuffer";
  std::vector<std::string> args{"render", "checker", "--frames", "0:48", "--width", "64", "--height", "48", "--out", out};
  std::string command = std::string(PIXTRACE_CLI);
  for (const std::string& a : args) command += " " + a;
  // The shell sends SIGTERM once the first frame is recorded, and keeps pixtrace's exit code.
  std::string script = command + " --quiet > " + dir + "/log 2>&1 & pid=$!; while [ ! -e " + frameRecordPath(out, 0) +
                       " ]; do sleep 0.01; done; kill -TERM $pid; wait $pid; echo $? > " + dir + "/rc";
  ASSERT_EQ(std::system(("bash -c '" + script + "'").c_str()), 0);
  std::string log = fileBytes(dir + "/log");
  EXPECT_EQ(std::stoi(fileBytes(dir + "/rc")), 1) << log;
  EXPECT_NE(log.find("interrupted by SIGTERM"), std::string::npos) << log;
  EXPECT_EQ(std::count(log.begin(), log.end(), '\n'), 1) << log;
  expectEveryRecordTrue(out);
  test::CliResult rerun = test::runCli("render checker --frames 0:48 --width 64 --height 48 --out " + out);
  EXPECT_EQ(rerun.exitCode, 0) << rerun.output;
  EXPECT_NE(rerun.output.find("already complete, skipped"), std::string::npos) << rerun.output;
}

TEST(FarmCli, FarmDryRunPrintsBothArraysAndTheDependencies) {
  std::string dir = test::scratchDir("farm_cli");
  test::CliResult r = test::runCli("farm checker --frames 0:8 --width 48 --height 48 -T 4 --shard 2 --dry-run --job-dir " + dir + "/job");
  ASSERT_EQ(r.exitCode, 0) << r.output;
  EXPECT_NE(r.output.find("#SBATCH --array=0-3"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("--dependency=afterok:RENDER_0:RENDER_1"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir + "/job/render.sbatch"));  // a dry run writes nothing
  // The render tasks load the scene as the farm command did (96 frames at 24 fps span 49 at 12).
  r = test::runCli("farm checker --fps 12 --width 8 --height 8 -T 2 --shard 4 --dry-run --job-dir " + dir + "/job");
  EXPECT_NE(r.output.find("--sequence 0:49"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("--fps 12"), std::string::npos) << r.output;
  test::expectCleanFailure("farm checker --shard 2 --window 4x --job-dir " + dir + "/job", {"--window", "4x"});
  test::expectCleanFailure("render checker --frames 0:4 --sequence 2:8 --width 8 --height 8 --out " + dir + "/g",
                           {"frames 0:4", "sequence 2:8"});
}

TEST(FarmCli, RenderAndRunJsonIsTheSummaryOnStdoutAndCountsSkippedFrames) {
  std::string dir = test::scratchDir("farm_json");
  std::string render = "render checker --frames 0:3 --width 16 --height 12 --quiet --json - --out " + dir + "/g";
  test::CliResult first = test::runCli(render);
  ASSERT_EQ(first.exitCode, 0) << first.output;
  nlohmann::json a = nlohmann::json::parse(first.output);  // nothing but the JSON on stdout
  EXPECT_EQ(a["framesRendered"], 3);
  EXPECT_EQ(a["framesSkipped"], 0);
  nlohmann::json b = nlohmann::json::parse(test::runCli(render).output);
  EXPECT_EQ(b["framesRendered"], 0);
  EXPECT_EQ(b["framesSkipped"], 3);
  EXPECT_EQ(nlohmann::json::parse(test::runCli(render + " --force").output)["framesRendered"], 3);
  std::string run = "run checker --frames 0:3 --width 16 --height 12 -T 2 --quiet --json - --out " + dir + "/r";
  test::CliResult ran = test::runCli(run);
  ASSERT_EQ(ran.exitCode, 0) << ran.output;
  nlohmann::json r = nlohmann::json::parse(ran.output);
  EXPECT_EQ(r["outputFrames"].size(), 3u);
  EXPECT_EQ(r["framesSkipped"], 0);
  EXPECT_EQ(nlohmann::json::parse(test::runCli(run).output)["framesSkipped"], 3);
}

}  // namespace
}  // namespace pixtrace
