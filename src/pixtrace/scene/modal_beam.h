// Wind-driven deformable beams by modal analysis, for swaying plants (the bamboo of the
// paper's Figures 11 and 14, whose motion "was calculated by a modal analysis and a stochastic
// wind model"). Each trunk or branch is an Euler-Bernoulli cantilever with its first three
// modes; the wind is a Davenport turbulence spectrum synthesised as a seeded sum of sinusoids,
// and every modal coordinate is the closed-form steady-state response to it. A deformed vertex
// is therefore an exact, deterministic function of t, which is what the filter needs to
// re-evaluate the deformation sigma(s, t0) at any t0 (Section 3.3.1, Eq. 8).
// docs/SCENES.md ("Modal beams") gives the equations and the parameters.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "pixtrace/core/math.h"

namespace pixtrace {

/// Number of cantilever modes kept per beam and per bending direction.
inline constexpr int kBeamModes = 3;

/// beta_n L of a clamped-free beam: the first roots of 1 + cos(x) cosh(x) = 0.
inline constexpr std::array<double, kBeamModes> kCantileverBetaL{1.8751040687119611, 4.6940911329741745,
                                                                  7.8547574382376126};

/// Mode shape phi_n(s) of a cantilever of the given length (n = 0, 1, 2), normalised so that
/// |phi_n(length)| = 2 (the textbook normalisation, for which the integral of phi_n^2 is the length).
double cantileverMode(int n, double s, double length);

/// The slope d phi_n / ds of the same mode shape.
double cantileverModeSlope(int n, double s, double length);

/// Natural frequency omega_n = (beta_n L)^2 sqrt(EI / (rho A L^4)) in radians per second.
double cantileverFrequency(int n, double length, double flexuralRigidity, double massPerLength);

/// A stochastic wind: a mean speed and Davenport turbulence along and across it, seeded.
struct WindModel {
  Vec3 direction{1, 0, 0};      ///< Mean wind direction (made horizontal and unit when used).
  double meanSpeed = 8;          ///< Mean speed U in m/s (Davenport's reference speed U10).
  double surfaceDrag = 0.005;    ///< Davenport's surface drag coefficient kappa (sigma_u^2 ~ 6 kappa U^2).
  double crossWindRatio = 0.7;   ///< sigma_v / sigma_u: cross-wind turbulence relative to along-wind.
  double airDensity = 1.225;     ///< kg/m^3.
  int components = 48;           ///< Sinusoids per turbulence component.
  double minFrequency = 0.02;    ///< Hz: lowest synthesised frequency (slower gusts act as a mean).
  double maxFrequency = 6;       ///< Hz: highest synthesised frequency.
  uint64_t seed = 1;             ///< Chooses the frequencies within their bands and the phases.
};

/// One sinusoid of the synthesised turbulence: u += amplitudeU cos(omega t + phaseU), v likewise.
struct WindComponent {
  double omega = 0;              ///< Radians per second.
  double amplitudeU = 0, phaseU = 0;
  double amplitudeV = 0, phaseV = 0;
};

/// Davenport's along-wind spectrum S_u(f) in (m/s)^2 per Hz: 4 kappa U^2 x^2 / (f (1 + x^2)^(4/3)), x = 1200 f / U.
double davenportSpectrum(double frequencyHz, double meanSpeed, double surfaceDrag);

/// The turbulence's sinusoids: log-spaced bands, a seeded frequency within each band and seeded
/// phases, amplitudes sqrt(2 S(f) df) so that the variance matches the spectrum over the band.
std::vector<WindComponent> synthesiseWind(const WindModel& wind);

/// Turbulent velocity (u along the mean wind, v across it, horizontal) at time t, in m/s.
std::array<double, 2> turbulence(const std::vector<WindComponent>& components, double t);

/// One straight cantilever of a plant at rest, clamped at its root to the ground or to its parent.
struct BeamSpec {
  Vec3 root{0, 0, 0};            ///< Rest position of the clamped end (object space).
  Vec3 axis{0, 1, 0};            ///< Unit direction from root to tip at rest.
  double length = 1;             ///< m.
  double flexuralRigidity = 1;   ///< EI in N m^2.
  double massPerLength = 1;      ///< rho A in kg/m (including what the beam carries, e.g. leaves).
  double dampingRatio = 0.05;    ///< Modal damping ratio zeta, the same for every mode.
  double dragWidth = 0.05;       ///< C_d times the exposed width per unit length, m (leaves included).
  int parent = -1;               ///< Index of the beam this one is clamped to; -1: the ground.
  double parentS = 0;            ///< Arc length along the parent's axis of the attachment.
};

/// A contiguous range of mesh vertices driven by one beam.
struct VertexBinding {
  uint32_t first = 0, count = 0;  ///< Vertex range in the object's mesh.
  uint32_t beam = 0;
  double rigidAt = -1;            ///< < 0: each vertex bends with the beam at its own arc length;
                                  ///< >= 0: the range moves rigidly with the beam's frame at this arc length (leaves).
};

/// A plant of beams under one wind: the data of a `Deformer::Kind::ModalBeam`.
class ModalBeamModel {
 public:
  /// Validates the beams (parents before children, positive lengths and stiffnesses) and
  /// precomputes the modal response to the wind; throws Error when something is wrong.
  ModalBeamModel(std::vector<BeamSpec> beams, WindModel wind, std::vector<VertexBinding> bindings);

  /// The beams, parents first, as validated (unit axes).
  const std::vector<BeamSpec>& beams() const { return beams_; }
  /// The wind that drives every beam.
  const WindModel& wind() const { return wind_; }
  /// Which beam moves which vertices of the object's mesh.
  const std::vector<VertexBinding>& bindings() const { return bindings_; }

  /// omega_n of beam b in radians per second.
  double frequency(uint32_t b, int n) const { return response_.at(b).omega[n]; }

  /// Deflection w(s, t) of beam b in the beam's own (parent-attached) frame, object units.
  Vec3 deflection(uint32_t b, double s, double t) const;

  /// The rigid map from rest to deformed positions of beam b's cross-section at arc length s
  /// at time t (the parent's motion at the attachment included).
  Mat4 sectionTransform(uint32_t b, double s, double t) const;

  /// Deformed object-space positions of `rest` (the object's mesh) at time t. Vertices that no
  /// binding covers keep their rest position. Throws Error if a binding exceeds the mesh.
  std::vector<Vec3> deform(const std::vector<Vec3>& rest, double t) const;

 private:
  /// The precomputed steady-state response of one beam's modes to the wind.
  struct BeamResponse {
    std::array<Vec3, 2> bend;                       ///< Unit bending directions, perpendicular to the axis.
    std::array<double, 2> alongWind{}, crossWind{};  ///< Components of the wind directions on `bend`.
    std::array<double, kBeamModes> omega{};
    std::array<double, kBeamModes> staticQ{};       ///< Modal deflection under the mean wind.
    std::array<std::vector<double>, kBeamModes> gainU, phaseU, gainV, phaseV;  ///< Per wind component.
    double delay = 0;                               ///< Frozen-turbulence travel time to the root, s.
  };
  /// State of one beam at one instant: modal coordinates and the parent attachment map.
  struct BeamState {
    std::array<std::array<double, kBeamModes>, 2> q{};
    Mat4 attachment;
  };

  void prepareBeam(uint32_t b);
  std::vector<BeamState> stateAt(double t) const;
  Vec3 deflection(const BeamState& state, uint32_t b, double s, Vec3* slope) const;
  Mat4 sectionTransform(const std::vector<BeamState>& states, uint32_t b, double s) const;

  std::vector<BeamSpec> beams_;
  WindModel wind_;
  std::vector<VertexBinding> bindings_;
  std::vector<WindComponent> components_;
  std::vector<BeamResponse> response_;
};

}  // namespace pixtrace
