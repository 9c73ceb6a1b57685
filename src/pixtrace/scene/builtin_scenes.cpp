// The built-in scenes, each built by a small function from the mesh generators.
// docs/SCENES.md describes what each is for (which figure or section of the paper).
#include <functional>
#include <map>

#include "pixtrace/core/error.h"
#include "pixtrace/core/random.h"
#include "pixtrace/scene/bamboo.h"
#include "pixtrace/scene/meshgen.h"
#include "pixtrace/scene/scene_io.h"

namespace pixtrace {

namespace {

uint32_t addMesh(Scene& s, Mesh mesh, const std::string& name) {
  mesh.name = name;
  s.meshes.push_back(std::move(mesh));
  return static_cast<uint32_t>(s.meshes.size() - 1);
}

uint32_t addMaterial(Scene& s, Material material) {
  s.materials.push_back(std::move(material));
  return static_cast<uint32_t>(s.materials.size() - 1);
}

Object& addObject(Scene& s, const std::string& name, uint32_t mesh, uint32_t material) {
  Object o;
  o.name = name;
  o.mesh = mesh;
  o.material = material;
  s.objects.push_back(o);
  return s.objects.back();
}

TransformKey key(float time, Vec3 translation, Quat rotation = {}, Vec3 scale = Vec3(1)) {
  TransformKey k;
  k.time = time;
  k.translation = translation;
  k.rotation = rotation;
  k.scale = scale;
  return k;
}

Quat degreesAbout(Vec3 axis, float degrees) { return Quat::fromAxisAngle(axis, degrees * kPi / 180.f); }

Texture constant(Vec3 color) {
  Texture t;
  t.kind = Texture::Kind::Constant;
  t.colorA = color;
  return t;
}

Texture pattern(Texture::Kind kind, Vec3 a, Vec3 b, float frequency) {
  Texture t;
  t.kind = kind;
  t.colorA = a;
  t.colorB = b;
  t.frequency = frequency;
  return t;
}

Material diffuse(const std::string& name, Texture texture, Vec3 specular = Vec3(0), float shininess = 32) {
  Material m;
  m.name = name;
  m.diffuse = std::move(texture);
  m.specular = specular;
  m.shininess = shininess;
  return m;
}

Light pointLight(const std::string& name, Vec3 position, float intensity) {
  Light l;
  l.name = name;
  l.kind = Light::Kind::Point;
  l.position.keys = {{0.f, position}};
  l.intensity.keys = {{0.f, intensity}};
  return l;
}

Light directionalLight(const std::string& name, Vec3 direction, float intensity) {
  Light l;
  l.name = name;
  l.kind = Light::Kind::Directional;
  l.direction.keys = {{0.f, normalize(direction)}};
  l.intensity.keys = {{0.f, intensity}};
  return l;
}

void staticCamera(Scene& s, Vec3 eye, Vec3 target, float fovY) {
  s.camera.eye.keys = {{0.f, eye}};
  s.camera.target.keys = {{0.f, target}};
  s.camera.fovYDegrees.keys = {{0.f, fovY}};
}

Scene baseScene(const std::string& name, float fps, int frameCount) {
  Scene s;
  s.name = name;
  s.fps = fps;
  s.frameCount = frameCount;
  s.defaultWidth = s.defaultHeight = 256;
  return s;
}

/// Seconds covered by the scene's default sequence.
float duration(const Scene& s) { return static_cast<float>(s.frameCount - 1) / s.fps; }

const Vec3 kLightCheck{0.85f, 0.85f, 0.8f}, kDarkCheck{0.15f, 0.15f, 0.18f};

Scene checkerScene() {
  Scene s = baseScene("checker", 24, 96);
  float end = duration(s);
  uint32_t ground = addMesh(s, makePlane(14, 14, 1, 1), "ground");
  uint32_t box = addMesh(s, makeBox(Vec3(0.45f)), "box");
  uint32_t sphere = addMesh(s, makeUvSphere(0.5f, 16, 32), "sphere");
  uint32_t checkerMat = addMaterial(s, diffuse("ground", pattern(Texture::Kind::Checker, kLightCheck, kDarkCheck, 14)));
  uint32_t red = addMaterial(s, diffuse("red", pattern(Texture::Kind::Stripes, {0.8f, 0.15f, 0.1f}, {0.9f, 0.8f, 0.2f}, 6),
                                         Vec3(0.3f), 40));
  uint32_t blue = addMaterial(s, diffuse("blue", pattern(Texture::Kind::Checker, {0.15f, 0.3f, 0.85f}, Vec3(0.9f), 8),
                                          Vec3(0.4f), 60));
  uint32_t green = addMaterial(s, diffuse("green", constant({0.2f, 0.7f, 0.25f})));
  addObject(s, "ground", ground, checkerMat);
  Object& slider = addObject(s, "sliding-box", box, red);
  slider.motion.keys = {key(0, {-2.2f, 0.45f, 0.6f}), key(end, {1.8f, 0.45f, 0.2f}, degreesAbout({0, 1, 0}, 120))};
  Object& roller = addObject(s, "rolling-sphere", sphere, blue);
  roller.motion.keys = {key(0, {1.2f, 0.5f, -1.8f}), key(end, {-0.6f, 0.5f, 0.4f})};
  roller.motion.spinAxis = {1, 0, 1};
  roller.motion.spinRate = 2.5f;
  Object& tumbler = addObject(s, "tumbling-box", box, green);
  tumbler.motion.keys = {key(0, {0.3f, 1.4f, -0.5f}, {}, Vec3(0.6f)),
                         key(end, {0.5f, 1.1f, 0.3f}, degreesAbout({1, 1, 0}, 180), Vec3(0.6f))};
  s.lights = {pointLight("key", {3, 7, 4}, 70), directionalLight("fill", {0.4f, -1, -0.3f}, 0.35f)};
  s.camera.eye.keys = {{0.f, {-2.5f, 3.2f, 6.5f}}, {end, {2.0f, 2.8f, 6.8f}}};
  s.camera.target.keys = {{0.f, {-0.3f, 0.4f, 0}}, {end, {0.3f, 0.4f, 0}}};
  s.camera.fovYDegrees.keys = {{0.f, 45.f}};
  s.maxDepth = 1;
  return s;
}

Scene steadyScene() {
  Scene s = baseScene("steady", 24, 96);
  uint32_t ground = addMesh(s, makePlane(16, 16, 1, 1), "ground");
  uint32_t wall = addMesh(s, makePlane(8, 4, 1, 1), "wall");
  uint32_t box = addMesh(s, makeBox({0.6f, 0.6f, 0.6f}), "box");
  uint32_t fine = addMaterial(s, diffuse("fine-checker", pattern(Texture::Kind::Checker, kLightCheck, kDarkCheck, 64)));
  Texture zone = pattern(Texture::Kind::Fresnel, Vec3(0.9f), Vec3(0.1f), 1500);
  zone.center = 0.5f;
  uint32_t zonePlate = addMaterial(s, diffuse("zone-plate", zone));
  uint32_t stripes = addMaterial(s, diffuse("stripes", pattern(Texture::Kind::Stripes, {0.9f, 0.6f, 0.2f}, {0.1f, 0.1f, 0.3f}, 24)));
  addObject(s, "ground", ground, fine);
  Object& back = addObject(s, "zone-plate-wall", wall, zonePlate);
  back.motion.keys = {key(0, {0, 2, -3}, degreesAbout({1, 0, 0}, 90))};
  Object& cube = addObject(s, "striped-box", box, stripes);
  cube.motion.keys = {key(0, {1.2f, 0.6f, 0.5f}, degreesAbout({0, 1, 0}, 30))};
  s.lights = {directionalLight("sun", {-0.5f, -1, -0.4f}, 0.9f)};
  staticCamera(s, {0, 2.2f, 6}, {0, 1, 0}, 45);
  s.maxDepth = 1;
  return s;
}

Scene teapotShadowScene() {
  Scene s = baseScene("teapot-shadow", 24, 48);
  float stop = 1.0f;  // seconds: the teapot stops dead at frame 24 (paper Fig. 10)
  uint32_t plate = addMesh(s, makePlane(7, 7, 1, 1), "plate");
  uint32_t teapot = addMesh(s, makeTeapot(8), "teapot");
  uint32_t plateMat = addMaterial(s, diffuse("plate", pattern(Texture::Kind::Checker, kLightCheck, {0.35f, 0.3f, 0.25f}, 16)));
  uint32_t pot = addMaterial(s, diffuse("porcelain", constant({0.85f, 0.75f, 0.6f}), Vec3(0.5f), 50));
  addObject(s, "plate", plate, plateMat);
  Object& t = addObject(s, "teapot", teapot, pot);
  const float scale = 0.35f, height = 0.9f;
  t.motion.keys = {key(0, {-1.3f, height, 0.2f}, degreesAbout({0, 1, 0}, -20), Vec3(scale)),
                   key(stop, {0.6f, height, -0.2f}, degreesAbout({0, 1, 0}, 40), Vec3(scale)),
                   key(duration(s), {0.6f, height, -0.2f}, degreesAbout({0, 1, 0}, 40), Vec3(scale))};
  Light spot;
  spot.name = "spot";
  spot.kind = Light::Kind::Spot;
  spot.position.keys = {{0.f, {0.8f, 6, 1.5f}}};
  spot.direction.keys = {{0.f, normalize(Vec3{-0.8f, -6, -1.5f})}};
  spot.intensity.keys = {{0.f, 40.f}};
  spot.spotInnerDegrees = 30;
  spot.spotOuterDegrees = 40;
  s.lights = {spot};
  staticCamera(s, {0, 4.2f, 6.2f}, {0, 0.3f, 0}, 42);
  s.maxDepth = 1;
  return s;
}

Scene movingLightScene() {
  Scene s = baseScene("moving-light", 24, 48);
  float end = duration(s);
  uint32_t ground = addMesh(s, makePlane(10, 10, 1, 1), "ground");
  uint32_t pillar = addMesh(s, makeCylinder(0.35f, 1.6f, 32, true), "pillar");
  uint32_t ball = addMesh(s, makeUvSphere(0.45f, 16, 32), "ball");
  uint32_t tiles = addMaterial(s, diffuse("tiles", pattern(Texture::Kind::Checker, kLightCheck, kDarkCheck, 10)));
  uint32_t stone = addMaterial(s, diffuse("stone", pattern(Texture::Kind::Stripes, {0.7f, 0.7f, 0.75f}, {0.4f, 0.4f, 0.5f}, 12)));
  uint32_t shiny = addMaterial(s, diffuse("shiny", constant({0.8f, 0.3f, 0.3f}), Vec3(0.6f), 80));
  addObject(s, "ground", ground, tiles);
  addObject(s, "pillar", pillar, stone).motion.keys = {key(0, {0, 0.8f, 0})};
  addObject(s, "ball", ball, shiny).motion.keys = {key(0, {1.3f, 0.45f, 0.9f})};
  Light lamp = pointLight("lamp", {-2.5f, 3, 1.5f}, 45);
  lamp.position.keys = {{0.f, {-2.5f, 3, 1.5f}}, {end * 0.5f, {0, 3.5f, 2.5f}}, {end, {2.5f, 2.5f, 0.5f}}};
  lamp.intensity.keys = {{0.f, 45.f}, {end, 12.f}};
  lamp.color = {1, 0.9f, 0.75f};
  s.lights = {lamp};
  staticCamera(s, {0, 4, 7}, {0, 0.5f, 0}, 45);
  s.maxDepth = 1;
  return s;
}

Scene fresnelScene() {
  Scene s = baseScene("fresnel", 24, 48);
  // The plane is 8 units wide (u in [0,1]), so u = 0.5 + (x - v t) / 8 and the image is
  // sin(k (x - v t)^2 / 64) with k the texture frequency: the moving Fresnel pattern of Section 4.
  const float width = 8, speed = 0.25f;
  uint32_t plane = addMesh(s, makePlane(width, 4, 1, 1), "fresnel-plane");
  Texture t = pattern(Texture::Kind::Fresnel, Vec3(1), Vec3(0), 25000);
  t.center = 0.5f;
  Material m = diffuse("fresnel", t);
  m.ambient = 1;  // no lights: the colour is the pattern itself
  uint32_t mat = addMaterial(s, m);
  Object& o = addObject(s, "fresnel-plane", plane, mat);
  Quat faceCamera = degreesAbout({1, 0, 0}, 90);  // plane normal +y -> +z, uv v -> +y
  o.motion.keys = {key(0, {0, 0, 0}, faceCamera), key(duration(s), {speed * duration(s), 0, 0}, faceCamera)};
  s.background = Vec3(0);
  staticCamera(s, {0, 0, 2.4142136f}, {0, 0, 0}, 45);  // 2 units visible across
  s.maxDepth = 1;
  return s;
}

Scene mirrorScene() {
  Scene s = baseScene("mirror", 24, 48);
  float end = duration(s);
  uint32_t floor = addMesh(s, makePlane(8, 8, 1, 1), "mirror-floor");
  uint32_t wall = addMesh(s, makePlane(8, 4, 1, 1), "wall");
  uint32_t tube = addMesh(s, makeCylinder(0.06f, 2.4f, 24, true), "tube");
  Material mirror = diffuse("mirror", constant({0.1f, 0.1f, 0.12f}), Vec3(0.0f));
  mirror.mirror = 0.85f;
  mirror.ambient = 0.02f;
  uint32_t mirrorMat = addMaterial(s, mirror);
  uint32_t wallMat = addMaterial(s, diffuse("wall", pattern(Texture::Kind::Checker, kLightCheck, {0.2f, 0.35f, 0.5f}, 8)));
  uint32_t tubeMat = addMaterial(s, diffuse("tube", pattern(Texture::Kind::Stripes, {0.9f, 0.5f, 0.1f}, {0.2f, 0.1f, 0.05f}, 10),
                                             Vec3(0.4f), 40));
  addObject(s, "mirror", floor, mirrorMat);
  addObject(s, "wall", wall, wallMat).motion.keys = {key(0, {0, 2, -3}, degreesAbout({1, 0, 0}, 90))};
  Quat lying = degreesAbout({0, 0, 1}, 90);  // cylinder axis y -> x
  Object& t = addObject(s, "tube", tube, tubeMat);
  t.motion.keys = {key(0, {-0.8f, 0.7f, 0.5f}, lying), key(end, {0.8f, 0.9f, -0.3f}, slerp(lying, degreesAbout({0, 1, 0}, 60), 0.5f))};
  s.lights = {pointLight("lamp", {2, 5, 3}, 45)};
  staticCamera(s, {0, 2.4f, 5.5f}, {0, 0.5f, 0}, 45);
  s.maxDepth = 3;
  return s;
}

Scene glassScene() {
  Scene s = baseScene("glass", 24, 48);
  float end = duration(s);
  uint32_t wall = addMesh(s, makePlane(10, 6, 1, 1), "backdrop");
  uint32_t floor = addMesh(s, makePlane(10, 10, 1, 1), "floor");
  uint32_t sphere = addMesh(s, makeUvSphere(0.8f, 32, 64), "glass-sphere");
  uint32_t backdrop = addMaterial(s, diffuse("backdrop", pattern(Texture::Kind::Checker, kLightCheck, {0.6f, 0.1f, 0.1f}, 12)));
  uint32_t floorMat = addMaterial(s, diffuse("floor", pattern(Texture::Kind::Stripes, Vec3(0.7f), Vec3(0.3f), 10)));
  Material glass = diffuse("glass", constant(Vec3(0)), Vec3(0.8f), 120);
  glass.transmission = 0.9f;
  glass.mirror = 0.1f;
  glass.ior = 1.5f;
  glass.ambient = 0;
  uint32_t glassMat = addMaterial(s, glass);
  addObject(s, "backdrop", wall, backdrop).motion.keys = {key(0, {0, 3, -2.5f}, degreesAbout({1, 0, 0}, 90))};
  addObject(s, "floor", floor, floorMat);
  Object& g = addObject(s, "glass-sphere", sphere, glassMat);
  g.motion.keys = {key(0, {-0.9f, 1.0f, 0.5f}), key(end, {0.9f, 1.0f, 0.5f})};
  s.lights = {pointLight("lamp", {2, 5, 4}, 50)};
  staticCamera(s, {0, 1.4f, 5.5f}, {0, 1.1f, 0}, 40);
  s.maxDepth = 4;
  return s;
}

Scene waveFlagScene() {
  Scene s = baseScene("wave-flag", 24, 48);
  uint32_t cloth = addMesh(s, makePlane(3, 2, 48, 1), "flag");
  uint32_t pole = addMesh(s, makeCylinder(0.05f, 3.2f, 16, true), "pole");
  uint32_t ground = addMesh(s, makePlane(10, 10, 1, 1), "ground");
  uint32_t flagMat = addMaterial(s, diffuse("flag", pattern(Texture::Kind::Checker, {0.9f, 0.9f, 0.9f}, {0.1f, 0.2f, 0.7f}, 12)));
  uint32_t poleMat = addMaterial(s, diffuse("pole", constant(Vec3(0.6f)), Vec3(0.5f), 60));
  uint32_t groundMat = addMaterial(s, diffuse("grass", pattern(Texture::Kind::Checker, {0.3f, 0.6f, 0.25f}, {0.2f, 0.45f, 0.2f}, 10)));
  addObject(s, "ground", ground, groundMat);
  addObject(s, "pole", pole, poleMat).motion.keys = {key(0, {-1.55f, 1.6f, 0})};
  Object& flag = addObject(s, "flag", cloth, flagMat);
  flag.motion.keys = {key(0, {0, 2.2f, 0}, degreesAbout({1, 0, 0}, 90))};
  flag.deformer.kind = Deformer::Kind::Wave;
  flag.deformer.axis = {0, 1, 0};           // along the flag's normal (object +y)
  flag.deformer.waveDirection = {1, 0, 0};  // travelling away from the pole
  flag.deformer.amplitude = 0.15f;
  flag.deformer.wavelength = 1.5f;
  flag.deformer.speed = 1.2f;
  s.lights = {directionalLight("sun", {-0.3f, -1, -0.6f}, 0.9f), pointLight("fill", {2, 3, 4}, 15)};
  staticCamera(s, {0.5f, 2.2f, 5.5f}, {0, 1.8f, 0}, 45);
  s.maxDepth = 1;
  return s;
}

/// Adds a bamboo's culm and leaves as two objects (one material each) deformed by its beams.
void addBamboo(Scene& s, const std::string& name, const BambooParams& params, const WindModel& wind,
               uint32_t culmMaterial, uint32_t leafMaterial) {
  Bamboo plant = makeBamboo(params, wind);
  addObject(s, name + "-culm", addMesh(s, std::move(plant.culm), name + "-culm"), culmMaterial).deformer =
      plant.culmDeformer;
  addObject(s, name + "-leaves", addMesh(s, std::move(plant.leaves), name + "-leaves"), leafMaterial).deformer =
      plant.leafDeformer;
}

Material bambooCulmMaterial() {
  return diffuse("culm", pattern(Texture::Kind::Stripes, {0.45f, 0.6f, 0.2f}, {0.3f, 0.42f, 0.12f}, 26), Vec3(0.25f), 30);
}

Material bambooLeafMaterial() {
  Material m = diffuse("leaf", constant({0.2f, 0.5f, 0.12f}), Vec3(0.1f), 20);
  m.ambient = 0.3f;  // stands in for the light that thin leaves let through
  return m;
}

/// The wind of the bamboo scenes: a breeze of the given mean speed (m/s) with Davenport gusts, seeded.
WindModel bambooWind(uint64_t seed, double meanSpeed) {
  WindModel w;
  w.direction = {1, 0, 0.35f};
  w.meanSpeed = meanSpeed;
  w.seed = seed;
  return w;
}

Scene bambooScene() {
  Scene s = baseScene("bamboo", 24, 48);
  uint32_t plate = addMesh(s, makePlane(5, 5, 1, 1), "plate");
  uint32_t plateMat = addMaterial(s, diffuse("plate", pattern(Texture::Kind::Checker, kLightCheck, {0.4f, 0.35f, 0.3f}, 16)));
  addObject(s, "plate", plate, plateMat);
  BambooParams params;
  params.seed = 7;
  addBamboo(s, "bamboo", params, bambooWind(11, 10), addMaterial(s, bambooCulmMaterial()), addMaterial(s, bambooLeafMaterial()));
  s.lights = {directionalLight("sun", {0.3f, -1, 0.45f}, 1.0f)};
  staticCamera(s, {0.8f, 3.6f, 7.6f}, {0.2f, 1.7f, 0}, 48);
  s.background = {0.55f, 0.65f, 0.8f};
  s.maxDepth = 1;
  return s;
}

/// Appends `part` to `mesh`, moved by `offset` (for building one mesh from several planes).
void appendMesh(Mesh& mesh, const Mesh& part, Vec3 offset) {
  uint32_t base = static_cast<uint32_t>(mesh.positions.size());
  for (Vec3 p : part.positions) mesh.positions.push_back(p + offset);
  mesh.normals.insert(mesh.normals.end(), part.normals.begin(), part.normals.end());
  mesh.uvs.insert(mesh.uvs.end(), part.uvs.begin(), part.uvs.end());
  for (auto t : part.triangles) mesh.triangles.push_back({t[0] + base, t[1] + base, t[2] + base});
}

/// Ground around a rectangular pond hole of pondX by pondZ centred at the origin, in a square of side `size`.
Mesh groundAroundPond(float size, float pondX, float pondZ) {
  Mesh ground;
  float side = 0.5f * (size - pondX), band = 0.5f * (size - pondZ);
  float uvPerMetre = 1.f / 1.5f;  // one texture check every 1.5 m / frequency
  appendMesh(ground, makePlane(side, size, 1, side * uvPerMetre), {-0.5f * (size - side), 0, 0});
  appendMesh(ground, makePlane(side, size, 1, side * uvPerMetre), {0.5f * (size - side), 0, 0});
  appendMesh(ground, makePlane(pondX, band, 1, pondX * uvPerMetre), {0, 0, -0.5f * (size - band)});
  appendMesh(ground, makePlane(pondX, band, 1, pondX * uvPerMetre), {0, 0, 0.5f * (size - band)});
  return ground;
}

constexpr float kPondX = 7, kPondZ = 3.4f;

/// The pond's grove: 16 bamboos on the far bank, a few on the near bank at the sides.
void addGrove(Scene& s) {
  uint32_t culm = addMaterial(s, bambooCulmMaterial()), leaf = addMaterial(s, bambooLeafMaterial());
  WindModel wind = bambooWind(23, 7);  // a lighter breeze: the grove's tall culms bend further
  Rng rng(2718);
  for (int i = 0; i < 16; ++i) {
    BambooParams p;
    p.seed = 100 + i;
    float x = -5.2f + 10.4f * (i + 0.3f + 0.4f * rng.uniform()) / 16;
    p.base = {x, 0, -0.5f * kPondZ - 0.6f - 2.2f * rng.uniform()};
    if (i % 5 == 2) p.base.z = 0.5f * kPondZ + 1.0f + 0.6f * rng.uniform();
    if (i % 5 == 2) p.base.x = (x < 0 ? -1.f : 1.f) * (0.5f * kPondX + 0.8f);
    p.height = 3.8f + 1.8f * rng.uniform();
    p.culmRadius = p.height * (0.0075f + 0.0015f * rng.uniform());  // taller culms are stouter
    p.culmSides = 16;
    p.culmRings = 64;
    p.branches = 14;
    p.branchRings = 10;
    p.leavesPerBranch = 30;
    addBamboo(s, "bamboo-" + std::to_string(i), p, wind, culm, leaf);
  }
}

/// Figure 14. With `ripples` the water is a 96 x 96 grid under a small travelling wave, so it
/// is no longer planar (no beam matrix); by default it is one flat quad.
Scene pondScene(bool ripples) {
  Scene s = baseScene(ripples ? "pond-ripples" : "pond", 24, 48);
  uint32_t water = addMesh(s, ripples ? makePlane(kPondX, kPondZ, 96, 1) : makePlane(kPondX, kPondZ, 1, 1), "water");
  uint32_t ground = addMesh(s, groundAroundPond(24, kPondX, kPondZ), "ground");
  Material waterMat = diffuse("water", constant({0.04f, 0.08f, 0.07f}), Vec3(0.3f), 200);
  waterMat.mirror = 0.7f;
  waterMat.ambient = 0.02f;
  uint32_t waterId = addMaterial(s, waterMat);
  uint32_t groundMat = addMaterial(s, diffuse("moss-and-gravel", pattern(Texture::Kind::Checker, {0.42f, 0.4f, 0.3f},
                                                                         {0.25f, 0.3f, 0.16f}, 8)));
  Object& pond = addObject(s, "water", water, waterId);
  pond.motion.keys = {key(0, {0, -0.01f, 0})};
  if (ripples) {
    pond.deformer.kind = Deformer::Kind::Wave;
    pond.deformer.axis = {0, 1, 0};
    pond.deformer.waveDirection = {0.8f, 0, 0.6f};
    pond.deformer.amplitude = 0.006f;
    pond.deformer.wavelength = 0.35f;
    pond.deformer.speed = 0.5f;
  }
  addObject(s, "ground", ground, groundMat);
  addGrove(s);
  s.lights = {directionalLight("sun", {0.5f, -1, 0.55f}, 1.0f)};
  staticCamera(s, {0.3f, 1.7f, 6.8f}, {0, 1.2f, -1.5f}, 50);
  s.background = {0.6f, 0.7f, 0.85f};
  s.maxDepth = 2;
  return s;
}

Scene curvedMirrorScene() {
  Scene s = baseScene("curved-mirror", 24, 48);
  float end = duration(s);
  uint32_t floor = addMesh(s, makePlane(10, 10, 1, 1), "floor");
  uint32_t wall = addMesh(s, makePlane(10, 5, 1, 1), "wall");
  uint32_t ball = addMesh(s, makeUvSphere(0.7f, 48, 96), "mirror-sphere");
  uint32_t floorMat = addMaterial(s, diffuse("floor", pattern(Texture::Kind::Checker, kLightCheck, kDarkCheck, 12)));
  uint32_t wallMat = addMaterial(s, diffuse("wall", pattern(Texture::Kind::Stripes, {0.85f, 0.55f, 0.2f}, {0.2f, 0.3f, 0.55f}, 16)));
  Material chrome = diffuse("chrome", constant({0.05f, 0.05f, 0.05f}), Vec3(0.5f), 200);
  chrome.mirror = 0.9f;
  chrome.ambient = 0.01f;
  uint32_t chromeMat = addMaterial(s, chrome);
  addObject(s, "floor", floor, floorMat);
  addObject(s, "wall", wall, wallMat).motion.keys = {key(0, {0, 2.5f, -3}, degreesAbout({1, 0, 0}, 90))};
  Object& sphere = addObject(s, "mirror-sphere", ball, chromeMat);
  sphere.motion.keys = {key(0, {-1.2f, 0.75f, 0.3f}), key(end, {1.2f, 0.9f, -0.2f})};
  sphere.motion.spinAxis = {0, 1, 0};
  sphere.motion.spinRate = 1.5f;  // invisible on a perfect sphere, but it moves every facet of the tessellation
  s.lights = {pointLight("lamp", {2, 5, 4}, 50), directionalLight("fill", {0.3f, -1, -0.5f}, 0.3f)};
  staticCamera(s, {0, 2.0f, 5.5f}, {0, 0.7f, 0}, 45);
  s.maxDepth = 3;
  return s;
}

/// A 4 x 4 grid of instances of one sphere (sharing one BLAS) on a ground plane, each under
/// its own rigid motion; the sphere is tessellated so the instances total `triangles`.
Scene complexityScene(const std::string& name, long triangles) {
  Scene s = baseScene(name, 24, 24);
  float end = duration(s);
  const int grid = 4;
  uint32_t ground = addMesh(s, makePlane(12, 12, 1, 1), "ground");
  uint32_t sphere = addMesh(s, makeSphereWithTriangles(0.4f, triangles / (grid * grid)), "sphere");
  uint32_t groundMat = addMaterial(s, diffuse("ground", pattern(Texture::Kind::Checker, kLightCheck, kDarkCheck, 12)));
  uint32_t ballMat = addMaterial(s, diffuse("ball", pattern(Texture::Kind::Stripes, {0.8f, 0.4f, 0.2f}, {0.2f, 0.3f, 0.7f}, 16),
                                             Vec3(0.3f), 40));
  addObject(s, "ground", ground, groundMat);
  for (int i = 0; i < grid * grid; ++i) {
    float x = (i % grid - 1.5f) * 1.1f, z = (i / grid - 1.5f) * 1.1f;
    Object& o = addObject(s, "sphere-" + std::to_string(i), sphere, ballMat);
    float dx = 0.25f * ((i % 3) - 1), dz = 0.25f * ((i % 2) ? 1.f : -1.f);
    o.motion.keys = {key(0, {x, 0.4f, z}), key(end, {x + dx, 0.4f, z + dz})};
    o.motion.spinAxis = {0, 1, 0.3f};
    o.motion.spinRate = 1.0f + 0.1f * i;
  }
  s.lights = {pointLight("key", {3, 6, 4}, 60)};
  staticCamera(s, {0, 4.5f, 6}, {0, 0.2f, 0}, 45);
  s.maxDepth = 1;
  return s;
}

struct BuiltinEntry {
  std::string description;
  std::function<Scene()> build;
};

const std::vector<std::pair<std::string, BuiltinEntry>>& registry() {
  static const std::vector<std::pair<std::string, BuiltinEntry>> entries = [] {
    std::vector<std::pair<std::string, BuiltinEntry>> e = {
        {"checker", {"checker-textured ground, boxes and a sphere under rigid motion, camera pan, 2 lights", checkerScene}},
        {"steady", {"static fine checker, zone-plate wall and striped box, static camera (Sec. 3.1)", steadyScene}},
        {"teapot-shadow", {"Newell teapot moving over a textured plate under a spot light, stops at frame 24 (Fig. 10)",
                           teapotShadowScene}},
        {"moving-light", {"a lamp that moves and dims over a static textured scene with shadow casters", movingLightScene}},
        {"fresnel", {"plane with sin(k(x - vt)^2) moving at constant speed, primary rays only (Sec. 4, Fig. 8)", fresnelScene}},
        {"mirror", {"a thin tube moving above a planar mirror (Fig. 12)", mirrorScene}},
        {"glass", {"a moving glass sphere refracting a checkered backdrop (Fig. 13)", glassScene}},
        {"wave-flag", {"a flag deformed by a travelling wave (Deformer::Wave, Sec. 3.3.1)", waveFlagScene}},
        {"bamboo", {"a bamboo swaying in a stochastic wind (modal beams) over a steady plate with its shadow (Fig. 11)",
                    bambooScene}},
        {"pond", {"a bamboo grove beside a mirroring pond, shadows on the ground, over 115K triangles (Fig. 14)",
                  [] { return pondScene(false); }}},
        {"pond-ripples", {"the pond with small travelling ripples on the water (a curved, deforming mirror)",
                          [] { return pondScene(true); }}},
        {"curved-mirror", {"a moving mirror sphere over a checkered floor (curved reflector, pencil tracing)",
                           curvedMirrorScene}},
    };
    const std::pair<const char*, long> sizes[] = {
        {"1k", 1000}, {"10k", 10000}, {"100k", 100000}, {"1m", 1000000}, {"10m", 10000000}};
    for (const auto& [suffix, triangles] : sizes) {
      std::string name = std::string("complexity-") + suffix;
      long count = triangles;
      e.push_back({name, {"16 moving instances of one sphere, about " + std::string(suffix) +
                              " triangles in total (scene-complexity sweep)",
                          [name, count] { return complexityScene(name, count); }}});
    }
    return e;
  }();
  return entries;
}

}  // namespace

std::vector<BuiltinSceneInfo> builtinScenes() {
  std::vector<BuiltinSceneInfo> out;
  for (const auto& [name, entry] : registry()) out.push_back({name, entry.description});
  return out;
}

Scene builtinScene(const std::string& name) {
  for (const auto& [known, entry] : registry())
    if (known == name) {
      Scene s = entry.build();
      s.validate();
      return s;
    }
  std::string names;
  for (const auto& [known, entry] : registry()) names += (names.empty() ? "" : ", ") + known;
  throw Error("unknown scene '" + name + "' (not a file; built-in scenes: " + names + ")");
}

}  // namespace pixtrace
