// A procedural bamboo plant for the paper's Figures 11 and 14: a tapered culm (trunk) with
// nodes, alternate branches and rigid lanceolate leaves, with the modal-beam model
// (modal_beam.h) that sways it in the wind. Trunk and branches deform as beams; each leaf
// moves rigidly with its branch's cross-section at its attachment.
#pragma once

#include <memory>

#include "pixtrace/scene/modal_beam.h"
#include "pixtrace/scene/scene.h"

namespace pixtrace {

/// Shape and material parameters of one bamboo plant (SI units: metres, kilograms).
struct BambooParams {
  Vec3 base{0, 0, 0};          ///< Where the culm meets the ground (object space = world here).
  float height = 4;            ///< Culm length.
  float culmRadius = 0.03f;    ///< Outer radius at the base; the culm tapers to half of it.
  float wallFraction = 0.25f;  ///< Wall thickness / outer radius (the culm is a hollow tube).
  float nodeSpacing = 0.3f;    ///< Distance between the culm's nodes (the rings).
  int branches = 10;           ///< Alternate branches over the upper part of the culm.
  float branchLength = 0.9f;
  int leavesPerBranch = 16;
  float leafLength = 0.24f, leafWidth = 0.035f;
  int culmSides = 14, culmRings = 48;
  int branchSides = 6, branchRings = 8;
  int leafStations = 5;        ///< Cross-sections along a leaf (2 * stations - 1 triangles each).
  double youngsModulus = 1.5e10;  ///< Pa (bamboo fibre, along the grain).
  double density = 700;        ///< kg/m^3 of the culm wall.
  double leafMassPerLength = 0.25;  ///< kg/m of foliage carried by each branch (added to its mass).
  double dampingRatio = 0.04;
  uint64_t seed = 1;           ///< Geometry variation: lean, branch azimuths and angles, leaf angles.
};

/// A bamboo's two meshes and their deformers (same beams and wind, different vertex bindings).
struct Bamboo {
  Mesh culm;                   ///< Trunk and branches, bending with their beams.
  Mesh leaves;                 ///< Leaves, each rigid on its branch.
  Deformer culmDeformer, leafDeformer;
  uint32_t beamCount = 0;
};

/// Grows a bamboo plant and its beam model under `wind`; deterministic for params.seed and wind.seed.
Bamboo makeBamboo(const BambooParams& params, const WindModel& wind);

}  // namespace pixtrace
