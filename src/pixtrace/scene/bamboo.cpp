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

/// Grows one plant: the culm first, then each branch followed by its leaves (the random
/// numbers are drawn in that order, so a seed always gives the same plant).
class BambooGrower {
 public:
  BambooGrower(const BambooParams& p, const WindModel& wind) : p_(p), wind_(wind), rng_(hashCombine(p.seed, 0xba3b00)) {
    auto [branchEI, branchMass] = tubeSection(branchRadius(), 1.0, p.youngsModulus, p.density);
    branchEI_ = branchEI;
    branchMass_ = branchMass;
    double leafArea = 0.7 * p.leafLength * p.leafWidth * p.leavesPerBranch;
    branchDrag_ = kStemDrag * 2 * branchRadius() + kLeafDrag * leafArea / p.branchLength;
  }

  Bamboo grow() {
    growCulm();
    for (int i = 0; i < p_.branches; ++i) growLeaves(growBranch(i));
    computeVertexNormals(out_.culm);
    computeVertexNormals(out_.leaves);
    out_.beamCount = static_cast<uint32_t>(beams_.size());
    out_.culmDeformer.kind = out_.leafDeformer.kind = Deformer::Kind::ModalBeam;
    out_.culmDeformer.modalBeams = std::make_shared<ModalBeamModel>(beams_, wind_, culmBindings_);
    out_.leafDeformer.modalBeams = std::make_shared<ModalBeamModel>(beams_, wind_, leafBindings_);
    return std::move(out_);
  }

 private:
  float branchRadius() const { return 0.22f * p_.culmRadius; }
  float culmRadius(float s) const { return p_.culmRadius * (1 - 0.5f * s / p_.height); }

  /// The culm: a tapered hollow tube, slightly leaning. As a uniform beam it takes the
  /// mid-height section and carries its branches' mass and drag (the coupling is one-way).
  void growCulm() {
    BeamSpec culm;
    culm.root = p_.base;
    float leanAzimuth = 2 * kPi * rng_.uniform();
    culm.axis = heading(leanAzimuth, kPi / 2 - 0.06f * rng_.uniform());
    culm.length = p_.height;
    culm.dampingRatio = p_.dampingRatio;
    auto [culmEI, culmMass] = tubeSection(culmRadius(0.5f * p_.height), p_.wallFraction, p_.youngsModulus, p_.density);
    double branchLoad = p_.branches * p_.branchLength / p_.height;  // branch length per culm length
    culm.flexuralRigidity = culmEI;
    culm.massPerLength = culmMass + branchLoad * (branchMass_ + p_.leafMassPerLength);
    culm.dragWidth = kStemDrag * 2 * culmRadius(0.5f * p_.height) + branchLoad * branchDrag_;
    beams_.push_back(culm);
    VertexBinding trunk = appendTube(out_.culm, culm.root, culm.axis, p_.height, p_.culmSides, p_.culmRings,
                                     [this](float s) { return culmRadius(s); });
    trunk.beam = 0;
    culmBindings_.push_back(trunk);
  }

  /// Branch i, clamped to the culm over its upper half, alternating sides as bamboo's nodes do.
  uint32_t growBranch(int i) {
    const BeamSpec& culm = beams_[0];
    BeamSpec branch;
    branch.parent = 0;
    branch.parentS = p_.height * (0.45 + 0.5 * (i + 0.5) / p_.branches);
    branch.root = culm.root + culm.axis * float(branch.parentS);
    float azimuth = kPi * i + 0.6f * (rng_.uniform() - 0.5f);
    branch.axis = heading(azimuth + 0.5f * kPi * (rng_.uniform() - 0.5f), 0.35f + 0.4f * rng_.uniform());
    branch.length = p_.branchLength * (1.1 - 0.5 * double(i) / p_.branches);
    branch.flexuralRigidity = branchEI_;
    branch.massPerLength = branchMass_ + p_.leafMassPerLength;
    branch.dampingRatio = p_.dampingRatio;
    branch.dragWidth = branchDrag_;
    uint32_t b = static_cast<uint32_t>(beams_.size());
    beams_.push_back(branch);
    float radius0 = branchRadius(), length = static_cast<float>(branch.length);
    VertexBinding stem = appendTube(out_.culm, branch.root, branch.axis, length, p_.branchSides, p_.branchRings,
                                    [&](float s) { return radius0 * (1 - 0.6f * s / length); });
    stem.beam = b;
    culmBindings_.push_back(stem);
    return b;
  }

  /// The leaves of branch b, drooping from its outer 70%, each rigid on the branch's section.
  void growLeaves(uint32_t b) {
    const BeamSpec& branch = beams_[b];
    auto [a, c] = perpendiculars(branch.axis);
    for (int k = 0; k < p_.leavesPerBranch; ++k) {
      double s = branch.length * (0.3 + 0.7 * (k + 0.5) / p_.leavesPerBranch);
      Vec3 base = branch.root + branch.axis * float(s);
      float around = 2 * kPi * rng_.uniform();
      Vec3 outward = a * std::cos(around) + c * std::sin(around);
      Vec3 direction = normalize(branch.axis * 0.6f + outward + Vec3{0, -0.5f, 0});
      Vec3 side = normalize(cross(direction, outward + Vec3{0, 0.3f * (rng_.uniform() - 0.5f), 0}));
      float size = 0.8f + 0.4f * rng_.uniform();
      VertexBinding leaf =
          appendLeaf(out_.leaves, base, direction, side, p_.leafLength * size, p_.leafWidth * size, p_.leafStations);
      leaf.beam = b;
      leaf.rigidAt = s;
      leafBindings_.push_back(leaf);
    }
  }

  const BambooParams& p_;
  const WindModel& wind_;
  Rng rng_;
  double branchEI_ = 0, branchMass_ = 0, branchDrag_ = 0;
  Bamboo out_;
  std::vector<BeamSpec> beams_;
  std::vector<VertexBinding> culmBindings_, leafBindings_;
};

}  // namespace

Bamboo makeBamboo(const BambooParams& params, const WindModel& wind) { return BambooGrower(params, wind).grow(); }

}  // namespace pixtrace
