// The scenes of the paper's remaining figures: `bamboo` (Fig. 11), `pond` (Fig. 14, also
// `pond-ripples`) and `curved-mirror`. They load, validate and render; the modal-beam
// deformer survives the JSON round trip and the G-buffer manifest bit for bit, so the filter
// evaluates the same deformation at t0 that the renderer drew (Section 3.3.1, Eq. 8).
#include <gtest/gtest.h>

#include "pixtrace/gbuffer/gbuffer_io.h"
#include "pixtrace/scene/modal_beam.h"
#include "pixtrace/scene/scene_io.h"
#include "support/test_support.h"

using namespace pixtrace;

namespace {

size_t triangleCount(const Scene& s) {
  size_t n = 0;
  for (const Object& o : s.objects) n += s.meshes[o.mesh].triangles.size();
  return n;
}

/// True if every deformed object of `a` has bitwise the same positions in `b` at time t.
void expectSameDeformation(const Scene& a, const Scene& b, float t) {
  ASSERT_EQ(a.objects.size(), b.objects.size());
  int deformed = 0;
  for (uint32_t o = 0; o < a.objects.size(); ++o) {
    if (!a.objects[o].deformer.active()) continue;
    ++deformed;
    ASSERT_TRUE(b.objects[o].deformer.active()) << a.objects[o].name;
    std::vector<Vec3> pa = a.objectPositions(o, t), pb = b.objectPositions(o, t);
    ASSERT_EQ(pa.size(), pb.size());
    for (size_t i = 0; i < pa.size(); ++i) {
      ASSERT_EQ(pa[i].x, pb[i].x) << a.objects[o].name << " vertex " << i;
      ASSERT_EQ(pa[i].y, pb[i].y);
      ASSERT_EQ(pa[i].z, pb[i].z);
    }
  }
  EXPECT_GT(deformed, 0);
}

}  // namespace

TEST(FigureScenes, LoadValidateAndRender) {
  for (const char* name : {"bamboo", "pond", "pond-ripples", "curved-mirror"}) {
    Scene s = builtinScene(name);
    EXPECT_NO_THROW(s.validate()) << name;
    std::string dir = test::scratchDir(name);
    test::CliResult r = test::runCli(std::string("render ") + name + " --frames 0:2 --width 32 --height 32 --quiet --out " + dir);
    EXPECT_EQ(r.exitCode, 0) << name << "\n" << r.output;
  }
}

TEST(FigureScenes, BambooSwaysWithModalBeamsOverASteadyPlate) {
  Scene s = builtinScene("bamboo");
  int beams = 0;
  for (uint32_t o = 0; o < s.objects.size(); ++o) {
    const Object& obj = s.objects[o];
    if (obj.name == "plate") {
      EXPECT_FALSE(obj.deformer.active());
      EXPECT_TRUE(obj.motion.objectToWorld(0) == obj.motion.objectToWorld(1.5f)) << "the plate is steady";
      continue;
    }
    ASSERT_EQ(obj.deformer.kind, Deformer::Kind::ModalBeam) << obj.name;
    beams = int(obj.deformer.modalBeams->beams().size());
    std::vector<Vec3> a = s.objectPositions(o, 0.5f), b = s.objectPositions(o, 0.55f);
    float moved = 0;
    for (size_t i = 0; i < a.size(); ++i) moved = std::max(moved, length(a[i] - b[i]));
    EXPECT_GT(moved, 1e-3f) << obj.name << " moves between frames";
  }
  EXPECT_GE(beams, 1 + 8) << "a trunk and its branches";
  EXPECT_EQ(s.lights.size(), 1u);
}

TEST(FigureScenes, PondHasTheFiguresPolygonCountAndAMirroringPlane) {
  Scene s = builtinScene("pond");
  EXPECT_GE(triangleCount(s), 115000u);
  bool water = false;
  for (const Object& o : s.objects)
    if (s.materials[o.material].mirror > 0) {
      water = true;
      EXPECT_EQ(s.meshes[o.mesh].triangles.size(), 2u) << "one planar quad, so the filter's beam matrices apply";
      EXPECT_FALSE(o.deformer.active()) << "ripples are off by default";
    }
  EXPECT_TRUE(water);
}

TEST(FigureScenes, CurvedMirrorIsAMovingMirrorSphere) {
  Scene s = builtinScene("curved-mirror");
  bool found = false;
  for (const Object& o : s.objects) {
    if (s.materials[o.material].mirror <= 0) continue;
    found = true;
    EXPECT_GT(s.meshes[o.mesh].triangles.size(), 1000u) << "a curved, finely tessellated mirror";
    EXPECT_FALSE(o.motion.objectToWorld(0) == o.motion.objectToWorld(1)) << "it moves";
  }
  EXPECT_TRUE(found);
}

TEST(FigureScenes, ModalBeamsSurviveTheJsonRoundTripExactly) {
  Scene s = builtinScene("bamboo");
  Scene back = sceneFromJson(sceneToJson(s), "", "round-trip");
  expectSameDeformation(s, back, 0.73f);
  EXPECT_EQ(sceneToJson(back).dump(), sceneToJson(s).dump());
}

TEST(FigureScenes, ManifestCarriesTheDeformationTheRendererUsed) {
  std::string dir = test::scratchDir("manifest");
  test::CliResult r = test::runCli("render bamboo --frames 0:2 --width 16 --height 16 --quiet --out " + dir);
  ASSERT_EQ(r.exitCode, 0) << r.output;
  Manifest m = readManifest(dir);
  expectSameDeformation(builtinScene("bamboo"), m.scene, 1.0f / 24);
  expectSameDeformation(builtinScene("bamboo"), m.scene, 0.4321f);
}

TEST(FigureScenes, MalformedModalBeamsNameTheProblem) {
  nlohmann::json j = sceneToJson(builtinScene("bamboo"));
  for (auto& o : j["objects"])
    if (o["deformer"]["kind"] == "modal-beam") o["deformer"]["modalBeams"]["beams"][0]["length"] = -2;
  try {
    sceneFromJson(j, "", "bad.json");
    FAIL() << "a negative beam length must be an error";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("bad.json: objects[1].deformer.modalBeams"), std::string::npos) << e.what();
  }
}
