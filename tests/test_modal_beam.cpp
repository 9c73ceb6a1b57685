// The modal-beam model of the swaying bamboo (modal_beam.h) against analytic answers:
// cantilever boundary conditions and frequency ratios, the wind spectrum's variance, the
// closed-form modal response, determinism for a seed and continuity in t.
#include <cmath>

#include <gtest/gtest.h>

#include "pixtrace/core/error.h"
#include "pixtrace/scene/bamboo.h"
#include "pixtrace/scene/modal_beam.h"

using namespace pixtrace;

namespace {

/// One vertical 4 m beam with a branch clamped at 3 m, under the default wind.
ModalBeamModel twoBeams(uint64_t windSeed = 5, std::vector<VertexBinding> bindings = {}) {
  BeamSpec trunk;
  trunk.length = 4;
  trunk.flexuralRigidity = 2000;
  trunk.massPerLength = 1.2;
  trunk.dragWidth = 0.1;
  BeamSpec branch = trunk;
  branch.root = {0, 3, 0};
  branch.axis = normalize(Vec3{1, 1, 0});
  branch.length = 1;
  branch.flexuralRigidity = 20;
  branch.massPerLength = 0.3;
  branch.parent = 0;
  branch.parentS = 3;
  WindModel wind;
  wind.seed = windSeed;
  return ModalBeamModel({trunk, branch}, wind, std::move(bindings));
}

double maxDistance(const std::vector<Vec3>& a, const std::vector<Vec3>& b) {
  double d = 0;
  for (size_t i = 0; i < a.size(); ++i) d = std::max<double>(d, length(a[i] - b[i]));
  return d;
}

}  // namespace

TEST(CantileverModes, ClampedAtTheRootFreeAtTheTip) {
  const double L = 2.5, h = 1e-3;
  for (int n = 0; n < kBeamModes; ++n) {
    EXPECT_NEAR(cantileverMode(n, 0, L), 0, 1e-12) << "mode " << n << ": displacement at the root";
    EXPECT_NEAR(cantileverModeSlope(n, 0, L), 0, 1e-12) << "mode " << n << ": slope at the root";
    // Free end: no bending moment (phi'') and no shear (phi'''), by finite differences of the slope.
    double d2 = (cantileverModeSlope(n, L, L) - cantileverModeSlope(n, L - h, L)) / h;
    double d3 = (cantileverModeSlope(n, L, L) - 2 * cantileverModeSlope(n, L - h, L) + cantileverModeSlope(n, L - 2 * h, L)) / (h * h);
    double scale = std::pow(kCantileverBetaL[n] / L, 2);
    EXPECT_NEAR(d2 / scale, 0, 0.01) << "mode " << n << ": moment at the tip";
    EXPECT_NEAR(d3 / (scale * kCantileverBetaL[n] / L), 0, 0.05) << "mode " << n << ": shear at the tip";
    EXPECT_NEAR(std::abs(cantileverMode(n, L, L)), 2.0, 1e-9) << "textbook normalisation";
  }
}

TEST(CantileverModes, SlopeIsTheDerivativeOfTheShape) {
  const double L = 3, h = 1e-5;
  for (int n = 0; n < kBeamModes; ++n)
    for (double s : {0.3, 1.5, 2.9})
      EXPECT_NEAR((cantileverMode(n, s + h, L) - cantileverMode(n, s - h, L)) / (2 * h), cantileverModeSlope(n, s, L), 1e-6);
}

TEST(CantileverModes, ModesAreOrthogonal) {
  const double L = 2;
  const int steps = 2000;
  for (int m = 0; m < kBeamModes; ++m)
    for (int n = m + 1; n < kBeamModes; ++n) {
      double sum = 0;
      for (int i = 0; i < steps; ++i) {
        double s = (i + 0.5) * L / steps;
        sum += cantileverMode(m, s, L) * cantileverMode(n, s, L) * L / steps;
      }
      EXPECT_NEAR(sum / L, 0, 1e-5) << "modes " << m << " and " << n;
    }
}

TEST(CantileverModes, FrequenciesFollowStiffnessAndMass) {
  double w1 = cantileverFrequency(0, 4, 2000, 1.2), w2 = cantileverFrequency(1, 4, 2000, 1.2);
  double w3 = cantileverFrequency(2, 4, 2000, 1.2);
  EXPECT_NEAR(w2 / w1, 6.267, 0.001);
  EXPECT_NEAR(w3 / w1, 17.548, 0.001);
  EXPECT_NEAR(w1, 1.8751040687 * 1.8751040687 * std::sqrt(2000 / (1.2 * 256.0)), 1e-9);
  EXPECT_NEAR(cantileverFrequency(0, 4, 8000, 1.2) / w1, 2.0, 1e-12) << "omega ~ sqrt(EI)";
  EXPECT_NEAR(cantileverFrequency(0, 8, 2000, 1.2) / w1, 0.25, 1e-12) << "omega ~ 1 / L^2";
}

TEST(Wind, SynthesisedVarianceMatchesTheDavenportSpectrum) {
  WindModel wind;
  wind.components = 400;
  std::vector<WindComponent> c = synthesiseWind(wind);
  double synthesised = 0;
  for (const WindComponent& k : c) synthesised += 0.5 * k.amplitudeU * k.amplitudeU;
  double integral = 0;  // the spectrum integrated over the band in log steps
  const int steps = 20000;
  double r = std::log(wind.maxFrequency / wind.minFrequency);
  for (int i = 0; i < steps; ++i) {
    double f = wind.minFrequency * std::exp(r * (i + 0.5) / steps);
    integral += davenportSpectrum(f, wind.meanSpeed, wind.surfaceDrag) * f * r / steps;
  }
  EXPECT_NEAR(synthesised / integral, 1.0, 0.03);
  // Davenport: the whole spectrum integrates to about 6 kappa U^2; the band holds most of it.
  EXPECT_LT(integral, 6.1 * wind.surfaceDrag * wind.meanSpeed * wind.meanSpeed);
  EXPECT_GT(integral, 0.3 * 6 * wind.surfaceDrag * wind.meanSpeed * wind.meanSpeed);
}

TEST(Wind, SameSeedSameWindOtherSeedOtherWind) {
  WindModel a, b;
  b.seed = a.seed + 1;
  auto ua = turbulence(synthesiseWind(a), 1.3), ua2 = turbulence(synthesiseWind(a), 1.3);
  auto ub = turbulence(synthesiseWind(b), 1.3);
  EXPECT_EQ(ua, ua2);
  EXPECT_NE(ua, ub);
}

TEST(ModalBeam, RootStaysClampedAndLevelAtEveryInstant) {
  ModalBeamModel m = twoBeams();
  for (double t : {0.0, 0.4, 1.7}) {
    Mat4 root = m.sectionTransform(0, 0, t);
    EXPECT_EQ(root.point({0, 0, 0}).x, 0.f);
    EXPECT_NEAR(length(root.point({0.1f, 0, 0}) - Vec3{0.1f, 0, 0}), 0, 1e-7) << "no rotation at the clamp";
    EXPECT_GT(length(m.deflection(0, 4, t)), 1e-3) << "the tip does move";
  }
}

TEST(ModalBeam, MeanWindDeflectionMatchesTheUniformLoadFormula) {
  // Without turbulence the response is static: w(L) = q L^4 / (8 EI) with q = 0.5 rho CdD U^2.
  BeamSpec beam;
  beam.length = 4;
  beam.flexuralRigidity = 2000;
  beam.massPerLength = 1.2;
  beam.dragWidth = 0.1;
  WindModel calm;
  calm.surfaceDrag = 0;  // no turbulence
  ModalBeamModel m({beam}, calm, {});
  double q = 0.5 * calm.airDensity * beam.dragWidth * calm.meanSpeed * calm.meanSpeed;
  double expected = q * std::pow(4.0, 4) / (8 * 2000);
  Vec3 tip = m.deflection(0, 4, 0.7);
  EXPECT_NEAR(tip.x, expected, 0.01 * expected) << "three modes give the static tip deflection to 1%";
  EXPECT_NEAR(tip.y, 0, 1e-9);
}

TEST(ModalBeam, BranchRidesOnTheTrunkAtItsAttachment) {
  ModalBeamModel m = twoBeams();
  for (double t : {0.2, 1.1}) {
    Mat4 trunkAt3 = m.sectionTransform(0, 3, t), branchRoot = m.sectionTransform(1, 0, t);
    Vec3 probe{0.3f, 3.2f, -0.1f};
    EXPECT_LT(length(trunkAt3.point(probe) - branchRoot.point(probe)), 1e-5) << "same position and rotation";
  }
}

TEST(ModalBeam, DeterministicForASeedAndDifferentForAnother) {
  std::vector<Vec3> rest;
  for (int i = 0; i <= 40; ++i) rest.push_back({0.02f, 0.1f * i, 0});
  std::vector<VertexBinding> bind{{0, 41, 0, -1}};
  auto a = twoBeams(5, bind).deform(rest, 0.9), b = twoBeams(5, bind).deform(rest, 0.9);
  auto c = twoBeams(6, bind).deform(rest, 0.9);
  EXPECT_EQ(maxDistance(a, b), 0.0);
  EXPECT_GT(maxDistance(a, c), 1e-3);
}

TEST(ModalBeam, DeformationIsContinuousInTime) {
  std::vector<Vec3> rest;
  for (int i = 0; i <= 40; ++i) rest.push_back({0.02f, 0.1f * i, 0});
  ModalBeamModel m = twoBeams(5, {{0, 41, 0, -1}});
  double dt = 1e-4, worst = 0;
  for (double t = 0; t < 2; t += 0.05) worst = std::max(worst, maxDistance(m.deform(rest, t), m.deform(rest, t + dt)));
  // A tip speed of a few m/s at most: moving 1e-4 s can move a vertex by well under a millimetre.
  EXPECT_LT(worst, 1e-3);
  EXPECT_GT(maxDistance(m.deform(rest, 0), m.deform(rest, 0.5)), 10 * worst) << "it does move over time";
}

TEST(ModalBeam, RigidBindingsMoveAsOneBody) {
  std::vector<Vec3> leaf{{1.f, 3.7f, 0}, {1.2f, 3.7f, 0.05f}, {1.1f, 3.5f, -0.05f}};
  ModalBeamModel m = twoBeams(5, {{0, 3, 1, 0.8}});
  std::vector<Vec3> moved = m.deform(leaf, 1.3);
  for (int i = 0; i < 3; ++i)
    for (int j = i + 1; j < 3; ++j) EXPECT_NEAR(length(moved[i] - moved[j]), length(leaf[i] - leaf[j]), 1e-6);
  EXPECT_GT(maxDistance(moved, leaf), 1e-3);
}

TEST(ModalBeam, BadBeamsAreErrors) {
  BeamSpec beam;
  beam.length = -1;
  EXPECT_THROW(ModalBeamModel({beam}, WindModel{}, {}), Error);
  beam.length = 1;
  beam.parent = 0;  // its own parent
  EXPECT_THROW(ModalBeamModel({beam}, WindModel{}, {}), Error);
  beam.parent = -1;
  EXPECT_THROW(ModalBeamModel({beam}, WindModel{}, {{0, 1, 3, -1}}), Error) << "binding to a missing beam";
  ModalBeamModel ok({beam}, WindModel{}, {{0, 10, 0, -1}});
  EXPECT_THROW(ok.deform(std::vector<Vec3>(4), 0), Error) << "binding beyond the mesh";
}

TEST(Bamboo, SwaysVisiblyButStaysPlausible) {
  BambooParams p;
  WindModel wind;
  wind.meanSpeed = 10;
  Bamboo plant = makeBamboo(p, wind);
  double lo = 1e9, hi = -1e9;
  for (double t = 0; t < 2; t += 1.0 / 24) {
    Vec3 tip = plant.culmDeformer.modalBeams->deflection(0, p.height, t);
    lo = std::min<double>(lo, length(tip));
    hi = std::max<double>(hi, length(tip));
  }
  RecordProperty("tip_range", std::to_string(lo) + " .. " + std::to_string(hi));
  EXPECT_GT(hi - lo, 0.02 * p.height) << "tip deflection " << lo << " .. " << hi << " m";
  EXPECT_LT(hi, 0.2 * p.height) << "small-deflection kinematics stay valid";
}
