// The pixel-tracing filter on a skinned glTF model (Section 3.3.1, Eq. 8): tracing samples
// through the exact deformation must beat the same filter run on the rest pose.
#include <filesystem>
#include <fstream>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "pixtrace/core/image.h"
#include "pixtrace/eval/metrics.h"
#include "support/test_support.h"

namespace pixtrace {
namespace {

namespace fs = std::filesystem;

/// Mean-MSE PSNR (sRGB) of frames [begin, end) of `dir` against `ref`.
double sequencePsnr(const std::string& dir, const std::string& ref, int begin, int end) {
  double mse = 0;
  for (int f = begin; f < end; ++f) {
    std::string name = fmt::format("/frame_{:06d}.exr", f);
    mse += meanSquaredErrorSrgb(readImage(dir + name), readImage(ref + name));
  }
  return psnrFromMse(mse / (end - begin));
}

/// A copy of the G-buffer sequence whose manifest says no object deforms (the rest pose).
std::string withoutDeformation(const std::string& seq) {
  std::string copy = seq + "-rest";
  fs::remove_all(copy);
  fs::copy(seq, copy, fs::copy_options::recursive);
  nlohmann::json m = nlohmann::json::parse(std::ifstream(copy + "/manifest.json"));
  for (auto& o : m["scene"]["objects"]) o["deformer"] = {{"kind", "none"}};
  std::ofstream(copy + "/manifest.json") << m.dump();
  return copy;
}

TEST(FilterDeform, SkinnedModelIsTracedThroughItsDeformation) {
  std::string scene = test::sharedData("gltf/SimpleSkin/SimpleSkin.gltf");
  std::string dir = test::scratchDir("skin");
  std::string common = fmt::format("'{}' --width 64 --height 64 --quiet", scene);
  // Frames 8..11 (0.33-0.46 s): the upper half of the strip is bending fast.
  ASSERT_EQ(test::runCli(fmt::format("render {} --frames 0:20 --out {}/seq", common, dir)).exitCode, 0);
  ASSERT_EQ(test::runCli(fmt::format("reference {} --frames 8:12 --spp 64 --out {}/ref", common, dir)).exitCode, 0);
  ASSERT_EQ(test::runCli(fmt::format("reference {} --frames 8:12 --spp 1 --out {}/one", common, dir)).exitCode, 0);
  std::string rest = withoutDeformation(dir + "/seq");
  for (const std::string& seq : {dir + "/seq", rest})
    ASSERT_EQ(test::runCli(fmt::format("filter {} --window 8 --frames 8:12 --quiet --out {}-filtered", seq, seq)).exitCode, 0);
  double deformed = sequencePsnr(dir + "/seq-filtered", dir + "/ref", 8, 12);
  double restPose = sequencePsnr(rest + "-filtered", dir + "/ref", 8, 12);
  double oneSample = sequencePsnr(dir + "/one", dir + "/ref", 8, 12);
  RecordProperty("psnr_deformed", std::to_string(deformed));
  RecordProperty("psnr_rest_pose", std::to_string(restPose));
  EXPECT_GT(deformed, restPose + 5) << "deformed " << deformed << " dB, rest pose " << restPose << " dB";
  EXPECT_GT(deformed, oneSample + 3) << "the filter must improve on one sample per pixel (" << oneSample << " dB)";
}

}  // namespace
}  // namespace pixtrace
