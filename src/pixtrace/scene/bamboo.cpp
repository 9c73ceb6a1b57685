#include "pixtrace/scene/bamboo.h"

#include <cmath>

#include "pixtrace/core/random.h"
#include "pixtrace/scene/meshgen.h"

namespace pixtrace {

namespace {

constexpr double kPiD = 3.141592653589793;

/// Aerodynamic drag coefficients: a circular stem, and a leaf (fluttering, partly edge-on).
constexpr double kStemDrag = 1.2, kLeafDrag = 0.6;

/// An orthonormal pair perpendicular to the unit vector `axis`.
std::array<Vec3, 2> perpendiculars(Vec3 axis) {
  Vec3 helper = std::abs(axis.y) < 0.9f ? Vec3{0, 1, 0} : Vec3{1, 0, 0};
  Vec3 a = normalize(cross(helper, axis));
  return {a, cross(axis, a)};
}

/// Appends an open tube of `rings` + 1 rings of `sides` + 1 vertices (the seam doubled for uvs)
/// along `axis` from `root`; radius(s) gives the radius at arc length s. Rings are stored in order.
template <typename RadiusFn>
VertexBinding appendTube(Mesh& mesh, Vec3 root, Vec3 axis, float length, int sides, int rings, RadiusFn radius) {
  VertexBinding range;
  range.first = static_cast<uint32_t>(mesh.positions.size());
  auto [a, b] = perpendiculars(axis);
  for (int r = 0; r <= rings; ++r) {
    float s = length * r / rings;
    for (int k = 0; k <= sides; ++k) {
      float phi = 2 * kPi * k / sides;
      mesh.positions.push_back(root + axis * s + (a * std::cos(phi) + b * std::sin(phi)) * radius(s));
      mesh.uvs.push_back({s / length, float(k) / sides});
    }
  }
  for (int r = 0; r < rings; ++r)
    for (int k = 0; k < sides; ++k) {
      uint32_t i0 = range.first + r * (sides + 1) + k, i1 = i0 + 1, j0 = i0 + sides + 1, j1 = j0 + 1;
      mesh.triangles.push_back({i0, i1, j1});
      mesh.triangles.push_back({i0, j1, j0});
    }
  range.count = static_cast<uint32_t>(mesh.positions.size()) - range.first;
  return range;
}

/// Appends a lanceolate leaf from `base` along unit `direction`, its blade spanning `side`,
/// drooping under its own weight: 2 * stations - 1 triangles.
VertexBinding appendLeaf(Mesh& mesh, Vec3 base, Vec3 direction, Vec3 side, float length, float width, int stations) {
  VertexBinding range;
  range.first = static_cast<uint32_t>(mesh.positions.size());
  for (int i = 0; i < stations; ++i) {
    float u = float(i) / stations;
    float halfWidth = 0.5f * width * (0.15f + 0.85f * std::sin(kPi * u));
    Vec3 centre = base + direction * (length * u) + Vec3{0, -0.25f * length * u * u, 0};
    mesh.positions.push_back(centre - side * halfWidth);
    mesh.positions.push_back(centre + side * halfWidth);
    mesh.uvs.push_back({u, 0});
    mesh.uvs.push_back({u, 1});
  }
  mesh.positions.push_back(base + direction * length + Vec3{0, -0.25f * length, 0});
  mesh.uvs.push_back({1, 0.5f});
  for (int i = 0; i + 1 < stations; ++i) {
    uint32_t l0 = range.first + 2 * i, r0 = l0 + 1, l1 = l0 + 2, r1 = l0 + 3;
    mesh.triangles.push_back({l0, r0, r1});
    mesh.triangles.push_back({l0, r1, l1});
  }
  uint32_t tip = static_cast<uint32_t>(mesh.positions.size()) - 1;
  mesh.triangles.push_back({tip - 2, tip - 1, tip});
  range.count = static_cast<uint32_t>(mesh.positions.size()) - range.first;
  return range;
}

/// EI and rho A of a hollow circular tube of outer radius r and wall fraction f (f = 1: solid).
std::pair<double, double> tubeSection(double r, double f, double youngsModulus, double density) {
  double inner = r * (1 - f);
  double area = kPiD * (r * r - inner * inner), inertia = kPiD / 4 * (std::pow(r, 4) - std::pow(inner, 4));
  return {youngsModulus * inertia, density * area};
}

/// A unit direction at `azimuth` around +y and `elevation` above the horizontal.
Vec3 heading(float azimuth, float elevation) {
  return {std::cos(elevation) * std::cos(azimuth), std::sin(elevation), std::cos(elevation) * std::sin(azimuth)};
}

}  // namespace

Bamboo makeBamboo(const BambooParams& p, const WindModel& wind) {
  Rng rng(hashCombine(p.seed, 0xba3b00));
  Bamboo out;
  std::vector<BeamSpec> beams;
  std::vector<VertexBinding> culmBindings, leafBindings;

  float leanAzimuth = 2 * kPi * rng.uniform();
  BeamSpec culm;
  culm.root = p.base;
  culm.axis = heading(leanAzimuth, kPi / 2 - 0.06f * rng.uniform());
  culm.length = p.height;
  culm.dampingRatio = p.dampingRatio;
  float taper = 0.5f / p.height;
  auto culmRadius = [&](float s) { return p.culmRadius * (1 - taper * s); };
  // The uniform beam takes the section at mid-height; it also carries its branches' mass and drag.
  auto [culmEI, culmMass] = tubeSection(culmRadius(0.5f * p.height), p.wallFraction, p.youngsModulus, p.density);
  float branchRadius = 0.22f * p.culmRadius;
  auto [branchEI, branchMass] = tubeSection(branchRadius, 1.0, p.youngsModulus, p.density);
  double leafArea = 0.7 * p.leafLength * p.leafWidth * p.leavesPerBranch;
  double branchDrag = kStemDrag * 2 * branchRadius + kLeafDrag * leafArea / p.branchLength;
  double branchLoad = p.branches * p.branchLength / p.height;  // branch length per culm length
  culm.flexuralRigidity = culmEI;
  culm.massPerLength = culmMass + branchLoad * (branchMass + p.leafMassPerLength);
  culm.dragWidth = kStemDrag * 2 * culmRadius(0.5f * p.height) + branchLoad * branchDrag;
  beams.push_back(culm);
  VertexBinding trunk = appendTube(out.culm, culm.root, culm.axis, p.height, p.culmSides, p.culmRings, culmRadius);
  trunk.beam = 0;
  culmBindings.push_back(trunk);

  for (int i = 0; i < p.branches; ++i) {
    BeamSpec branch;
    branch.parent = 0;
    branch.parentS = p.height * (0.45 + 0.5 * (i + 0.5) / p.branches);
    branch.root = culm.root + culm.axis * float(branch.parentS);
    float azimuth = kPi * i + 0.6f * (rng.uniform() - 0.5f);  // alternate sides, as bamboo's nodes do
    branch.axis = heading(azimuth + 0.5f * kPi * (rng.uniform() - 0.5f), 0.35f + 0.4f * rng.uniform());
    branch.length = p.branchLength * (1.1 - 0.5 * double(i) / p.branches);
    branch.flexuralRigidity = branchEI;
    branch.massPerLength = branchMass + p.leafMassPerLength;
    branch.dampingRatio = p.dampingRatio;
    branch.dragWidth = branchDrag;
    uint32_t b = static_cast<uint32_t>(beams.size());
    beams.push_back(branch);
    float radius0 = branchRadius;
    float length = static_cast<float>(branch.length);
    VertexBinding stem = appendTube(out.culm, branch.root, branch.axis, length, p.branchSides, p.branchRings,
                                    [&](float s) { return radius0 * (1 - 0.6f * s / length); });
    stem.beam = b;
    culmBindings.push_back(stem);
    for (int k = 0; k < p.leavesPerBranch; ++k) {
      double s = branch.length * (0.3 + 0.7 * (k + 0.5) / p.leavesPerBranch);
      Vec3 base = branch.root + branch.axis * float(s);
      auto [a, c] = perpendiculars(branch.axis);
      float around = 2 * kPi * rng.uniform();
      Vec3 out1 = a * std::cos(around) + c * std::sin(around);
      Vec3 direction = normalize(branch.axis * 0.6f + out1 + Vec3{0, -0.5f, 0});
      Vec3 side = normalize(cross(direction, out1 + Vec3{0, 0.3f * (rng.uniform() - 0.5f), 0}));
      float size = 0.8f + 0.4f * rng.uniform();
      VertexBinding leaf = appendLeaf(out.leaves, base, direction, side, p.leafLength * size, p.leafWidth * size,
                                      p.leafStations);
      leaf.beam = b;
      leaf.rigidAt = s;
      leafBindings.push_back(leaf);
    }
  }
  computeVertexNormals(out.culm);
  computeVertexNormals(out.leaves);
  out.beamCount = static_cast<uint32_t>(beams.size());
  out.culmDeformer.kind = out.leafDeformer.kind = Deformer::Kind::ModalBeam;
  out.culmDeformer.modalBeams = std::make_shared<ModalBeamModel>(beams, wind, culmBindings);
  out.leafDeformer.modalBeams = std::make_shared<ModalBeamModel>(beams, wind, leafBindings);
  return out;
}

}  // namespace pixtrace
