// Scene stage: mesh generators, teapot and PLY loading, the JSON format (round trip and
// errors), built-in scenes, glTF import and the camera projection.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>

#include <gtest/gtest.h>

#include "pixtrace/core/error.h"
#include "pixtrace/core/random.h"
#include "pixtrace/scene/frame_positions.h"
#include "pixtrace/scene/meshgen.h"
#include "pixtrace/scene/scene_io.h"
#include "support/test_support.h"

namespace pixtrace {
namespace {

std::string errorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

/// Bitwise equality of two position lists (Vec3 has no operator==).
bool samePositions(const std::vector<Vec3>& a, const std::vector<Vec3>& b) {
  return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](Vec3 p, Vec3 q) {
           return p.x == q.x && p.y == q.y && p.z == q.z;
         });
}

std::string writeFile(const std::string& dir, const std::string& name, const std::string& text) {
  std::string path = dir + "/" + name;
  std::ofstream(path) << text;
  return path;
}

TEST(MeshGen, PlaneHasUpNormalsAndUnitUvSquare) {
  Mesh m = makePlane(4, 2, 3, 1);
  EXPECT_EQ(m.triangles.size(), 2u * 3 * 3);
  for (const auto& t : m.triangles) {
    Vec3 n = cross(m.positions[t[1]] - m.positions[t[0]], m.positions[t[2]] - m.positions[t[0]]);
    EXPECT_GT(n.y, 0) << "winding must give +y";
  }
  auto [lo, hi] = meshBounds(m);
  EXPECT_FLOAT_EQ(lo.x, -2); EXPECT_FLOAT_EQ(hi.x, 2);
  EXPECT_FLOAT_EQ(lo.z, -1); EXPECT_FLOAT_EQ(hi.z, 1);
  // uv (0,0) sits at x = -2, z = +1 (the near-left corner), uv (1,1) at the far-right corner.
  for (size_t i = 0; i < m.positions.size(); ++i) {
    EXPECT_NEAR(m.uvs[i].x, (m.positions[i].x + 2) / 4, 1e-6);
    EXPECT_NEAR(m.uvs[i].y, (1 - m.positions[i].z) / 2, 1e-6);
  }
}

TEST(MeshGen, SphereCountAndRadius) {
  Mesh m = makeUvSphere(2, 8, 16);
  EXPECT_EQ(m.triangles.size(), 2u * 16 * (8 - 1));  // pole triangles collapse to one per slice
  for (size_t i = 0; i < m.positions.size(); ++i) {
    EXPECT_NEAR(length(m.positions[i]), 2, 1e-5);
    EXPECT_NEAR(dot(m.normals[i], m.positions[i] / 2), 1, 1e-5);
  }
  for (const auto& t : m.triangles) {  // outward winding
    Vec3 c = (m.positions[t[0]] + m.positions[t[1]] + m.positions[t[2]]) / 3;
    EXPECT_GT(dot(cross(m.positions[t[1]] - m.positions[t[0]], m.positions[t[2]] - m.positions[t[0]]), c), 0);
  }
  EXPECT_GE(makeSphereWithTriangles(1, 10000).triangles.size(), 10000u);
  EXPECT_LT(makeSphereWithTriangles(1, 10000).triangles.size(), 11000u);
}

TEST(MeshGen, BoxAndCylinderAreClosedOutward) {
  for (const Mesh& m : {makeBox({1, 2, 3}), makeCylinder(0.5f, 2, 24, true)}) {
    // The divergence theorem: a closed outward mesh has positive volume sum(p0 . (p1 x p2)) / 6.
    double volume = 0;
    for (const auto& t : m.triangles)
      volume += dot(m.positions[t[0]], cross(m.positions[t[1]], m.positions[t[2]])) / 6.0;
    auto [lo, hi] = meshBounds(m);
    double boxVolume = (hi.x - lo.x) * (hi.y - lo.y) * (hi.z - lo.z);
    EXPECT_GT(volume, 0.7 * boxVolume) << m.name;
    EXPECT_LE(volume, boxVolume * 1.0001) << m.name;
  }
  EXPECT_EQ(makeBox({1, 1, 1}).triangles.size(), 12u);
}

TEST(MeshGen, TeapotIsTheNewellTeapot) {
  const int steps = 6;
  Mesh m = makeTeapot(steps);
  EXPECT_LE(m.triangles.size(), 32u * steps * steps * 2);
  EXPECT_GT(m.triangles.size(), 32u * steps * steps * 2 * 9 / 10);  // only pole slivers dropped
  auto [lo, hi] = meshBounds(m);
  // Newell's data (Z up) spans x in [-3, 3.43], y in [-2, 2], z in [0, 3.15]; we turned it Y up.
  EXPECT_NEAR(lo.x, -3.0, 0.05); EXPECT_NEAR(hi.x, 3.43, 0.05);
  EXPECT_NEAR(lo.y, 0.0, 0.01); EXPECT_NEAR(hi.y, 3.15, 0.01);
  EXPECT_NEAR(lo.z, -2.0, 0.05); EXPECT_NEAR(hi.z, 2.0, 0.05);
  for (const Vec3& n : m.normals) EXPECT_NEAR(length(n), 1, 1e-4);
  // Closed-ish: after welding coincident vertices, almost every edge has two faces.
  std::map<std::tuple<long, long, long>, uint32_t> weld;
  std::vector<uint32_t> id(m.positions.size());
  for (size_t i = 0; i < m.positions.size(); ++i) {
    auto key = std::make_tuple(std::lround(m.positions[i].x * 1e3), std::lround(m.positions[i].y * 1e3),
                               std::lround(m.positions[i].z * 1e3));
    id[i] = weld.emplace(key, static_cast<uint32_t>(weld.size())).first->second;
  }
  std::map<std::pair<uint32_t, uint32_t>, int> edges;
  for (const auto& t : m.triangles)
    for (int k = 0; k < 3; ++k) {
      uint32_t a = id[t[k]], b = id[t[(k + 1) % 3]];
      edges[{std::min(a, b), std::max(a, b)}]++;
    }
  size_t open = 0;
  for (const auto& [e, count] : edges) open += count == 1;
  EXPECT_LT(open, edges.size() / 20) << open << " boundary edges of " << edges.size();
}

// The filter recovers a rigid hit's (u, v) from its object-space point (FrameWindow gives
// the stored ones away): on the teapot's thin and tiny faces the round trip is close (its
// pole slivers, whose area is below 1e-6 of the squared longest edge, are left out).
TEST(Barycentrics, RecoveredFromThePointOnEveryTeapotFaceButItsSlivers) {
  const Mesh teapot = makeTeapot(6);
  Rng rng(3);
  double worst = 0;
  for (const auto& tri : teapot.triangles) {
    float u = rng.uniform(), v = rng.uniform();
    if (u + v > 1) u = 1 - u, v = 1 - v;
    const Vec3 a = teapot.positions[tri[0]], b = teapot.positions[tri[1]], c = teapot.positions[tri[2]];
    const float longest = std::max(length(b - a), length(c - a));
    if (length(cross(b - a, c - a)) < 1e-6f * longest * longest) continue;
    const Vec2 back = barycentricsOf(teapot.positions, tri, barycentricPoint(teapot.positions, tri, u, v));
    worst = std::max({worst, double(std::abs(back.x - u)), double(std::abs(back.y - v))});
  }
  EXPECT_LT(worst, 1e-4) << "a shading difference well below a texel (1.4e-5 measured)";
  EXPECT_GT(worst, 0) << "rounding shows: the recovery is computed, not copied";
}

TEST(MeshGen, BezierFileErrorsNameTheFile) {
  std::string dir = test::scratchDir("bezier");
  std::string path = writeFile(dir, "bad.patch", "1\n1,2,3\n");
  std::string what = errorOf([&] { loadBezierPatches(path, 4); });
  EXPECT_EQ(what.rfind(path + ": ", 0), 0u) << what;
  EXPECT_NE(what.find("16 indices"), std::string::npos) << what;
}

/// A 4x4 grid of control points in the plane z = 0 as one Newell patch file.
std::string flatPatchFile(const std::string& dir) {
  std::string text = "1\n1,2,3,4,5,6,7,8,9,10,11,12,13,14,15,16\n16\n";
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) text += std::to_string(i) + "," + std::to_string(j) + ",0\n";
  return writeFile(dir, "flat.patch", text);
}

TEST(MeshGen, BezierUpAxisDefaultsToZAndYKeepsTheFileAxes) {
  std::string dir = test::scratchDir("bezier-up");
  std::string file = flatPatchFile(dir);
  auto load = [&](const std::string& up) {
    nlohmann::json j = {{"meshes", {{{"generator", "bezier"}, {"file", file}, {"steps", 2}}}}};
    if (!up.empty()) j["meshes"][0]["up"] = up;
    return sceneFromJson(j, dir, "scene.json").meshes[0];
  };
  for (Vec3 p : load("").positions) EXPECT_NEAR(p.y, 0, 1e-6);   // the file's z = 0 plane is our y = 0 plane
  for (Vec3 p : load("z").positions) EXPECT_NEAR(p.y, 0, 1e-6);
  Mesh asIs = load("y");
  float maxY = 0;
  for (Vec3 p : asIs.positions) { EXPECT_NEAR(p.z, 0, 1e-6); maxY = std::max(maxY, p.y); }
  EXPECT_NEAR(maxY, 3, 1e-5);
  std::string what = errorOf([&] { load("x"); });
  EXPECT_NE(what.find("meshes[0].up: expected \"y\" or \"z\", got \"x\""), std::string::npos) << what;
}

TEST(MeshGen, ObjQuadIsTriangulatedWithItsUvsAndNormals) {
  std::string dir = test::scratchDir("obj");
  writeFile(dir, "quad.obj",
            "v 0 0 0\nv 1 0 0\nv 1 0 -1\nv 0 0 -1\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 0 1 0\n"
            "f 1/1/1 2/2/1 3/3/1 4/4/1\n");
  Scene s = sceneFromJson({{"meshes", {{{"file", "quad.obj"}}}}}, dir, "scene.json");
  const Mesh& m = s.meshes[0];
  EXPECT_EQ(m.positions.size(), 4u);
  EXPECT_EQ(m.triangles.size(), 2u);
  ASSERT_EQ(m.uvs.size(), 4u);
  for (size_t v = 0; v < 4; ++v) {  // each corner keeps its own uv: (x, -z)
    EXPECT_EQ(m.uvs[v].x, m.positions[v].x);
    EXPECT_EQ(m.uvs[v].y, -m.positions[v].z);
  }
  ASSERT_EQ(m.normals.size(), 4u);
  EXPECT_EQ(m.normals[0].y, 1);
  writeFile(dir, "bad.obj", "v 0 0 0\nv 1 0 0\nf 1 2 7\n");
  std::string what = errorOf([&] { sceneFromJson({{"meshes", {{{"file", "bad.obj"}}}}}, dir, "scene.json"); });
  EXPECT_NE(what.find("bad.obj"), std::string::npos) << what;
  EXPECT_EQ(what.find('\n'), std::string::npos) << what;
}

TEST(MeshGen, ObjFileIsASceneOnItsOwn) {
  std::string dir = test::scratchDir("obj-scene");
  std::string path = writeFile(dir, "tri.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  Scene s = loadScene(path);
  ASSERT_EQ(s.objects.size(), 1u);
  EXPECT_EQ(s.meshes[0].triangles.size(), 1u);
  EXPECT_EQ(s.lights.size(), 1u);
  // The default view looks at the triangle's centre.
  CameraState cam = s.evaluate(0, 64, 64).camera;
  Vec3 centre = cam.project({0.5f, 0.5f, 0});
  EXPECT_NEAR(centre.x, 32, 1e-3); EXPECT_NEAR(centre.y, 32, 1e-3);
}

TEST(MeshGen, StanfordBunnyPly) {
  // The bunny ships without a licence file, so the project does not copy it: it is read
  // from ../shared/data when that is present.
  if (!test::haveSharedData("meshes/stanford-bunny/bun_zipper.ply")) GTEST_SKIP() << "../shared/data has no bunny";
  Mesh m = loadPly(test::sharedData("meshes/stanford-bunny/bun_zipper.ply"));
  EXPECT_EQ(m.positions.size(), 35947u);
  EXPECT_EQ(m.triangles.size(), 69451u);
  auto [lo, hi] = meshBounds(m);
  EXPECT_NEAR(hi.x - lo.x, 0.156, 0.002);
  EXPECT_NEAR(hi.y - lo.y, 0.154, 0.002);
  EXPECT_NEAR(hi.z - lo.z, 0.121, 0.002);
  EXPECT_EQ(m.normals.size(), m.positions.size());
}

TEST(SceneJson, EveryBuiltinRoundTrips) {
  for (const BuiltinSceneInfo& info : builtinScenes()) {
    if (info.name.rfind("complexity-1m", 0) == 0 || info.name == "complexity-10m" || info.name == "complexity-100k")
      continue;  // same code path as complexity-1k, only bigger
    Scene s = builtinScene(info.name);
    nlohmann::json j = sceneToJson(s);
    Scene back = sceneFromJson(nlohmann::json::parse(j.dump()), "", "roundtrip.json");
    EXPECT_EQ(sceneToJson(back), j) << info.name;
    ASSERT_EQ(back.objects.size(), s.objects.size());
    for (float t : {0.f, 0.37f, 1.5f}) {
      FrameState a = s.evaluate(t, 64, 48), b = back.evaluate(t, 64, 48);
      for (size_t o = 0; o < s.objects.size(); ++o) EXPECT_EQ(a.objectToWorld[o], b.objectToWorld[o]) << info.name;
      EXPECT_EQ(a.camera.cameraToWorld, b.camera.cameraToWorld) << info.name;
      ASSERT_EQ(a.lights.size(), b.lights.size());
      for (size_t l = 0; l < a.lights.size(); ++l) EXPECT_TRUE(a.lights[l] == b.lights[l]) << info.name;
      for (size_t o = 0; o < s.objects.size(); ++o)
        EXPECT_TRUE(samePositions(s.objectPositions(static_cast<uint32_t>(o), t), back.objectPositions(static_cast<uint32_t>(o), t)));
    }
  }
}

TEST(SceneJson, FieldsSurviveTheRoundTrip) {
  Scene s = builtinScene("glass");
  s.objects[0].motion.interpolation = RigidAnimation::Interpolation::Step;
  s.objects[0].deformer.kind = Deformer::Kind::Wave;
  s.objects[0].deformer.amplitude = 0.25f;
  s.lights[0].kind = Light::Kind::Spot;
  s.lights[0].spotInnerDegrees = 11;
  s.materials[1].diffuse.kind = Texture::Kind::Fresnel;
  s.materials[1].diffuse.center = 0.3f;
  s.background = {0.1f, 0.2f, 0.3f};
  Scene b = sceneFromJson(sceneToJson(s), "", "fields.json");
  EXPECT_EQ(b.objects[0].motion.interpolation, RigidAnimation::Interpolation::Step);
  EXPECT_EQ(b.objects[0].deformer.kind, Deformer::Kind::Wave);
  EXPECT_FLOAT_EQ(b.objects[0].deformer.amplitude, 0.25f);
  EXPECT_EQ(b.lights[0].kind, Light::Kind::Spot);
  EXPECT_FLOAT_EQ(b.lights[0].spotInnerDegrees, 11);
  EXPECT_EQ(b.materials[1].diffuse.kind, Texture::Kind::Fresnel);
  EXPECT_FLOAT_EQ(b.materials[1].diffuse.center, 0.3f);
  const Material& glass = b.materials[s.objects[2].material];
  EXPECT_FLOAT_EQ(glass.ior, 1.5f);
  EXPECT_FLOAT_EQ(glass.transmission, 0.9f);
  EXPECT_FLOAT_EQ(b.background.z, 0.3f);
  EXPECT_EQ(b.maxDepth, 4);
  EXPECT_EQ(b.meshes[2].triangles, s.meshes[2].triangles);
}

TEST(SceneJson, WithoutMeshDataKeepsIndices) {
  Scene s = builtinScene("checker");
  nlohmann::json j = sceneToJson(s, false);
  EXPECT_FALSE(j.contains("meshes"));
  Scene b = sceneFromJson(j, "", "manifest.json");
  EXPECT_TRUE(b.meshes.empty());
  EXPECT_EQ(b.objects[2].mesh, s.objects[2].mesh);
}

TEST(SceneJson, HandWrittenFileWithGeneratorsAndShorthands) {
  std::string dir = test::scratchDir("json");
  std::string path = writeFile(dir, "tiny.json", R"({
    "name": "tiny", "fps": 30, "frameCount": 10, "width": 40, "height": 20,
    "meshes": [{"name": "floor", "generator": "plane", "size": [4, 4]},
               {"name": "tri", "positions": [0,0,0, 1,0,0, 0,1,0], "triangles": [0,1,2]}],
    "materials": [{"name": "red", "diffuse": [1, 0, 0]},
                  {"name": "chk", "diffuse": {"kind": "checker", "frequency": 4}}],
    "objects": [{"mesh": "floor", "material": "chk"},
                {"mesh": 1, "material": "red", "translation": [0, 1, 0], "axisAngle": [0, 1, 0, 90]}],
    "camera": {"eye": [{"time": 0, "value": [0, 2, 5]}, {"time": 1, "value": [1, 2, 5]}], "target": [0, 0, 0], "fovY": 50},
    "lights": [{"kind": "directional", "direction": [0, -1, 0], "intensity": 2}]
  })");
  Scene s = loadScene(path);
  EXPECT_EQ(s.name, "tiny");
  EXPECT_EQ(s.defaultWidth, 40);
  EXPECT_EQ(s.objects[0].material, 1u);
  EXPECT_EQ(s.materials[0].diffuse.colorA.x, 1);
  Vec3 moved = s.objects[1].motion.objectToWorld(0).point({1, 0, 0});
  EXPECT_NEAR(moved.x, 0, 1e-6); EXPECT_NEAR(moved.y, 1, 1e-6); EXPECT_NEAR(moved.z, -1, 1e-6);
  EXPECT_NEAR(s.evaluate(0.5f, 40, 20).camera.eye.x, 0.5f, 1e-6);
  EXPECT_EQ(s.lights[0].kind, Light::Kind::Directional);
}

TEST(SceneJson, MalformedFilesNameTheFileAndTheProblem) {
  std::string dir = test::scratchDir("bad");
  struct Case { const char* name; const char* text; const char* expect; };
  const Case cases[] = {
      {"syntax.json", "{\n  \"fps\": 24,\n  \"objects\": [ oops ]\n}", "line 3"},
      {"type.json", R"({"meshes": [{"generator": "box"}], "objects": [{"mesh": "box0"}]})", "objects[0].mesh"},
      {"range.json", R"({"meshes": [{"generator": "box"}], "objects": [{"mesh": 3}]})", "out of range"},
      {"key.json", R"({"fps": 24, "colour": [1, 0, 0]})", "colour: unknown key"},
      {"number.json", R"({"fps": "fast"})", "fps: expected a number"},
      {"generator.json", R"({"meshes": [{"generator": "torus"}]})", "unknown generator 'torus'"},
      {"mirror.json", R"({"materials": [{"mirror": 2}]})", "materials[0].mirror"},
  };
  for (const Case& c : cases) {
    std::string path = writeFile(dir, c.name, c.text);
    std::string what = errorOf([&] { loadScene(path); });
    EXPECT_EQ(what.rfind(path + ": ", 0), 0u) << c.name << ": " << what;
    EXPECT_NE(what.find(c.expect), std::string::npos) << c.name << ": " << what;
    EXPECT_EQ(what.find('\n'), std::string::npos) << "one line: " << what;
  }
  std::string missing = dir + "/nothing.json";
  EXPECT_EQ(errorOf([&] { loadScene(missing); }).rfind(missing + ": ", 0), 0u);
}

TEST(BuiltinScenes, UnknownNameListsTheKnownOnes) {
  std::string what = errorOf([] { loadScene("no-such-scene"); });
  EXPECT_NE(what.find("no-such-scene"), std::string::npos) << what;
  for (const char* name : {"checker", "steady", "teapot-shadow", "moving-light", "fresnel", "complexity-1m"})
    EXPECT_NE(what.find(name), std::string::npos) << what;
}

TEST(BuiltinScenes, AnimatedAsDescribed) {
  Scene teapot = builtinScene("teapot-shadow");
  auto teapotAt = [&](int f) { return teapot.evaluate(teapot.frameTime(f), 64, 64).objectToWorld[1]; };
  EXPECT_FALSE(teapotAt(4) == teapotAt(8)) << "moves before the stop";
  EXPECT_TRUE(teapotAt(26) == teapotAt(40)) << "still after the stop";
  EXPECT_TRUE(teapot.evaluate(0, 64, 64).objectToWorld[0] == teapot.evaluate(1.5f, 64, 64).objectToWorld[0]);

  Scene lamp = builtinScene("moving-light");
  LightState a = lamp.evaluate(0, 64, 64).lights[0], b = lamp.evaluate(lamp.frameTime(40), 64, 64).lights[0];
  EXPECT_GT(length(a.position - b.position), 1.f);
  EXPECT_GT(a.radiance.x, 2 * b.radiance.x) << "the lamp dims";

  Scene steady = builtinScene("steady");
  FrameState s0 = steady.evaluate(0, 64, 64), s1 = steady.evaluate(1, 64, 64);
  EXPECT_EQ(s0.camera.cameraToWorld, s1.camera.cameraToWorld);
  for (size_t o = 0; o < steady.objects.size(); ++o) EXPECT_EQ(s0.objectToWorld[o], s1.objectToWorld[o]);

  Scene flag = builtinScene("wave-flag");
  EXPECT_FALSE(samePositions(flag.objectPositions(2, 0), flag.objectPositions(2, 0.5f)));

  Scene sweep = builtinScene("complexity-10k");
  size_t triangles = 0;
  for (const Object& o : sweep.objects) triangles += sweep.meshes[o.mesh].triangles.size();
  EXPECT_GE(triangles, 10000u);
  EXPECT_LT(triangles, 13000u);
}

TEST(Camera, ProjectionRoundTripWorldPixelWorld) {
  Scene s = builtinScene("checker");
  for (float t : {0.f, 1.f}) {
    CameraState cam = s.evaluate(t, 96, 64).camera;
    for (Vec3 world : {Vec3{0.3f, 0.2f, -0.4f}, Vec3{-2, 1, 1}, Vec3{1.5f, 0, -3}}) {
      Vec3 pixel = cam.project(world);
      ASSERT_GT(pixel.z, 0);
      Vec3 dir = cam.rayDirection({pixel.x, pixel.y});
      Vec3 forward = normalize(cam.cameraToWorld.vector({0, 0, -1}));
      Vec3 back = cam.eye + dir * (pixel.z / dot(dir, forward));  // depth is along the view axis
      EXPECT_NEAR(back.x, world.x, 1e-4); EXPECT_NEAR(back.y, world.y, 1e-4); EXPECT_NEAR(back.z, world.z, 1e-4);
    }
    // The image centre looks at the target, the top-left corner up and to the left.
    Vec3 centre = cam.rayDirection({48, 32});
    Vec3 forward = normalize(cam.cameraToWorld.vector({0, 0, -1}));
    EXPECT_NEAR(dot(centre, forward), 1, 1e-6);
    Vec3 corner = cam.worldToCamera.vector(cam.rayDirection({0, 0}));
    EXPECT_LT(corner.x, 0); EXPECT_GT(corner.y, 0);
  }
}

TEST(Gltf, BoxAnimatedRotatesAndTranslates) {
  Scene s = loadScene(test::sharedData("gltf/BoxAnimated/BoxAnimated.glb"), {.warn = [](const std::string&) {}});
  ASSERT_EQ(s.objects.size(), 2u);
  // Node 2 (the inner box) rotates 180 degrees about x between t = 1.25 and 2.5 s.
  auto x = [&](size_t o, float t) { return s.evaluate(t, 8, 8).objectToWorld[o]; };
  int inner = -1;
  for (size_t o = 0; o < s.objects.size(); ++o)
    if (!(x(o, 1.25f) == x(o, 2.5f)) && x(o, 2.5f).vector({0, 1, 0}).y < 0) inner = static_cast<int>(o);
  ASSERT_GE(inner, 0) << "one object must rotate";
  Vec3 up0 = x(inner, 0).vector({0, 1, 0}), up1 = x(inner, 2.5f).vector({0, 1, 0});
  EXPECT_NEAR(up0.y, 1, 1e-4);
  EXPECT_NEAR(up1.y, -1, 1e-3);
  Vec3 upHalf = x(inner, 1.875f).vector({0, 1, 0});
  EXPECT_NEAR(std::abs(upHalf.z), 1, 1e-3);
  // Node 0 (its parent) translates up to y = 2.52 and back.
  float y0 = x(inner, 0).point({0, 0, 0}).y, yMax = 0;
  for (float t = 0; t < 3.7f; t += 0.1f) yMax = std::max(yMax, x(inner, t).point({0, 0, 0}).y);
  EXPECT_NEAR(y0, 0, 1e-4);
  EXPECT_GT(yMax, 1.0f);
  EXPECT_LE(yMax, 2.52f + 1e-3f);
  EXPECT_GT(s.frameCount, 24 * 3);
  EXPECT_FALSE(s.lights.empty());
}

TEST(Gltf, CameraAndStepInterpolation) {
  Scene cams = loadScene(test::sharedData("gltf/Cameras/Cameras.gltf"), {.warn = [](const std::string&) {}});
  EXPECT_NEAR(cams.camera.fovYDegrees.at(0), 0.7f * 180 / kPi, 1e-3);
  Vec3 eye = cams.evaluate(0, 8, 8).camera.eye;
  EXPECT_NEAR(eye.x, 0.5f, 1e-5); EXPECT_NEAR(eye.y, 0.5f, 1e-5); EXPECT_NEAR(eye.z, 3, 1e-5);

  Scene interp = loadScene(test::sharedData("gltf/InterpolationTest/InterpolationTest.glb"),
                           {.animation = "Step Scale", .warn = [](const std::string&) {}});
  // Its STEP scale channel changes the scale only at key times.
  const KeyframeSampler& step = interp.samplers.at(0);
  ASSERT_EQ(step.interpolation, KeyframeSampler::Interpolation::Step);
  ASSERT_GT(step.times.size(), 2u);
  float t0 = step.times[0], t1 = step.times[1];
  for (size_t o = 0; o < interp.objects.size(); ++o) {
    Mat4 a = interp.evaluate(t0 + 0.25f * (t1 - t0), 8, 8).objectToWorld[o];
    Mat4 b = interp.evaluate(t0 + 0.75f * (t1 - t0), 8, 8).objectToWorld[o];
    EXPECT_EQ(a, b) << "STEP holds its value between keys";
  }
}

TEST(Gltf, EmbeddedTextureSurvivesSerialisation) {
  Scene s = loadScene(test::sharedData("gltf/BoxTextured/BoxTextured.glb"));
  const Texture& tex = s.materials[s.objects[0].material].diffuse;
  ASSERT_EQ(tex.kind, Texture::Kind::Image);
  EXPECT_GT(tex.imageWidth, 0);
  Scene back = sceneFromJson(sceneToJson(s, false), "/somewhere/else", "manifest.json");
  const Texture& again = back.materials[s.objects[0].material].diffuse;
  ASSERT_EQ(again.kind, Texture::Kind::Image);
  EXPECT_EQ(*again.imageRgb, *tex.imageRgb);
  Vec3 a = tex.evaluate({0.3f, 0.6f}), b = again.evaluate({0.3f, 0.6f});
  EXPECT_EQ(a.x, b.x);
}

TEST(Gltf, CorruptFileNamesTheFile) {
  std::string dir = test::scratchDir("gltf");
  std::string path = dir + "/broken.glb";
  {
    std::ifstream in(test::sharedData("gltf/BoxAnimated/BoxAnimated.glb"), std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), {});
    std::ofstream(path, std::ios::binary) << bytes.substr(0, bytes.size() / 3);
  }
  std::string what = errorOf([&] { loadScene(path); });
  EXPECT_EQ(what.rfind(path + ": ", 0), 0u) << what;
  EXPECT_EQ(what.find('\n'), std::string::npos) << what;
}

}  // namespace
}  // namespace pixtrace
