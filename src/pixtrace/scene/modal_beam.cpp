#include "pixtrace/scene/modal_beam.h"

#include <array>
#include <cmath>
#include <complex>
#include <string>

#include "pixtrace/core/error.h"
#include "pixtrace/core/random.h"

namespace pixtrace {

namespace {

constexpr double kTwoPi = 6.283185307179586;

/// sigma_n of the clamped-free mode shape: (cosh bL + cos bL) / (sinh bL + sin bL), once per
/// process (deform() evaluates mode shapes for every ring of vertices of every frame).
double modeSigma(int n) {
  static const std::array<double, kBeamModes> sigma = [] {
    std::array<double, kBeamModes> values{};
    for (int m = 0; m < kBeamModes; ++m) {
      double b = kCantileverBetaL[m];
      values[m] = (std::cosh(b) + std::cos(b)) / (std::sinh(b) + std::sin(b));
    }
    return values;
  }();
  return sigma[n];
}

/// phi_n(s) and its slope together, from one evaluation of cosh, sinh, cos and sin.
struct ModeValue {
  double shape, slope;
};
ModeValue cantileverModeValue(int n, double s, double length) {
  double beta = kCantileverBetaL[n] / length, x = beta * s;
  double ch = std::cosh(x), sh = std::sinh(x), c = std::cos(x), sn = std::sin(x), sigma = modeSigma(n);
  return {ch - c - sigma * (sh - sn), beta * (sh + sn - sigma * (ch - c))};
}

/// A uniform double in [0, 1) from the stream (seed, band, which).
double uniform(uint64_t seed, uint64_t band, uint64_t which) {
  return static_cast<double>(hashCombine(seed, band, which) >> 11) * (1.0 / 9007199254740992.0);
}

/// Integral over [0, L] of f by Simpson's rule (f smooth: the mode shapes).
template <typename F>
double integrate(F f, double length, int intervals = 512) {
  double h = length / intervals, sum = f(0.0) + f(length);
  for (int i = 1; i < intervals; ++i) sum += f(i * h) * (i % 2 ? 4.0 : 2.0);
  return sum * h / 3.0;
}

/// Unit horizontal mean-wind direction and the horizontal direction across it.
std::array<Vec3, 2> windFrame(const WindModel& wind) {
  Vec3 along = normalize(Vec3{wind.direction.x, 0, wind.direction.z});
  return {along, normalize(cross(Vec3{0, 1, 0}, along))};
}

/// Two unit directions perpendicular to the (unit) axis and to each other.
std::array<Vec3, 2> bendingDirections(Vec3 axis) {
  Vec3 helper = std::abs(axis.y) < 0.9f ? Vec3{0, 1, 0} : Vec3{1, 0, 0};
  Vec3 a = normalize(cross(helper, axis));
  return {a, cross(axis, a)};
}

/// The smallest rotation that turns unit vector `from` into the direction of `to`.
Quat rotationBetween(Vec3 from, Vec3 to) {
  to = normalize(to);
  Vec3 axis = cross(from, to);
  float sine = length(axis);
  if (sine < 1e-9f) return {};
  return Quat::fromAxisAngle(axis, std::atan2(sine, dot(from, to)));
}

void check(bool ok, uint32_t beam, const std::string& what) {
  if (!ok) throw Error("modal beam " + std::to_string(beam) + ": " + what);
}

}  // namespace

double cantileverMode(int n, double s, double length) { return cantileverModeValue(n, s, length).shape; }

double cantileverModeSlope(int n, double s, double length) { return cantileverModeValue(n, s, length).slope; }

double cantileverFrequency(int n, double length, double flexuralRigidity, double massPerLength) {
  double b = kCantileverBetaL[n];
  return b * b * std::sqrt(flexuralRigidity / (massPerLength * std::pow(length, 4)));
}

double davenportSpectrum(double frequencyHz, double meanSpeed, double surfaceDrag) {
  double x = 1200.0 * frequencyHz / meanSpeed;
  return 4.0 * surfaceDrag * meanSpeed * meanSpeed * x * x / (frequencyHz * std::pow(1.0 + x * x, 4.0 / 3.0));
}

std::vector<WindComponent> synthesiseWind(const WindModel& wind) {
  std::vector<WindComponent> out(wind.components);
  double ratio = wind.maxFrequency / wind.minFrequency;
  for (int i = 0; i < wind.components; ++i) {
    double lo = wind.minFrequency * std::pow(ratio, double(i) / wind.components);
    double hi = wind.minFrequency * std::pow(ratio, double(i + 1) / wind.components);
    double f = lo + (hi - lo) * uniform(wind.seed, i, 0);
    double amplitude = std::sqrt(2.0 * davenportSpectrum(f, wind.meanSpeed, wind.surfaceDrag) * (hi - lo));
    WindComponent& c = out[i];
    c.omega = kTwoPi * f;
    c.amplitudeU = amplitude;
    c.phaseU = kTwoPi * uniform(wind.seed, i, 1);
    c.amplitudeV = wind.crossWindRatio * amplitude;
    c.phaseV = kTwoPi * uniform(wind.seed, i, 2);
  }
  return out;
}

std::array<double, 2> turbulence(const std::vector<WindComponent>& components, double t) {
  std::array<double, 2> uv{0, 0};
  for (const WindComponent& c : components) {
    uv[0] += c.amplitudeU * std::cos(c.omega * t + c.phaseU);
    uv[1] += c.amplitudeV * std::cos(c.omega * t + c.phaseV);
  }
  return uv;
}

ModalBeamModel::ModalBeamModel(std::vector<BeamSpec> beams, WindModel wind, std::vector<VertexBinding> bindings)
    : beams_(std::move(beams)), wind_(wind), bindings_(std::move(bindings)) {
  if (!(wind_.meanSpeed > 0) || wind_.components < 1 || !(wind_.minFrequency > 0) ||
      !(wind_.maxFrequency > wind_.minFrequency) || !(length(Vec3{wind_.direction.x, 0, wind_.direction.z}) > 0))
    throw Error("modal beams: the wind needs a positive speed, a horizontal direction and a frequency band");
  components_ = synthesiseWind(wind_);
  response_.resize(beams_.size());
  for (uint32_t b = 0; b < beams_.size(); ++b) prepareBeam(b);
  for (const VertexBinding& v : bindings_) {
    if (v.beam >= beams_.size()) throw Error("modal beams: a vertex binding refers to missing beam " + std::to_string(v.beam));
    if (v.rigidAt > beams_[v.beam].length) throw Error("modal beams: a rigid binding lies beyond its beam's tip");
  }
}

void ModalBeamModel::prepareBeam(uint32_t b) {
  BeamSpec& beam = beams_[b];
  check(beam.length > 0 && beam.flexuralRigidity > 0 && beam.massPerLength > 0, b, "needs positive length, EI and mass");
  check(beam.dampingRatio >= 0 && beam.dampingRatio < 1 && beam.dragWidth >= 0, b, "needs damping in [0, 1) and drag >= 0");
  check(length(beam.axis) > 0, b, "has a zero axis");
  check(beam.parent < static_cast<int>(b), b, "must come after its parent");
  if (beam.parent >= 0)
    check(beam.parentS >= 0 && beam.parentS <= beams_[beam.parent].length, b, "is attached beyond its parent's ends");
  if (std::abs(length(beam.axis) - 1.f) > 1e-6f) beam.axis = normalize(beam.axis);  // keep a unit axis bit-exact on reload
  BeamResponse& r = response_[b];
  r.bend = bendingDirections(beam.axis);
  std::array<Vec3, 2> wind = windFrame(wind_);
  for (int j = 0; j < 2; ++j) {
    r.alongWind[j] = dot(wind[0], r.bend[j]);
    r.crossWind[j] = dot(wind[1], r.bend[j]);
  }
  const double U = wind_.meanSpeed, load = 0.5 * wind_.airDensity * beam.dragWidth;  // drag per (m/s)^2 per m
  r.delay = dot(beam.root, wind[0]) / U;  // Taylor's frozen turbulence: gusts travel with the mean wind
  for (int n = 0; n < kBeamModes; ++n) {
    double L = beam.length;
    double participation = integrate([&](double s) { return cantileverMode(n, s, L); }, L);
    double modalMass = beam.massPerLength * integrate([&](double s) { double p = cantileverMode(n, s, L); return p * p; }, L);
    double w = r.omega[n] = cantileverFrequency(n, L, beam.flexuralRigidity, beam.massPerLength);
    double perLoad = participation / modalMass;  // modal force per unit uniform load, per modal mass
    r.staticQ[n] = perLoad * load * U * U / (w * w);
    for (const WindComponent& c : components_) {
      // Steady state of q'' + 2 zeta w q' + w^2 q = F cos(W t + phi): |H| F cos(W t + phi - arg H).
      std::complex<double> h = 1.0 / std::complex<double>(w * w - c.omega * c.omega, 2 * beam.dampingRatio * w * c.omega);
      // Linearised drag: 0.5 rho CdD |U + u| (U + u) ~ 0.5 rho CdD (U^2 + 2 U u) along, 0.5 rho CdD U v across.
      r.gainU[n].push_back(perLoad * load * 2 * U * c.amplitudeU * std::abs(h));
      r.phaseU[n].push_back(c.phaseU + std::arg(h));
      r.gainV[n].push_back(perLoad * load * U * c.amplitudeV * std::abs(h));
      r.phaseV[n].push_back(c.phaseV + std::arg(h));
    }
  }
}

std::vector<ModalBeamModel::BeamState> ModalBeamModel::stateAt(double t) const {
  const std::vector<WindComponent>& components = components_;
  std::vector<BeamState> states(beams_.size());
  for (uint32_t b = 0; b < beams_.size(); ++b) {
    const BeamResponse& r = response_[b];
    double local = t - r.delay;
    for (int n = 0; n < kBeamModes; ++n) {
      double along = r.staticQ[n], across = 0;
      for (size_t k = 0; k < components.size(); ++k) {
        along += r.gainU[n][k] * std::cos(components[k].omega * local + r.phaseU[n][k]);
        across += r.gainV[n][k] * std::cos(components[k].omega * local + r.phaseV[n][k]);
      }
      for (int j = 0; j < 2; ++j) states[b].q[j][n] = r.alongWind[j] * along + r.crossWind[j] * across;
    }
    if (beams_[b].parent >= 0) states[b].attachment = sectionTransform(states, beams_[b].parent, beams_[b].parentS);
  }
  return states;
}

Vec3 ModalBeamModel::deflection(const BeamState& state, uint32_t b, double s, Vec3* slope) const {
  const BeamResponse& r = response_[b];
  double L = beams_[b].length;
  std::array<double, 2> w{0, 0}, dw{0, 0};
  for (int n = 0; n < kBeamModes; ++n) {
    ModeValue phi = cantileverModeValue(n, s, L);
    for (int j = 0; j < 2; ++j) {
      w[j] += state.q[j][n] * phi.shape;
      dw[j] += state.q[j][n] * phi.slope;
    }
  }
  if (slope) *slope = r.bend[0] * float(dw[0]) + r.bend[1] * float(dw[1]);
  return r.bend[0] * float(w[0]) + r.bend[1] * float(w[1]);
}

Mat4 ModalBeamModel::sectionTransform(const std::vector<BeamState>& states, uint32_t b, double s) const {
  const BeamSpec& beam = beams_[b];
  Vec3 slope;
  Vec3 w = deflection(states[b], b, s, &slope);
  Vec3 centre = beam.root + beam.axis * float(s);
  // Small-deflection kinematics: the section moves by w and turns with the centre line's tangent.
  Mat4 local = Mat4::translate(centre + w) * Mat4::rotate(rotationBetween(beam.axis, beam.axis + slope)) *
               Mat4::translate(-centre);
  return states[b].attachment * local;
}

Vec3 ModalBeamModel::deflection(uint32_t b, double s, double t) const {
  return deflection(stateAt(t).at(b), b, s, nullptr);
}

Mat4 ModalBeamModel::sectionTransform(uint32_t b, double s, double t) const {
  return sectionTransform(stateAt(t), b, s);
}

std::vector<Vec3> ModalBeamModel::deform(const std::vector<Vec3>& rest, double t) const {
  std::vector<BeamState> states = stateAt(t);
  std::vector<Vec3> out = rest;
  for (const VertexBinding& v : bindings_) {
    if (size_t(v.first) + v.count > rest.size())
      throw Error("modal beams: a vertex binding exceeds the mesh's " + std::to_string(rest.size()) + " vertices");
    const BeamSpec& beam = beams_[v.beam];
    if (v.rigidAt >= 0) {
      Mat4 m = sectionTransform(states, v.beam, v.rigidAt);
      for (uint32_t i = v.first; i < v.first + v.count; ++i) out[i] = m.point(rest[i]);
      continue;
    }
    double lastS = -1;
    Mat4 m;
    for (uint32_t i = v.first; i < v.first + v.count; ++i) {
      double s = std::clamp<double>(dot(rest[i] - beam.root, beam.axis), 0.0, beam.length);
      if (s != lastS) m = sectionTransform(states, v.beam, s);  // a ring of vertices shares one section
      lastS = s;
      out[i] = m.point(rest[i]);
    }
  }
  return out;
}

}  // namespace pixtrace
