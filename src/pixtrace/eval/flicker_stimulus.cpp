#include "pixtrace/eval/flicker_stimulus.h"

#include <cmath>
#include <filesystem>
#include <fstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "pixtrace/core/error.h"
#include "pixtrace/core/files.h"
#include "pixtrace/core/random.h"

namespace fs = std::filesystem;

namespace pixtrace {

void validateFlickerStimulus(const FlickerStimulusSettings& s) {
  if (!(s.fps > 0)) throw Error(fmt::format("--fps {}: must be positive", s.fps));
  if (!(s.frequencyHz > 0 && s.frequencyHz <= 0.5 * s.fps))
    throw Error(fmt::format("--freq {}: must be in (0, fps/2 = {}] Hz so the frames can represent it", s.frequencyHz,
                            0.5 * s.fps));
  if (!(s.amplitude >= 0 && s.amplitude <= kMaxFlickerAmplitude))
    throw Error(fmt::format("--amplitude {}: must be in [0, {}] so that I0 +- m I1 stays within [0, 1]", s.amplitude,
                            kMaxFlickerAmplitude));
  if (s.frames < 1) throw Error(fmt::format("--frames {}: must be at least 1", s.frames));
  if (s.size < 1 || s.size > 8192) throw Error(fmt::format("--size {}: must be in [1, 8192]", s.size));
}

FlickerPatterns makeFlickerPatterns(int size, uint64_t seed) {
  FlickerPatterns p{size, std::vector<float>(static_cast<size_t>(size) * size),
                    std::vector<float>(static_cast<size_t>(size) * size)};
  for (size_t i = 0; i < p.base.size(); ++i) {
    // Counter-based hashing: each pixel's value depends only on (seed, pattern, pixel).
    p.base[i] = 0.25f + 0.5f * toUnitFloat(hashCombine(seed, 0, i));
    p.modulation[i] = -1.f + 2.f * toUnitFloat(hashCombine(seed, 1, i));
  }
  return p;
}

double flickerModulation(const FlickerStimulusSettings& s, int frame) {
  return s.amplitude * std::sin(2.0 * M_PI * s.frequencyHz * frame / s.fps);
}

Image flickerStimulusFrame(const FlickerPatterns& patterns, double modulation) {
  Image image(patterns.size, patterns.size);
  for (size_t i = 0; i < patterns.base.size(); ++i) {
    float display = std::clamp(static_cast<float>(patterns.base[i] + modulation * patterns.modulation[i]), 0.f, 1.f);
    float linear = srgbToLinear(display);
    image.set(static_cast<int>(i % patterns.size), static_cast<int>(i / patterns.size), Vec3(linear));
  }
  return image;
}

static std::string stimulusDescription(const FlickerStimulusSettings& s) {
  nlohmann::json json = {{"field", "I = I0 + m sin(2 pi f t) I1 (display values, sRGB-encoded)"},
                         {"frequencyHz", s.frequencyHz},
                         {"amplitude", s.amplitude},
                         {"frames", s.frames},
                         {"fps", s.fps},
                         {"size", s.size},
                         {"seed", s.seed},
                         {"I0", "uniform white noise in [0.25, 0.75]"},
                         {"I1", "uniform white noise in [-1, 1]"}};
  return json.dump(2) + "\n";
}

void writeFlickerStimulus(const FlickerStimulusSettings& settings, const std::string& dir,
                          const std::function<void()>& onFrame) {
  validateFlickerStimulus(settings);
  ensureWritableDirectory(dir);
  FlickerPatterns patterns = makeFlickerPatterns(settings.size, settings.seed);
  for (int n = 0; n < settings.frames; ++n) {
    Image frame = flickerStimulusFrame(patterns, flickerModulation(settings, n));
    writePng(sequenceFilePath(dir, n, "png"), frame);
    writeExr(sequenceFilePath(dir, n, "exr"), frame, {{"pixtrace.stimulus", "flicker"}, {"pixtrace.frame", n}}, settings.fps);
    if (onFrame) onFrame();
  }
  writeFileAtomically((fs::path(dir) / "stimulus.json").string(), stimulusDescription(settings));
}

// ---------------------------------------------------------------------------------------------
// The HTML page

static std::string base64(const std::vector<unsigned char>& bytes) {
  static const char* digits = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  for (size_t i = 0; i < bytes.size(); i += 3) {
    uint32_t chunk = bytes[i] << 16;
    if (i + 1 < bytes.size()) chunk |= bytes[i + 1] << 8;
    if (i + 2 < bytes.size()) chunk |= bytes[i + 2];
    out += digits[(chunk >> 18) & 63];
    out += digits[(chunk >> 12) & 63];
    out += i + 1 < bytes.size() ? digits[(chunk >> 6) & 63] : '=';
    out += i + 2 < bytes.size() ? digits[chunk & 63] : '=';
  }
  return out;
}

// 8-bit codes of a pattern: value v in [lo, hi] maps to round(255 (v - lo) / (hi - lo)).
static std::string encodePattern(const std::vector<float>& values, float lo, float hi) {
  std::vector<unsigned char> bytes(values.size());
  for (size_t i = 0; i < values.size(); ++i)
    bytes[i] = static_cast<unsigned char>(std::lround(255.f * std::clamp((values[i] - lo) / (hi - lo), 0.f, 1.f)));
  return base64(bytes);
}

static const char* kHtmlTemplate = R"HTML(<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>pixtrace flicker threshold</title>
<style>
  body {{ background: #777; color: #000; font: 15px sans-serif; margin: 2em; }}
  canvas {{ image-rendering: pixelated; display: block; margin-bottom: 1em; }}
  label {{ display: inline-block; min-width: 8em; }}
  table {{ border-collapse: collapse; margin-top: 1em; }}
  td, th {{ border: 1px solid #333; padding: 2px 8px; }}
</style>
</head>
<body>
<h1>Flicker threshold (Shinya, Appendix)</h1>
<p>Field I = I0 + m&nbsp;sin(2&pi;ft)&nbsp;I1 from two white-noise patterns ({size}&times;{size}, seed {seed}).
Sit about 1&nbsp;m from the screen, start with m at 0, raise it until the flicker is just noticeable, then press
<em>Just noticeable</em>. Repeat for several frequencies. The page animates at the display's refresh rate
(the paper used 60&nbsp;Hz); t is taken from the browser's clock.</p>
<canvas id="field" width="{size}" height="{size}"></canvas>
<div><label for="m">m = <span id="mValue"></span></label>
  <input id="m" type="range" min="0" max="{maxAmplitude}" step="0.0005" value="{amplitude}" style="width:24em"></div>
<div><label for="f">f (Hz)</label> <input id="f" type="number" min="0.1" max="30" step="0.5" value="{frequency}"></div>
<div><label>refresh</label> <span id="rate">measuring&hellip;</span></div>
<p><button id="mark">Just noticeable</button> <button id="csv">Download CSV</button></p>
<table id="results"><tr><th>f (Hz)</th><th>threshold m</th></tr></table>
<script>
"use strict";
const size = {size};
function decode(text, lo, hi) {{
  const raw = atob(text), out = new Float32Array(raw.length);
  for (let i = 0; i < raw.length; ++i) out[i] = lo + (hi - lo) * raw.charCodeAt(i) / 255;
  return out;
}}
const I0 = decode("{base}", 0.25, 0.75), I1 = decode("{modulation}", -1, 1);
const canvas = document.getElementById("field"), context = canvas.getContext("2d");
const image = context.createImageData(size, size);
const mInput = document.getElementById("m"), fInput = document.getElementById("f");
const results = [];
let frames = 0, rateStart = null;
function draw(now) {{
  const m = parseFloat(mInput.value), f = parseFloat(fInput.value);
  document.getElementById("mValue").textContent = m.toFixed(4);
  const s = m * Math.sin(2 * Math.PI * f * now / 1000);
  const d = image.data;
  for (let i = 0; i < I0.length; ++i) {{
    const v = Math.round(255 * Math.min(1, Math.max(0, I0[i] + s * I1[i])));
    d[4 * i] = d[4 * i + 1] = d[4 * i + 2] = v;
    d[4 * i + 3] = 255;
  }}
  context.putImageData(image, 0, 0);
  if (rateStart === null) rateStart = now;
  if (++frames % 60 === 0) document.getElementById("rate").textContent = (1000 * frames / (now - rateStart)).toFixed(1) + " Hz";
  requestAnimationFrame(draw);
}}
document.getElementById("mark").onclick = () => {{
  const row = [parseFloat(fInput.value), parseFloat(mInput.value)];
  results.push(row);
  const tr = document.getElementById("results").insertRow();
  tr.insertCell().textContent = row[0];
  tr.insertCell().textContent = row[1].toFixed(4);
}};
document.getElementById("csv").onclick = () => {{
  const text = "frequency_hz,threshold_m\n" + results.map(r => r.join(",")).join("\n") + "\n";
  const link = document.createElement("a");
  link.href = "data:text/csv;charset=utf-8," + encodeURIComponent(text);
  link.download = "flicker_thresholds.csv";
  link.click();
}};
requestAnimationFrame(draw);
</script>
</body>
</html>
)HTML";

std::string flickerStimulusHtml(const FlickerPatterns& patterns, const FlickerStimulusSettings& settings) {
  return fmt::format(fmt::runtime(kHtmlTemplate), fmt::arg("size", patterns.size), fmt::arg("seed", settings.seed),
                     fmt::arg("maxAmplitude", kMaxFlickerAmplitude), fmt::arg("amplitude", settings.amplitude),
                     fmt::arg("frequency", settings.frequencyHz),
                     fmt::arg("base", encodePattern(patterns.base, 0.25f, 0.75f)),
                     fmt::arg("modulation", encodePattern(patterns.modulation, -1.f, 1.f)));
}

std::string writeFlickerStimulusPage(const FlickerStimulusSettings& settings, const std::string& dir) {
  validateFlickerStimulus(settings);
  ensureWritableDirectory(dir);
  std::string path = (fs::path(dir) / "index.html").string();
  writeFileAtomically(path, flickerStimulusHtml(makeFlickerPatterns(settings.size, settings.seed), settings));
  return path;
}

}  // namespace pixtrace
