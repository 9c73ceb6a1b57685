// Metrics against values computed by hand on tiny images: PSNR, SSIM, the flicker measures and
// the window guidance. Images are built from display (sRGB-encoded) values, because that is
// the space the metrics work in, so the hand computations are in that space too.
#include <cmath>
#include <functional>

#include <gtest/gtest.h>

#include "pixtrace/core/error.h"
#include "pixtrace/eval/metrics.h"
#include "pixtrace/eval/window_guidance.h"

namespace pixtrace {
namespace {

// A grey image whose sRGB encoding at (x, y) is display(x, y).
Image displayImage(int w, int h, const std::function<float(int, int)>& display) {
  Image image(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) image.set(x, y, Vec3(srgbToLinear(display(x, y))));
  return image;
}

Image constantImage(int w, int h, float display) {
  return displayImage(w, h, [=](int, int) { return display; });
}

// sRGB encode(decode(v)) is exact to about 1e-7, so values derived from it agree to ~1e-5 dB.
constexpr double kRoundTrip = 1e-4;

TEST(Psnr, ConstantOffsetOfOneTenthIsTwentyDecibels) {
  // MSE = 0.1^2 = 0.01 in every channel, so PSNR = -10 log10(0.01) = 20 dB.
  EXPECT_NEAR(psnrSrgb(constantImage(4, 3, 0.5f), constantImage(4, 3, 0.6f)), 20.0, kRoundTrip);
}

TEST(Psnr, OneDifferentPixelOfSixteen) {
  // One pixel of 16 differs by 0.5 in all channels: MSE = 0.25 / 16, PSNR = 10 log10(64) = 18.0618 dB.
  Image ref = constantImage(4, 4, 0.25f);
  Image out = displayImage(4, 4, [](int x, int y) { return x == 2 && y == 1 ? 0.75f : 0.25f; });
  EXPECT_NEAR(psnrSrgb(out, ref), 10.0 * std::log10(64.0), kRoundTrip);
  EXPECT_NEAR(meanSquaredErrorSrgb(out, ref), 0.25 / 16, 1e-7);
}

TEST(Psnr, MaskExcludesTheDifferentPixel) {
  Image ref = constantImage(4, 4, 0.25f);
  Image out = displayImage(4, 4, [](int x, int y) { return x == 2 && y == 1 ? 0.75f : 0.25f; });
  PixelMask mask = maskFromImage(displayImage(4, 4, [](int x, int) { return x < 2 ? 1.f : 0.f; }));
  EXPECT_EQ(mask.countSelected(16), 8u);
  EXPECT_TRUE(std::isinf(psnrSrgb(out, ref, mask)));
  // The inverse mask keeps the pixel: MSE = 0.25 / 8, PSNR = 10 log10(32).
  PixelMask inverse = maskFromImage(displayImage(4, 4, [](int x, int) { return x >= 2 ? 1.f : 0.f; }));
  EXPECT_NEAR(psnrSrgb(out, ref, inverse), 10.0 * std::log10(32.0), kRoundTrip);
}

TEST(Psnr, ValuesAboveOneAreClampedBeforeComparison) {
  Image over(2, 2), one(2, 2);
  for (int y = 0; y < 2; ++y)
    for (int x = 0; x < 2; ++x) {
      over.set(x, y, Vec3(4.f));
      one.set(x, y, Vec3(1.f));
    }
  EXPECT_TRUE(std::isinf(psnrSrgb(over, one)));
}

TEST(Psnr, ErrorIsMeasuredInSrgbNotLinear) {
  // Linear 0.2 vs 0.1: in sRGB 0.4845 vs 0.3492, a difference of 0.1353 (PSNR 17.37 dB);
  // in linear light the difference would be 0.1 (20 dB).
  Image a(1, 1), b(1, 1);
  a.set(0, 0, Vec3(0.2f));
  b.set(0, 0, Vec3(0.1f));
  double d = linearToSrgb(0.2f) - linearToSrgb(0.1f);
  EXPECT_NEAR(d, 0.1353, 1e-3);
  EXPECT_NEAR(psnrSrgb(a, b), -20.0 * std::log10(d), kRoundTrip);
}

TEST(Requirements, NaNIsReportedWithItsPixel) {
  Image image = constantImage(3, 3, 0.5f);
  image.rgba[4 * (2 * 3 + 1) + 1] = NAN;
  try {
    requireFinite(image, "bad.exr");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "bad.exr: NaN at pixel (1, 2)");
  }
}

TEST(Ssim, IdenticalImagesScoreOne) {
  Image noisy = displayImage(16, 12, [](int x, int y) { return static_cast<float>((x * 7 + y * 13) % 11) / 10.f; });
  // Float planes: the index is 1 to within rounding of a few ulps.
  EXPECT_NEAR(ssimSrgbLuma(noisy, noisy), 1.0, 1e-6);
}

TEST(Ssim, ConstantImagesKeepOnlyTheLuminanceTerm) {
  // sigma = 0 for both, so SSIM = (2ab + C1) / (a^2 + b^2 + C1) with C1 = 1e-4:
  // a = 0.5, b = 0.25: (0.25 + 1e-4) / (0.3125 + 1e-4) = 0.80006.
  const double a = 0.5, b = 0.25, c1 = 1e-4;
  double expected = (2 * a * b + c1) / (a * a + b * b + c1);
  EXPECT_NEAR(expected, 0.80006, 1e-5);
  EXPECT_NEAR(ssimSrgbLuma(constantImage(9, 7, 0.5f), constantImage(9, 7, 0.25f)), expected, 1e-5);
}

TEST(Ssim, AntisymmetricEdgeGivesTheHandComputedContrastTerm) {
  // 11x11 images a = 0.5 + d s(x), b = 0.5 + e s(x), s = sign(x - 5). The window centred on
  // (5,5) is the full 11x11 Gaussian; it is symmetric, so both means are 0.5, and with w0 the
  // normalised 1-D weight of the centre column, var_a = d^2 (1 - w0), var_b = e^2 (1 - w0),
  // cov = d e (1 - w0). SSIM = (2 d e v + C2) / ((d^2 + e^2) v + C2), v = 1 - w0.
  const double d = 0.2, e = 0.1, c2 = 9e-4;
  double sum = 0;
  for (int k = -5; k <= 5; ++k) sum += std::exp(-k * k / (2 * 1.5 * 1.5));
  double v = 1 - 1 / sum;  // w0 = 0.26600, v = 0.73400
  EXPECT_NEAR(v, 0.734, 1e-3);
  double expected = (2 * d * e * v + c2) / ((d * d + e * e) * v + c2);  // = 0.8048
  auto sign = [](int x) { return static_cast<float>((x > 5) - (x < 5)); };
  Image a = displayImage(11, 11, [&](int x, int) { return 0.5f + static_cast<float>(d) * sign(x); });
  Image b = displayImage(11, 11, [&](int x, int) { return 0.5f + static_cast<float>(e) * sign(x); });
  PixelMask centre{11, 11, std::vector<unsigned char>(121, 0)};
  centre.selected[5 * 11 + 5] = 1;
  EXPECT_NEAR(expected, 0.8048, 1e-4);
  EXPECT_NEAR(ssimSrgbLuma(a, b, centre), expected, 1e-5);
}

TEST(Ssim, MoreDistortionScoresLower) {
  Image ref = displayImage(24, 24, [](int x, int y) { return ((x / 3 + y / 3) % 2) ? 0.8f : 0.2f; });
  Image mild = displayImage(24, 24, [](int x, int y) { return ((x / 3 + y / 3) % 2) ? 0.7f : 0.3f; });
  Image strong = displayImage(24, 24, [](int x, int y) { return ((x / 3 + y / 3) % 2) ? 0.55f : 0.45f; });
  double sMild = ssimSrgbLuma(mild, ref), sStrong = ssimSrgbLuma(strong, ref);
  EXPECT_LT(sMild, 1.0 - 1e-3);
  EXPECT_LT(sStrong, sMild - 0.05);
}

// ---------------------------------------------------------------------------------------------
// Flicker: synthetic error sequences e_t fed straight into the accumulator.

FlickerMeasures flickerOf(int frames, double fps, const std::function<float(int t, int pixel)>& error,
                          PixelMask mask = {}, FlickerBand band = {}, int pixels = 4) {
  FlickerAccumulator accumulator(pixels, 1, frames, fps, std::move(mask), band);
  for (int t = 0; t < frames; ++t) {
    std::vector<float> e(pixels);
    for (int p = 0; p < pixels; ++p) e[p] = error(t, p);
    accumulator.add(e);
  }
  return accumulator.finish();
}

// Float accumulation of at most 48 terms of size <= 0.2: energies are exact to ~1e-8.
constexpr double kEnergyTolerance = 1e-7;

TEST(Flicker, FiveHertzSinusoidLiesInTheBandWithPowerHalfTheSquaredAmplitude) {
  // e_t = A sin(2 pi 5 t / 24) at 24 fps over 24 frames: all its power, A^2 / 2, is in bin 5 (5 Hz).
  const double a = 0.1;
  FlickerMeasures m = flickerOf(24, 24, [&](int t, int) { return static_cast<float>(a * std::sin(2 * M_PI * 5 * t / 24)); });
  ASSERT_TRUE(m.bandEnergy);
  EXPECT_NEAR(*m.bandEnergy, a * a / 2, kEnergyTolerance);
  // Bins of 1 Hz from 3 to 8 Hz inclusive.
  EXPECT_EQ(m.bandFrequencies, (std::vector<double>{3, 4, 5, 6, 7, 8}));
}

TEST(Flicker, TenHertzSinusoidLiesOutsideTheBand) {
  const double a = 0.1;
  FlickerMeasures m = flickerOf(24, 24, [&](int t, int) { return static_cast<float>(a * std::sin(2 * M_PI * 10 * t / 24)); });
  EXPECT_NEAR(*m.bandEnergy, 0.0, kEnergyTolerance);
  EXPECT_GT(*m.meanAbsoluteChange, 0.1);  // it does change from frame to frame, just too fast to count
}

TEST(Flicker, OneHertzDriftLiesBelowTheBand) {
  const double a = 0.1;
  FlickerMeasures m = flickerOf(48, 24, [&](int t, int) { return static_cast<float>(a * std::sin(2 * M_PI * 1 * t / 24)); });
  EXPECT_NEAR(*m.bandEnergy, 0.0, kEnergyTolerance);
}

TEST(Flicker, AlternatingSignAtTwelveFpsIsSixHertzNyquist) {
  // +-A alternating at 12 fps is a 6 Hz square = cosine at Nyquist: the one-sided bin is not
  // doubled, and its power is A^2. |e_t - e_(t-1)| = 2A every frame.
  const double a = 0.05;
  FlickerMeasures m = flickerOf(12, 12, [&](int t, int) { return static_cast<float>(t % 2 ? -a : a); });
  EXPECT_NEAR(*m.bandEnergy, a * a, kEnergyTolerance);
  EXPECT_NEAR(*m.meanAbsoluteChange, 2 * a, 1e-7);
  ASSERT_EQ(m.perFrameChange.size(), 12u);
  EXPECT_FALSE(m.perFrameChange[0]);
  EXPECT_NEAR(*m.perFrameChange[5], 2 * a, 1e-7);
}

TEST(Flicker, AlternatingSignAtThirtyFpsIsFifteenHertzAndOutside) {
  const double a = 0.05;
  FlickerMeasures m = flickerOf(30, 30, [&](int t, int) { return static_cast<float>(t % 2 ? -a : a); });
  EXPECT_NEAR(*m.bandEnergy, 0.0, kEnergyTolerance);
  EXPECT_NEAR(*m.meanAbsoluteChange, 2 * a, 1e-7);
}

TEST(Flicker, ConstantErrorDoesNotFlicker) {
  FlickerMeasures m = flickerOf(24, 24, [](int, int) { return 0.3f; });
  EXPECT_NEAR(*m.bandEnergy, 0.0, kEnergyTolerance);
  EXPECT_NEAR(*m.meanAbsoluteChange, 0.0, 1e-9);
}

TEST(Flicker, AllBinsSumToTheVarianceForOddAndEvenLengths) {
  // Parseval with the one-sided normalisation: over every non-DC bin the power adds up to
  // mean(e^2) - mean(e)^2 of each pixel's series.
  for (int frames : {15, 16}) {
    auto e = [](int t, int p) { return static_cast<float>(std::sin(1.7 * t * t + p) * 0.3 + 0.1); };
    FlickerMeasures m = flickerOf(frames, 24, e, {}, FlickerBand{0, 1e9}, 1);
    double mean = 0, meanSquare = 0;
    for (int t = 0; t < frames; ++t) {
      mean += e(t, 0) / double(frames);
      meanSquare += e(t, 0) * double(e(t, 0)) / frames;
    }
    EXPECT_NEAR(*m.bandEnergy, meanSquare - mean * mean, 1e-6) << frames << " frames";
  }
}

TEST(Flicker, MaskSelectsThePixelsAveraged) {
  // Pixels 0 and 1 flicker at 5 Hz, pixels 2 and 3 are steady; the masks pick either pair.
  const double a = 0.1;
  auto e = [&](int t, int p) { return p < 2 ? static_cast<float>(a * std::sin(2 * M_PI * 5 * t / 24)) : 0.f; };
  PixelMask flickering{4, 1, {1, 1, 0, 0}}, steady{4, 1, {0, 0, 1, 1}};
  EXPECT_NEAR(*flickerOf(24, 24, e, flickering).bandEnergy, a * a / 2, kEnergyTolerance);
  EXPECT_NEAR(*flickerOf(24, 24, e, steady).bandEnergy, 0.0, kEnergyTolerance);
  EXPECT_NEAR(*flickerOf(24, 24, e).bandEnergy, a * a / 4, kEnergyTolerance);  // unmasked: half the pixels
}

TEST(Flicker, OneFrameHasNoTemporalMeasures) {
  FlickerMeasures m = flickerOf(1, 24, [](int, int) { return 0.2f; });
  EXPECT_FALSE(m.bandEnergy);
  EXPECT_FALSE(m.meanAbsoluteChange);
}

TEST(Flicker, AddingTooFewFramesIsAnError) {
  FlickerAccumulator accumulator(2, 1, 3, 24);
  accumulator.add({0.f, 0.f});
  EXPECT_THROW(accumulator.finish(), Error);
}

// ---------------------------------------------------------------------------------------------
// Window guidance

TEST(WindowGuidance, AutoWindowIsOneSecondOfFrames) {
  EXPECT_EQ(autoWindow(24), 24);
  EXPECT_EQ(autoWindow(60), 60);
  EXPECT_EQ(autoWindow(29.97f), 30);
  EXPECT_EQ(autoWindow(0.2f), 1);
  EXPECT_THROW(autoWindow(0), Error);
  EXPECT_THROW(autoWindow(NAN), Error);
}

TEST(WindowGuidance, BoxWindowGainHasZerosAtMultiplesOfOneOverT) {
  EXPECT_NEAR(boxWindowGain(0, 24, 24), 1.0, 1e-12);
  EXPECT_NEAR(boxWindowGain(3, 24, 24), 0.0, 1e-9);  // 24 frames at 24 fps: zeros at 1, 2, 3 ... Hz
  // Two frames average: |cos(pi f / fps)|, at 6 Hz and 24 fps cos(pi/4) = 0.7071.
  EXPECT_NEAR(boxWindowGain(6, 2, 24), std::sqrt(0.5), 1e-9);
}

TEST(WindowGuidance, OneSecondWindowAttenuatesTheSensitiveBandTenfold) {
  // The continuous box's side lobes are bounded by 1 / (pi f T): 0.106 at 3 Hz for T = 1 s.
  // The discrete 24-frame window stays below 0.12 over 3-8 Hz, while 4 frames (1/6 s) pass >= 0.5.
  EXPECT_LT(worstBoxWindowGain(3, 8, autoWindow(24), 24), 0.12);
  EXPECT_GT(worstBoxWindowGain(3, 8, 4, 24), 0.5);
}

}  // namespace
}  // namespace pixtrace
