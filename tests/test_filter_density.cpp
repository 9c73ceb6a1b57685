// The density correction dchi/dx of Eq. 2: a zooming camera changes how many pixels a
// surface patch covers from frame to frame. With the correction every gathered frame
// contributes one unit of kernel weight per fully covered pixel, so the coverage AOV's
// total weight (R = total weight / frames) is 1 inside a surface, whatever the zoom.
#include <cmath>
#include <fstream>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "pixtrace/filter/filter.h"
#include "pixtrace/gbuffer/gbuffer_io.h"
#include "support/test_support.h"

using namespace pixtrace;

namespace {

// A textured plane facing the camera, which zooms from 50 to 25 degrees over 24 frames.
const char* kZoomScene = R"({
  "name": "zoom", "fps": 24, "frameCount": 24, "width": 48, "height": 48, "maxDepth": 1,
  "meshes": [{"name": "wall", "generator": "plane", "size": [8, 8]}],
  "materials": [{"name": "checks", "diffuse": {"kind": "checker", "colorA": [0.9, 0.9, 0.9],
                 "colorB": [0.1, 0.1, 0.1], "frequency": 12}, "emission": [0.2, 0.2, 0.2]}],
  "objects": [{"name": "wall", "mesh": "wall", "material": "checks", "axisAngle": [1, 0, 0, 90]}],
  "camera": {"eye": [0, 0, 5], "target": [0, 0, 0],
             "fovY": [{"time": 0, "value": 50}, {"time": 1, "value": 25}]},
  "lights": [{"name": "sun", "kind": "directional", "direction": [0, 0, -1], "intensity": 0.8}]
})";

double meanInteriorWeight(const std::string& dir, int t0) {
  PixelTracingFilter filter(dir);
  FilterSettings settings;
  settings.window = 24;
  filter.setSettings(settings);
  filter.commit();
  FilteredFrame out = filter.execute(t0);
  double sum = 0;
  int n = 0;
  for (int y = 4; y < out.coverage.height - 4; ++y)
    for (int x = 4; x < out.coverage.width - 4; ++x, ++n) sum += out.coverage.rgb(x, y).x;
  return sum / n;
}

}  // namespace

TEST(FilterDensity, ZoomingCameraKeepsOneUnitOfWeightPerFrame) {
  std::string dir = test::scratchDir("zoom");
  std::string scene = dir + "/zoom.json";
  std::ofstream(scene) << kZoomScene;
  std::string seq = dir + "/seq";
  auto r = test::runCli(fmt::format("render {} --quiet --out {}", scene, seq));
  ASSERT_EQ(r.exitCode, 0) << r.output;
  // The last frame's window holds only earlier, wider views (frames 11-23): there the wall
  // looked up to 2x smaller, so each of their samples covers up to 4 pixels of t0. Without
  // the correction the mean weight comes out at 0.67 (measured); with it, what remains is
  // the sampling noise of a 13-frame estimate, well under 5% over 1600 pixels.
  double weight = meanInteriorWeight(seq, 23);
  EXPECT_NEAR(weight, 1.0, 0.05) << "mean total weight per frame inside the wall";
}
