// Bad input to every reader of untrusted files (G-buffer frames, manifest.json and
// geometry.bin, JSON scenes): each must be one clean pixtrace::Error that names the field and
// its value, never a crash, an unbounded allocation or undefined behaviour. The cases marked
// "fuzz:" are inputs the fuzz targets of tests/fuzz found (docs/RESULTS.md, "Fuzzing").
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <initializer_list>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "pixtrace/core/error.h"
#include "pixtrace/gbuffer/gbuffer_io.h"
#include "pixtrace/render/renderer.h"
#include "pixtrace/scene/meshgen.h"
#include "pixtrace/scene/scene_io.h"
#include "support/test_support.h"

using namespace pixtrace;
using nlohmann::json;

namespace {

// Expects `read` to throw pixtrace::Error whose message is one line holding every needle.
void expectErrorNaming(const std::function<void()>& read, std::initializer_list<std::string> needles) {
  try {
    read();
    ADD_FAILURE() << "accepted; expected an error naming " << *needles.begin();
  } catch (const Error& e) {
    std::string what = e.what();
    EXPECT_EQ(what.find('\n'), std::string::npos) << what;
    for (const std::string& needle : needles) EXPECT_NE(what.find(needle), std::string::npos) << what;
  }
}

// A small valid scene: a plane under one point light.
Scene smallScene() {
  Scene s;
  s.name = "small";
  s.meshes.push_back(makePlane(2, 2, 1));
  s.materials.push_back(Material{});
  Object o;
  o.name = "plate";
  s.objects.push_back(o);
  Light l;
  l.position.keys.push_back({0.f, Vec3{0, 3, 0}});
  s.lights.push_back(l);
  s.camera.eye.keys.push_back({0.f, Vec3{0, 2, 4}});
  return s;
}

EncodedManifest validManifest(int frames = 2) {
  Manifest m;
  m.scene = smallScene();
  m.width = 4;
  m.height = 4;
  for (int f = 0; f < frames; ++f) {
    m.frames.push_back(f);
    m.states.push_back(m.scene.evaluate(m.scene.frameTime(f), m.width, m.height, f));
  }
  return encodeManifest(m);
}

// Decodes the valid manifest after `edit` changed its JSON.
void decodeEdited(const std::function<void(json&)>& edit) {
  EncodedManifest encoded = validManifest();
  json doc = json::parse(encoded.json);
  edit(doc);
  encoded.json = doc.dump();
  decodeManifest(encoded, "seq", "seq/manifest.json");
}

// Parses a JSON scene: the small scene as JSON, after `edit`.
void sceneEdited(const std::function<void(json&)>& edit) {
  json doc = sceneToJson(smallScene());
  edit(doc);
  sceneFromJson(doc, ".", "scene.json");
}

}  // namespace

TEST(Hardening, ValidManifestAndSceneDecode) {
  EncodedManifest encoded = validManifest();
  Manifest m = decodeManifest(encoded, "seq", "seq/manifest.json");
  EXPECT_EQ(m.frames.size(), 2u);
  EXPECT_NO_THROW(sceneEdited([](json&) {}));
}

// --- geometry.bin ----------------------------------------------------------------------------

TEST(Hardening, MeshOffsetThatWrapsIsAnErrorNotAHeapOverflow) {
  expectErrorNaming([] { decodeEdited([](json& d) { d["geometry"]["meshes"][0]["offset"] = UINT64_MAX - 7; }); },
                    {"geometry.bin", "meshes[0] positions", "18446744073709551608"});
}

TEST(Hardening, NegativeMeshOffsetIsAnError) {
  expectErrorNaming([] { decodeEdited([](json& d) { d["geometry"]["meshes"][0]["offset"] = -8; }); },
                    {"manifest.json", "geometry.meshes[0].offset", "-8"});
}

TEST(Hardening, HugeVertexCountIsRefusedBeforeAllocating) {
  expectErrorNaming([] { decodeEdited([](json& d) { d["geometry"]["meshes"][0]["vertices"] = 1'000'000'000; }); },
                    {"geometry.bin", "positions", "1000000000"});
}

TEST(Hardening, VertexCountBeyond32BitIndicesIsAnError) {
  expectErrorNaming([] { decodeEdited([](json& d) { d["geometry"]["meshes"][0]["vertices"] = uint64_t(1) << 40; }); },
                    {"geometry.meshes[0].vertices", "1099511627776"});
}

TEST(Hardening, HugeTriangleCountIsRefusedBeforeAllocating) {
  expectErrorNaming([] { decodeEdited([](json& d) { d["geometry"]["meshes"][0]["triangles"] = uint64_t(1) << 62; }); },
                    {"geometry.bin", "triangles", "4611686018427387904"});
}

TEST(Hardening, TriangleIndexBeyondTheVertexCountIsAnError) {
  EncodedManifest encoded = validManifest();
  uint32_t bad = 77;  // the plane has 4 vertices; its first triangle index is the blob's last 24 bytes
  std::memcpy(encoded.geometry.data() + encoded.geometry.size() - 24, &bad, sizeof bad);
  expectErrorNaming([&] { decodeManifest(encoded, "seq", "seq/manifest.json"); },
                    {"geometry.bin", "triangle 0", "vertex index 77"});
}

TEST(Hardening, GeometrySizeDifferentFromTheManifestIsAnError) {
  EncodedManifest encoded = validManifest();
  encoded.geometry.resize(encoded.geometry.size() - 4);
  expectErrorNaming([&] { decodeManifest(encoded, "seq", "seq/manifest.json"); }, {"geometry.bin", "geometry.bytes"});
}

// --- manifest.json numbers ---------------------------------------------------------------------

TEST(Hardening, WidthThatOverflowsPixelCountsIsAnError) {
  expectErrorNaming([] { decodeEdited([](json& d) { d["width"] = 2147483647; }); },
                    {"manifest.json", "width", "2147483647", "16384"});
}

TEST(Hardening, ZeroHeightIsAnError) {
  expectErrorNaming([] { decodeEdited([](json& d) { d["height"] = 0; }); }, {"height", "0"});
}

TEST(Hardening, FpsBeyondFloatRangeIsAnError) {
  expectErrorNaming([] { decodeEdited([](json& d) { d["fps"] = 1e39; }); }, {"fps", "1e+39"});
}

TEST(Hardening, NegativeFpsIsAnError) {
  expectErrorNaming([] { decodeEdited([](json& d) { d["fps"] = -24; }); }, {"fps", "-24"});
}

TEST(Hardening, FractionalSlotCountIsAnError) {
  expectErrorNaming([] { decodeEdited([](json& d) { d["slots"] = 3.5; }); }, {"slots", "3.5"});
}

TEST(Hardening, NegativeSeedIsAnError) {
  expectErrorNaming([] { decodeEdited([](json& d) { d["seed"] = -1; }); }, {"seed", "-1"});
}

TEST(Hardening, NegativeTrackingEpochIsAnError) {
  expectErrorNaming([] { decodeEdited([](json& d) { d["trackingEpoch"] = -32; }); }, {"trackingEpoch", "-32"});
}

TEST(Hardening, ManifestWithoutATrackingEpochReadsAsOneAnchorAtFrameZero) {
  // Sequences written before tracking epochs were all anchored at frame 0: resuming one
  // must go on jittering the way its first frames were.
  EncodedManifest encoded = validManifest();
  json doc = json::parse(encoded.json);
  EXPECT_EQ(doc["trackingEpoch"], 0) << "a manifest records its epoch";
  doc["trackingEpoch"] = 32;
  encoded.json = doc.dump();
  EXPECT_EQ(decodeManifest(encoded, "seq", "seq/manifest.json").trackingEpoch, 32);
  doc.erase("trackingEpoch");
  encoded.json = doc.dump();
  EXPECT_EQ(decodeManifest(encoded, "seq", "seq/manifest.json").trackingEpoch, 0);
}

TEST(Hardening, HandlesThatLeaveNoFrameToOutputAreAnError) {
  // validManifest lists few frames: handles of half of them at each end leave none between.
  expectErrorNaming([] { decodeEdited([](json& d) { d["handles"] = static_cast<int>(d["frames"].size() / 2); }); },
                    {"handles", "no frame to output"});
  expectErrorNaming([] { decodeEdited([](json& d) { d["handles"] = -1; }); }, {"handles", "-1"});
}

TEST(Hardening, ManifestWithoutHandlesOutputsEveryFrame) {
  // Sequences written before handles output every frame they list.
  EncodedManifest encoded = validManifest(3);
  json doc = json::parse(encoded.json);
  doc.erase("handles");
  encoded.json = doc.dump();
  Manifest m = decodeManifest(encoded, "seq", "seq/manifest.json");
  EXPECT_EQ(m.handles, 0);
  EXPECT_EQ(m.outputFrames(), m.frames);
  doc["handles"] = 1;
  encoded.json = doc.dump();
  m = decodeManifest(encoded, "seq", "seq/manifest.json");
  ASSERT_EQ(m.outputFrames().size() + 2, m.frames.size());
  EXPECT_FALSE(m.isOutputFrame(m.frames.front()));
  EXPECT_TRUE(m.isOutputFrame(m.frames[1]));
  EXPECT_FALSE(m.isOutputFrame(m.frames.back()));
}

TEST(Hardening, ShadowMapSizeOutOfRangeIsAnError) {
  expectErrorNaming([] { decodeEdited([](json& d) { d["shadowMapSize"] = 100000; }); }, {"shadowMapSize", "100000"});
}

TEST(Hardening, NonFiniteCameraMatrixEntryIsAnError) {
  expectErrorNaming([] { decodeEdited([](json& d) { d["frames"][0]["camera"]["cameraToWorld"][3] = 1e39; }); },
                    {"frames[0].camera.cameraToWorld[3]", "1e+39"});
}

TEST(Hardening, SingularCameraMatrixIsAnError) {
  expectErrorNaming(
      [] { decodeEdited([](json& d) { d["frames"][1]["camera"]["cameraToWorld"] = std::vector<float>(16, 0.f); }); },
      {"frames[1].camera.cameraToWorld", "singular"});
}

TEST(Hardening, NullInAnObjectTransformIsAnError) {
  expectErrorNaming([] { decodeEdited([](json& d) { d["frames"][0]["objectToWorld"][0][5] = nullptr; }); },
                    {"frames[0].objectToWorld[0][5]", "null"});
}

TEST(Hardening, LightPositionBeyondFloatRangeIsAnError) {
  expectErrorNaming([] { decodeEdited([](json& d) { d["frames"][0]["lights"][0]["position"][1] = -1e300; }); },
                    {"frames[0].lights[0].position[1]", "-1e+300"});
}

TEST(Hardening, FrameNumberBeyondTheLimitIsAnError) {
  expectErrorNaming([] { decodeEdited([](json& d) { d["frames"][1]["frame"] = 1e10; }); }, {"frames[1].frame", "10000000000"});
}

TEST(Hardening, FramesOutOfOrderAreAnError) {
  expectErrorNaming([] { decodeEdited([](json& d) { d["frames"][1]["frame"] = 0; }); }, {"frames[1].frame", "0"});
}

TEST(Hardening, FrameWithAMissingObjectTransformIsAnError) {
  expectErrorNaming([] { decodeEdited([](json& d) { d["frames"][1]["objectToWorld"] = json::array(); }); },
                    {"frame 1", "0 object transforms"});
}

// --- JSON scenes ------------------------------------------------------------------------------

TEST(Hardening, CameraEyeOf1e308IsAnErrorNotAnEmbreeAbort) {
  expectErrorNaming([] { sceneEdited([](json& d) { d["camera"]["eye"] = {1e308, 0, 0}; }); },
                    {"scene.json", "camera.eye[0]", "1e+308"});
}

TEST(Hardening, TranslationBeyondFloatRangeIsAnError) {
  expectErrorNaming([] { sceneEdited([](json& d) { d["objects"][0] = {{"mesh", 0}, {"translation", {1e39, 0, 0}}}; }); },
                    {"objects[0].translation[0]", "1e+39"});
}

TEST(Hardening, HugeCheckerFrequencyIsAnError) {
  expectErrorNaming([] { sceneEdited([](json& d) { d["materials"][0]["diffuse"]["frequency"] = 1e30; }); },
                    {"materials[0].diffuse.frequency", "1e+30"});
}

TEST(Hardening, PlaneDivisionsAreBounded) {
  expectErrorNaming([] { sceneEdited([](json& d) { d["meshes"][0] = {{"generator", "plane"}, {"divisions", 1000000}}; }); },
                    {"meshes[0].divisions", "1000000", "1024"});
}

TEST(Hardening, SphereRingsAreBounded) {
  expectErrorNaming([] { sceneEdited([](json& d) { d["meshes"][0] = {{"generator", "sphere"}, {"rings", 100000}}; }); },
                    {"meshes[0].rings", "100000"});
}

TEST(Hardening, SphereTriangleCountIsBounded) {
  expectErrorNaming(
      [] { sceneEdited([](json& d) { d["meshes"][0] = {{"generator", "sphere"}, {"triangleCount", 2000000000}}; }); },
      {"meshes[0].triangleCount", "2000000000"});
}

TEST(Hardening, TeapotStepsAreBounded) {
  expectErrorNaming([] { sceneEdited([](json& d) { d["meshes"][0] = {{"generator", "teapot"}, {"steps", 5000}}; }); },
                    {"meshes[0].steps", "5000"});
}

TEST(Hardening, IntegerBeyond32BitsIsAnErrorNotATruncation) {
  expectErrorNaming(
      [] { sceneEdited([](json& d) { d["meshes"][0] = {{"generator", "plane"}, {"divisions", 4294967297ull}}; }); },
      {"meshes[0].divisions", "4294967297"});
}

TEST(Hardening, ImageWidthBeyond16384IsAnError) {
  expectErrorNaming([] { sceneEdited([](json& d) { d["width"] = 100000; }); }, {"width", "100000"});
}

TEST(Hardening, WindComponentsAreBounded) {
  Scene bamboo = builtinScene("bamboo");
  json doc = sceneToJson(bamboo);
  for (json& o : doc["objects"])
    if (o["deformer"]["kind"] == "modal-beam") o["deformer"]["modalBeams"]["wind"]["components"] = 1000000000;
  expectErrorNaming([&] { sceneFromJson(doc, ".", "scene.json"); }, {"wind.components", "1000000000"});
}

// --- Scene::validate (the guard for every loader, glTF included) --------------------------------

TEST(Hardening, ValidateNamesANonFiniteVertex) {
  Scene s = smallScene();
  s.meshes[0].positions[2].y = NAN;
  expectErrorNaming([&] { s.validate(); }, {"meshes[0] 'plane'.positions[2].y", "nan"});
}

TEST(Hardening, ValidateNamesATriangleIndexOutOfRange) {
  Scene s = smallScene();
  s.meshes[0].triangles[1][2] = 9;
  expectErrorNaming([&] { s.validate(); }, {"triangles[1]", "vertex index 9"});
}

TEST(Hardening, ValidateNamesAMaxDepthThatWouldOverflowTheSlotCount) {
  Scene s = smallScene();
  s.maxDepth = 40;
  expectErrorNaming([&] { s.validate(); }, {"maxDepth", "40"});
}

TEST(Hardening, ValidateNamesAHugeLightIntensity) {
  Scene s = smallScene();
  s.lights[0].intensity.keys.push_back({0.f, 1e30f});
  expectErrorNaming([&] { s.validate(); }, {"lights[0].intensity[0].value", "1e+30"});
}

// --- what no longer crashes -----------------------------------------------------------------------

TEST(Hardening, CheckerOfHugeFrequencyEvaluatesWithoutIntegerOverflow) {
  Texture t;
  t.kind = Texture::Kind::Checker;
  t.frequency = 1e6f;
  Vec3 c = t.evaluate({3e5f, -7e5f});  // uv * frequency far beyond int
  EXPECT_TRUE(c.x == t.colorA.x || c.x == t.colorB.x);
  t.frequency = 1;
  EXPECT_EQ(t.evaluate({0.5f, 0.5f}).x, t.colorA.x);  // the parity is the old one: check (0,0) is colour A
  EXPECT_EQ(t.evaluate({1.5f, 0.5f}).x, t.colorB.x);
  EXPECT_EQ(t.evaluate({-0.5f, 0.5f}).x, t.colorB.x);
}

TEST(Hardening, MeshWithoutTrianglesRendersAsBackground) {
  Scene s = smallScene();
  s.meshes[0].triangles.clear();
  s.meshes[0].positions.clear();
  s.meshes[0].normals.clear();
  s.meshes[0].uvs.clear();
  Renderer renderer(s);
  GBufferFrame frame = renderer.renderGBuffer(renderer.frameState(0, 4, 4), JitterMode::None, 1);
  for (uint32_t id : frame.nodes[0].objectId) EXPECT_EQ(id, kNone);
}

TEST(Hardening, CameraOnItsTargetStaysFinite) {
  Scene s = smallScene();
  s.camera.eye.keys = {{0.f, Vec3{1, 1, 1}}};
  s.camera.target.keys = {{0.f, Vec3{1, 1, 1}}};
  FrameState state = s.evaluate(0, 4, 4);
  for (float v : state.camera.worldToCamera.m) EXPECT_TRUE(std::isfinite(v));
}

// --- G-buffer frames ----------------------------------------------------------------------------

TEST(Hardening, NonFiniteMatrixInAFrameHeaderIsAnError) {
  std::string dir = test::scratchDir("hardening_matrix");
  GBufferFrame frame;
  frame.allocate(2, 2, 1, {0});
  OpticalMatrix m;
  m.objectId = 0;
  m.matrix.m[4] = INFINITY;  // written as JSON null
  frame.matrices.push_back(m);
  writeGBufferFrame(frameFilePath(dir, 0), frame);
  expectErrorNaming([&] { readGBufferFrame(frameFilePath(dir, 0)); }, {"frame_000000.exr", "pixtrace.matrices[0].matrix[4]", "null"});
}

// Writes a valid 2x2 one-slot G-buffer frame into a fresh folder; returns its bytes, to be
// corrupted and written back to `path`.
static std::string tinyFrameBytes(const std::string& folder, std::string& path) {
  GBufferFrame frame;
  frame.allocate(2, 2, 1, {0});
  path = frameFilePath(test::scratchDir(folder), 0);
  writeGBufferFrame(path, frame);
  return test::fileBytes(path);
}

TEST(Hardening, HeaderAttributeLargerThanTheFileIsRefusedBeforeOpenExrAllocatesIt) {
  // fuzz: OpenEXR allocated each attribute at its claimed size (up to 2 GB) before reading it.
  std::string path;
  std::string bytes = tinyFrameBytes("hardening_attribute", path);
  size_t type = bytes.find(std::string("chlist") + '\0');
  ASSERT_NE(type, std::string::npos);
  const char huge[4] = {'\xff', '\xff', '\xff', '\x7f'};
  bytes.replace(type + 7, 4, huge, 4);
  std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;
  expectErrorNaming([&] { readGBufferFrame(path); }, {"frame_000000.exr", "attribute channels", "2147483647"});
}

// OpenEXR reads a preview as width, height and 4 bytes per pixel whatever its size field says:
// one claiming 10^6 x 10^6 pixels in 12 bytes is refused before OpenEXR sizes it.
TEST(Hardening, APreviewWhosePixelsDisagreeWithItsSizeIsRefused) {
  std::string path;
  std::string bytes = tinyFrameBytes("hardening_preview", path);
  const char million[4] = {'\x40', '\x42', '\x0f', '\x00'};
  std::string preview = std::string("thumb\0preview\0", 14) + std::string("\x0c\0\0\0", 4) + std::string(million, 4) +
                        std::string(million, 4) + std::string(4, '\0');
  bytes.insert(8, preview);  // the first attribute of the header
  std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;
  expectErrorNaming([&] { readGBufferFrame(path); }, {"frame_000000.exr", "thumb", "1000000x1000000", "12 bytes"});
}

// fuzz_gbuffer_frame (session 5): a lineOrder attribute claiming 256 bytes. OpenEXR reads a
// lineOrder as its one byte, went on at the next byte and met an "attribute" claiming
// 1 685 024 256 bytes (16 s per execution in the fuzz build); every attribute of a fixed-size
// type must now claim that size.
TEST(GBufferHardening, AFixedSizeAttributeClaimingAnotherSizeIsRefusedBeforeOpenExrAllocates) {
  std::string dir = test::scratchDir("hardening_fixed_size") + "/seq";
  test::CliResult r = test::runCli("render checker --frames 0:2 --width 8 --height 6 --quiet --out " + dir);
  ASSERT_EQ(r.exitCode, 0) << r.output;
  std::filesystem::copy_file(std::string(PIXTRACE_SOURCE_DIR) + "/tests/fuzz/regressions/gbuffer_slow_lineorder_claims_256_bytes.exr",
                             dir + "/frame_000001.exr", std::filesystem::copy_options::overwrite_existing);
  test::expectCleanFailure("filter " + dir + " --window 2 --quiet --out " + dir + "-out",
                           {"frame_000001.exr", "lineOrder", "claims 256 bytes; the type has 1"});
}

// fuzz: glTF inputs that crashed the loader: GltfImporter::convertPrimitive let a
// std::out_of_range from vector::at escape; a key time of 5.8e25 overflowed the int frame
// count (UBSan); an image's bufferView ran past the binary chunk, and tinygltf handed the
// image loader a pointer beyond the buffer (ASan heap-buffer-overflow in loadImageChecked's
// PNG check). All are clean one-line errors now.
class GltfRegression : public testing::TestWithParam<const char*> {};

TEST_P(GltfRegression, IsACleanError) {
  std::string input = std::string(PIXTRACE_SOURCE_DIR) + "/tests/fuzz/regressions/" + GetParam();
  std::string path = test::scratchDir("hardening_gltf") + "/input.glb";
  std::filesystem::copy_file(input, path, std::filesystem::copy_options::overwrite_existing);
  expectErrorNaming([&] { loadScene(path); }, {"input.glb"});
}

// The bufferView is refused before any byte past the buffer is read (in a Release build the
// old code read them and, by chance, refused the image as "not a PNG or JPEG").
TEST(GltfHardening, AnImageViewPastItsBufferIsRefusedBeforeReadingIt) {
  std::string path = test::scratchDir("hardening_gltf_view") + "/input.glb";
  std::filesystem::copy_file(std::string(PIXTRACE_SOURCE_DIR) + "/tests/fuzz/regressions/gltf_asan_image_view_past_buffer.glb",
                             path, std::filesystem::copy_options::overwrite_existing);
  expectErrorNaming([&] { loadScene(path); }, {"input.glb", "images[0]", "runs past its buffer"});
}

INSTANTIATE_TEST_SUITE_P(Hardening, GltfRegression,
                         testing::Values("gltf_tinygltf_out_of_range.glb", "gltf_ubsan_loader_471.glb",
                                         "gltf_asan_image_view_past_buffer.glb"));

namespace pixtrace {
namespace {

// Found by fuzz_gbuffer_frame: a 4.9 KB frame whose channel list runs past its size field.
// OpenEXR reads a channel list up to its empty name, so it went on reading the next
// "attribute" from inside the list, with a string size our size check had never seen, and
// allocated and zero-filled 1.65 GB (5.7 s) before failing. The check now follows the list
// as OpenEXR does and refuses the mismatch at once.
TEST(GBufferHardening, AChannelListRunningPastItsSizeIsRefusedBeforeOpenExrAllocates) {
  std::string dir = test::scratchDir("hardening_frame_size") + "/seq";
  test::CliResult r = test::runCli("render checker --frames 0:2 --width 8 --height 6 --quiet --out " + dir);
  ASSERT_EQ(r.exitCode, 0) << r.output;
  std::filesystem::copy_file(std::string(PIXTRACE_SOURCE_DIR) + "/tests/fuzz/regressions/gbuffer_slow_compressible_huge_header.exr",
                             dir + "/frame_000001.exr", std::filesystem::copy_options::overwrite_existing);
  test::expectCleanFailure("filter " + dir + " --window 2 --quiet --out " + dir + "-out",
                           {"frame_000001.exr", "channel list does not end where its size says"});
}

// The other two slow units of the same campaign (1.7 KB and 2.2 KB, 1.7 s per execution in
// the fuzz build): one byte inserted into a channel name makes the list end one byte past its
// size, and OpenEXR, reading on from there, met an attribute of unknown type claiming
// 1 885 166 336 bytes, which it allocated (and ASan zero-filled and quarantined). The fix above
// refuses both at the channel list.
class GBufferSlowRegression : public testing::TestWithParam<const char*> {};

TEST_P(GBufferSlowRegression, IsRefusedAtTheChannelList) {
  std::string dir = test::scratchDir("hardening_slow_frame") + "/seq";
  test::CliResult r = test::runCli("render checker --frames 0:2 --width 8 --height 6 --quiet --out " + dir);
  ASSERT_EQ(r.exitCode, 0) << r.output;
  std::filesystem::copy_file(std::string(PIXTRACE_SOURCE_DIR) + "/tests/fuzz/regressions/" + GetParam(),
                             dir + "/frame_000001.exr", std::filesystem::copy_options::overwrite_existing);
  test::expectCleanFailure("filter " + dir + " --window 2 --quiet --out " + dir + "-out",
                           {"frame_000001.exr", "channel list does not end where its size says"});
}

INSTANTIATE_TEST_SUITE_P(Hardening, GBufferSlowRegression,
                         testing::Values("gbuffer_slow_channel_list_one_byte_long_a.exr",
                                         "gbuffer_slow_channel_list_one_byte_long_b.exr"));

}  // namespace
}  // namespace pixtrace
