// Jitter sequences across frames (issue 11, item 3): how well every run of T consecutive
// frames is spread under the common shift that tracked jitter applies, and that the
// renderer applies that shift to every surface-tracked sequence.
#include <algorithm>
#include <cmath>
#include <set>
#include <vector>

#include <gtest/gtest.h>

#include "pixtrace/core/random.h"
#include "pixtrace/render/jitter.h"
#include "pixtrace/render/renderer.h"
#include "pixtrace/scene/scene_io.h"

namespace pixtrace {
namespace {

/// The offsets of frames start .. start + length - 1 under one common shift (as tracked
/// jitter gives the samples a translating surface leaves in one pixel of t0).
std::vector<Vec2> run(JitterMode mode, int start, int length, Vec2 shift) {
  std::vector<Vec2> points;
  for (int f = start; f < start + length; ++f) points.push_back(jitterOffset(mode, 5, f, 0, 0, shift));
  return points;
}

/// Whether the points put exactly one point into each cell of a cols x rows grid.
bool oneInEachCell(const std::vector<Vec2>& points, int cols, int rows) {
  std::set<int> cells;
  for (Vec2 p : points) cells.insert(static_cast<int>(p.x * cols) + cols * static_cast<int>(p.y * rows));
  return static_cast<int>(points.size()) == cols * rows && static_cast<int>(cells.size()) == cols * rows;
}

/// Area of the half-plane n.p > c inside the unit square (the polygon clipped by the edge).
double halfPlaneArea(double nx, double ny, double c) {
  const double square[4][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  std::vector<std::pair<double, double>> poly;
  for (int i = 0; i < 4; ++i) {
    const double* a = square[i];
    const double* b = square[(i + 1) % 4];
    double da = nx * a[0] + ny * a[1] - c, db = nx * b[0] + ny * b[1] - c;
    if (da >= 0) poly.push_back({a[0], a[1]});
    if ((da >= 0) != (db >= 0)) {
      double t = da / (da - db);
      poly.push_back({a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])});
    }
  }
  double twice = 0;
  for (size_t i = 0; i < poly.size(); ++i) {
    auto [x0, y0] = poly[i];
    auto [x1, y1] = poly[(i + 1) % poly.size()];
    twice += x0 * y1 - x1 * y0;
  }
  return std::abs(twice) / 2;
}

/// RMS error of the box-filtered coverage of random straight edges through a pixel, over
/// runs of `length` frames at starts 0 .. starts - 1, each under random common shifts: the
/// error a pixel that a moving edge crosses keeps after gathering one run.
double edgeError(JitterMode mode, int length, int starts = 96, int edgesPerRun = 96) {
  Rng rng(77);
  double sum = 0;
  long n = 0;
  for (int start = 0; start < starts; ++start)
    for (int e = 0; e < edgesPerRun; ++e) {
      double angle = rng.uniform() * 6.283185307179586, nx = std::cos(angle), ny = std::sin(angle);
      double c = nx * rng.uniform() + ny * rng.uniform();
      Vec2 shift{rng.uniform(), rng.uniform()};
      int inside = 0;
      for (Vec2 p : run(mode, start, length, shift)) inside += nx * p.x + ny * p.y > c;
      double err = static_cast<double>(inside) / length - halfPlaneArea(nx, ny, c);
      sum += err * err;
      ++n;
    }
  return std::sqrt(sum / n);
}

/// The most points any cell of a cols x rows grid holds.
int mostInACell(const std::vector<Vec2>& points, int cols, int rows) {
  std::vector<int> count(cols * rows, 0);
  for (Vec2 p : points) count[static_cast<int>(p.x * cols) + cols * static_cast<int>(p.y * rows)]++;
  return *std::max_element(count.begin(), count.end());
}

TEST(JitterSequences, EveryRunOfSixteenLattice16FramesFillsEachRowAndColumnOnceUnderAnyShift) {
  // Any 16 consecutive frames are the whole lattice, whose projections are the 16 columns
  // and the 16 rows; a shift keeps that. Its 4x4 strata hold one point each unshifted, and
  // at most 2 under a shift (no 16-point lattice keeps them exact under every shift).
  Rng rng(3);
  for (int start = -20; start < 80; ++start) {
    Vec2 shift{rng.uniform() * 9 - 4, rng.uniform() * 9 - 4};
    std::vector<Vec2> points = run(JitterMode::Lattice16, start, 16, shift);
    EXPECT_TRUE(oneInEachCell(points, 16, 1)) << "16 columns, start " << start;
    EXPECT_TRUE(oneInEachCell(points, 1, 16)) << "16 rows, start " << start;
    EXPECT_LE(mostInACell(points, 4, 4), 2) << "4x4 strata, start " << start;
    std::vector<Vec2> unshifted;
    for (int f = start; f < start + 16; ++f) unshifted.push_back(lattice16Point(f));
    EXPECT_TRUE(oneInEachCell(unshifted, 4, 4)) << "4x4 strata unshifted, start " << start;
  }
  // Halton's runs are not: base 3 cannot fill 16 rows, and shifted runs double up columns.
  int haltonMisses = 0;
  for (int start = 0; start < 80; ++start) {
    std::vector<Vec2> points = run(JitterMode::Tracked, start, 16, {0.3f, 0.6f});
    haltonMisses += !oneInEachCell(points, 1, 16) || !oneInEachCell(points, 16, 1);
  }
  EXPECT_EQ(haltonMisses, 80);
}

TEST(JitterSequences, LatticeRunsIntegrateMovingEdgesBetterThanHaltonRuns) {
  // Offline, and measured at 128x128 on checker in docs/RESULTS.md. lattice16 is exact at
  // T = 16 and no better at 32 (two copies); lattice64 gains a little at every T.
  double halton16 = edgeError(JitterMode::Tracked, 16), lattice16 = edgeError(JitterMode::Lattice16, 16);
  RecordProperty("halton_16", std::to_string(halton16));
  RecordProperty("lattice16_16", std::to_string(lattice16));
  EXPECT_LT(lattice16, 0.85 * halton16) << "lattice16 " << lattice16 << ", halton " << halton16;
  for (int length : {16, 24, 32}) {
    double halton = edgeError(JitterMode::Tracked, length), lattice64 = edgeError(JitterMode::Lattice64, length);
    RecordProperty("lattice64_" + std::to_string(length), std::to_string(lattice64));
    EXPECT_LT(lattice64, 0.97 * halton) << "T=" << length << ": lattice64 " << lattice64 << ", halton " << halton;
  }
  EXPECT_GT(edgeError(JitterMode::Lattice16, 32), edgeError(JitterMode::Tracked, 32)) << "periodic: no gain past 16";
}

TEST(JitterSequences, R2AndSobolRunsAreNoBetterSpreadThanHaltonRuns) {
  // The candidates of issue 11 that did not win: their sliding runs of 16 integrate edges
  // worse than Halton's (offline: +7% and +9% RMS error).
  double halton = edgeError(JitterMode::Tracked, 16);
  EXPECT_GT(edgeError(JitterMode::R2, 16), halton);
  EXPECT_GT(edgeError(JitterMode::Sobol, 16), halton);
  // The whole table of docs/RESULTS.md, for the record.
  for (const auto& named : jitterModeNames())
    for (int length : {8, 16, 24, 32})
      if (tracksSurfaces(named.value))
        RecordProperty(std::string(named.name) + "_" + std::to_string(length), std::to_string(edgeError(named.value, length)));
}

TEST(JitterSequences, SobolIsAScrambledNetAtAlignedRuns) {
  // Owen scrambling keeps Sobol's (0, 4, 2)-net: every elementary interval of area 1/16.
  for (int start = 0; start < 64; start += 16) {
    std::vector<Vec2> points;
    for (int f = start; f < start + 16; ++f) points.push_back(sobolPoint(f, 9));
    for (int cols : {1, 2, 4, 8, 16}) EXPECT_TRUE(oneInEachCell(points, cols, 16 / cols)) << cols << " columns";
  }
  EXPECT_NE(sobolPoint(3, 9).x, sobolPoint(3, 10).x) << "the seed picks the scramble";
}

TEST(JitterSequences, R2StepsByThePlasticNumber) {
  Vec2 a = r2Point(0), b = r2Point(1);
  EXPECT_FLOAT_EQ(a.x, 0.5f);
  EXPECT_NEAR(b.x, 0.5 + 1 / 1.32471795724474602596 - 1, 1e-6);
  EXPECT_NEAR(b.y, 0.5 + 1 / (1.32471795724474602596 * 1.32471795724474602596) - 1, 1e-6);
}

TEST(JitterSequences, RendererShiftsEverySurfaceTrackedSequenceWithTheSurface) {
  // One rotation per sequence: unshifted, every pixel of a frame would get the same offset.
  // An epoch's anchor frame is the tracker's reference (no shift); other frames of moving
  // checker are not.
  Scene scene = builtinScene("checker");
  Renderer renderer(scene);
  constexpr int kSize = 24;
  const int anchor = trackingAnchorFrame(0, kTrackingEpochFrames);
  for (JitterMode mode : {JitterMode::R2, JitterMode::Sobol, JitterMode::Lattice16, JitterMode::Lattice64}) {
    auto shiftedPixels = [&](int frame) {  // pixels whose offset is not the unshifted point
      GBufferFrame f = renderer.renderGBuffer(renderer.frameState(frame, kSize, kSize), mode, 4);
      Vec2 unshifted = jitterOffset(mode, 4, frame, 0, 0);
      int shifted = 0;
      for (size_t i = 0; i < f.sampleX.size(); ++i) {
        float dx = std::abs(f.sampleX[i] - unshifted.x), dy = std::abs(f.sampleY[i] - unshifted.y);
        shifted += std::min(dx, 1 - dx) + std::min(dy, 1 - dy) > 1e-3f;
      }
      return shifted;
    };
    EXPECT_EQ(shiftedPixels(anchor), 0) << "the anchor frame is the tracker's reference";
    EXPECT_GT(shiftedPixels(anchor - 12), kSize * kSize / 10) << "checker moves in 12 frames";
  }
}

}  // namespace
}  // namespace pixtrace
