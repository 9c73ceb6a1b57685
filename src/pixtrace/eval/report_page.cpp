#include "pixtrace/eval/report_page.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "pixtrace/core/version.h"

namespace fs = std::filesystem;

namespace pixtrace {
namespace {

constexpr double kNoValue = std::numeric_limits<double>::quiet_NaN();
constexpr int kViewerWidth = 768;  ///< Display width of the before/after image in CSS pixels, at most.

std::string escapeHtml(const std::string& text) {
  std::string out;
  for (char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

// Colour of series k in plots and legends (distinct hues, readable on white).
const char* seriesColour(size_t k) {
  static const char* colours[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#17becf"};
  return colours[k % 8];
}

// ------------------------------------------------------------------------------------------
// Script and style. The first script runs before anything else so that it sees every error.

const char* kErrorCapture = R"js(
window.reportErrors = [];
function reportError(text) {
  window.reportErrors.push(String(text));
  var el = document.getElementById('errors');
  if (el) { el.hidden = false; el.textContent = window.reportErrors.join('\n'); }
}
window.addEventListener('error', function (e) {
  reportError(e.message || ('cannot load ' + (e.target && (e.target.src || e.target.href))));
}, true);
window.addEventListener('unhandledrejection', function (e) { reportError('unhandled rejection: ' + e.reason); });
(function () {
  var original = console.error;
  console.error = function () { reportError(Array.prototype.join.call(arguments, ' ')); original.apply(console, arguments); };
})();
)js";

const char* kStyle = R"css(
body { font: 14px/1.4 system-ui, sans-serif; margin: 1.5em; color: #222; max-width: 1400px; }
h1 { font-size: 1.5em; margin: 0 0 .2em; } h2 { font-size: 1.15em; margin: 1.6em 0 .5em; } h3 { font-size: 1em; margin: 0 0 .3em; }
.meta, .note { color: #555; } code { font-size: .95em; }
#errors { color: #a00; background: #fee; padding: .5em; }
table { border-collapse: collapse; } th, td { padding: .25em .7em; border-bottom: 1px solid #ddd; text-align: right; }
th:first-child, td:first-child { text-align: left; } td.best { font-weight: bold; }
.controls { display: flex; gap: 1em; align-items: center; flex-wrap: wrap; margin: .4em 0; }
img { image-rendering: pixelated; }
.slider { position: relative; max-width: 100%; cursor: crosshair; user-select: none; }
.slider img { display: block; width: 100%; }
.slider img.right { position: absolute; left: 0; top: 0; }
.split-line { position: absolute; top: 0; bottom: 0; width: 2px; margin-left: -1px; background: #fff; box-shadow: 0 0 2px #000; pointer-events: none; }
.crop-box { position: absolute; border: 1px solid #ff0; box-shadow: 0 0 0 1px #000; pointer-events: none; }
#split { display: block; max-width: 100%; margin: .3em 0; }
.crops, .players { display: flex; flex-wrap: wrap; gap: 1em; }
.crop { margin: 0; } .crop figcaption { text-align: center; }
.crop .window { position: relative; width: 192px; height: 192px; overflow: hidden; background: #000; }
.crop .window img { position: absolute; left: 0; top: 0; transform-origin: 0 0; max-width: none; }
.player .pair { display: flex; gap: 4px; } .player .pair img { width: 256px; max-width: 40vw; }
.ramp { display: inline-block; width: 12em; height: .9em; vertical-align: middle;
        background: linear-gradient(to right, #000004, #57106e, #bc3754, #f98e09, #fcffa4); }
.legend-list { list-style: none; padding: 0; display: flex; gap: 1.2em; flex-wrap: wrap; }
.swatch { display: inline-block; width: 1.6em; height: .3em; vertical-align: middle; margin-right: .3em; }
svg.plot { display: block; margin: .5em 0 1em; max-width: 100%; height: auto; font-size: 11px; }
svg.plot .axis { stroke: #888; fill: none; } svg.plot .grid { stroke: #eee; }
svg.plot .cursor { stroke: #999; stroke-dasharray: 3 3; }
svg.plot text { fill: #444; }
)css";

const char* kScript = R"js(
(function () {
  'use strict';
  var data = JSON.parse(document.getElementById('report-data').textContent);
  var seqs = data.sequences, frames = data.frames, n = frames.length, cropSize = 192;
  var state = { frame: 0, cx: data.width / 2, cy: data.height / 2 };
  function $(id) { return document.getElementById(id); }
  function each(selector, f) { Array.prototype.forEach.call(document.querySelectorAll(selector), f); }
  function src(seq, stem, i) { return seq.dir + '/' + stem + '_' + ('00000' + frames[i]).slice(-6) + '.png'; }

  // A Play/Pause button that calls step() at the sequence's frame rate while playing.
  function playButton(button, step) {
    var timer = null;
    button.addEventListener('click', function () {
      if (timer) { clearInterval(timer); timer = null; button.textContent = 'Play'; return; }
      timer = setInterval(step, 1000 / data.fps);
      button.textContent = 'Pause';
    });
  }
  function plotX(svg, i) {
    var x0 = +svg.dataset.x0, x1 = +svg.dataset.x1;
    return n > 1 ? x0 + (x1 - x0) * i / (n - 1) : (x0 + x1) / 2;
  }

  // The before/after pair, the crops and the plots' cursor all show state.frame.
  function showFrame() {
    var i = state.frame;
    $('left-img').src = src(seqs[$('left').value], 'frame', i);
    $('right-img').src = src(seqs[$('right').value], 'frame', i);
    $('frame').value = i;
    $('frame-label').textContent = frames[i];
    each('.crop', function (crop) { crop.querySelector('img').src = src(seqs[crop.dataset.seq], 'frame', i); });
    each('svg.plot .cursor', function (line) {
      var x = plotX(line.ownerSVGElement, i);
      line.setAttribute('x1', x); line.setAttribute('x2', x);
    });
  }
  function showSplit() {
    var p = $('split').value;
    $('right-img').style.clipPath = 'inset(0 0 0 ' + p + '%)';
    $('split-line').style.left = p + '%';
  }
  function showCrops() {
    var z = +$('zoom').value, w = cropSize / z, box = $('crop-box').style;
    each('.crop img', function (img) {
      img.style.width = data.width * z + 'px';
      img.style.transform = 'translate(' + (cropSize / 2 - state.cx * z) + 'px,' + (cropSize / 2 - state.cy * z) + 'px)';
    });
    box.left = 100 * (state.cx - w / 2) / data.width + '%';
    box.top = 100 * (state.cy - w / 2) / data.height + '%';
    box.width = 100 * w / data.width + '%';
    box.height = 100 * w / data.height + '%';
  }

  $('frame').addEventListener('input', function () { state.frame = +this.value; showFrame(); });
  $('left').addEventListener('change', showFrame);
  $('right').addEventListener('change', showFrame);
  $('split').addEventListener('input', showSplit);
  $('zoom').addEventListener('change', showCrops);
  $('slider').addEventListener('click', function (e) {
    var r = this.getBoundingClientRect();
    state.cx = (e.clientX - r.left) / r.width * data.width;
    state.cy = (e.clientY - r.top) / r.height * data.height;
    showCrops();
  });
  playButton($('play'), function () { state.frame = (state.frame + 1) % n; showFrame(); });
  each('svg.plot', function (svg) {
    svg.addEventListener('click', function (e) {
      var r = svg.getBoundingClientRect(), x = (e.clientX - r.left) * svg.viewBox.baseVal.width / r.width;
      var x0 = +svg.dataset.x0, x1 = +svg.dataset.x1;
      state.frame = n > 1 ? Math.max(0, Math.min(n - 1, Math.round((x - x0) / (x1 - x0) * (n - 1)))) : 0;
      showFrame();
    });
  });

  // Every sequence's own player: image and heat map, scrubber, Play/Pause.
  each('.player', function (el) {
    var seq = seqs[el.dataset.seq], i = 0, scrub = el.querySelector('.scrub'), heat = el.querySelector('.heat');
    function show() {
      el.querySelector('.frame').src = src(seq, 'frame', i);
      if (heat) heat.src = src(seq, 'error', i);
      el.querySelector('.label').textContent = frames[i];
      scrub.value = i;
    }
    scrub.addEventListener('input', function () { i = +scrub.value; show(); });
    playButton(el.querySelector('.play'), function () { i = (i + 1) % n; show(); });
    show();
  });

  showFrame(); showSplit(); showCrops();

  // With #selfcheck in the URL (the browser test), drive every control once and check that the
  // page followed, then put everything back.
  function exerciseControls(problems) {
    function set(id, value, type) { $(id).value = value; $(id).dispatchEvent(new Event(type)); }
    set('split', 30, 'input');
    if ($('right-img').style.clipPath.indexOf('30%') < 0) problems.push('split');
    set('frame', n - 1, 'input');
    if ($('left-img').getAttribute('src') !== src(seqs[$('left').value], 'frame', n - 1)) problems.push('scrubber');
    set('left', seqs.length - 1, 'change');
    if ($('left-img').getAttribute('src') !== src(seqs[seqs.length - 1], 'frame', n - 1)) problems.push('left choice');
    set('zoom', 8, 'change');
    if (document.querySelector('.crop img').style.width !== data.width * 8 + 'px') problems.push('zoom');
    $('play').click(); $('play').click();
    each('.player .play', function (b) { b.click(); b.click(); });
    set('split', 50, 'input'); set('frame', 0, 'input'); set('left', 1, 'change'); set('zoom', 4, 'change');
  }

  // Self-check for the browser test: the parts exist, every image loaded, no error was seen.
  window.addEventListener('load', function () {
    var problems = [];
    if (document.querySelectorAll('#slider img').length !== 2 || !$('split')) problems.push('slider');
    if (document.querySelectorAll('.crop img').length !== seqs.length) problems.push('crops');
    if (document.querySelectorAll('svg.plot').length !== 3) problems.push('plots');
    if (document.querySelectorAll('.player').length !== seqs.length) problems.push('players');
    each('img', function (img) { if (!img.complete || !img.naturalWidth) problems.push('image ' + img.getAttribute('src')); });
    if (location.hash === '#selfcheck') exerciseControls(problems);
    if (window.reportErrors.length) problems.push('errors: ' + window.reportErrors.join('; '));
    $('selfcheck').textContent = problems.length ? 'fail: ' + problems.join(', ') : 'ok: slider,crops,plots,players,images' + (location.hash === '#selfcheck' ? ',controls' : '');
  });
})();
)js";

// ------------------------------------------------------------------------------------------
// Page parts

struct Sequence {
  std::string name, dir;  ///< dir relative to the report folder.
  bool heatMap = false;
};

std::vector<Sequence> pageSequences(const ReportSettings& settings) {
  std::vector<Sequence> sequences = {{"reference", "reference", false}};
  for (const ReportMethod& m : settings.methods) sequences.push_back({m.name, "methods/" + m.name, true});
  return sequences;
}

std::string framePng(const Sequence& s, const char* stem, int frame) {
  return fmt::format("{}/{}_{:06d}.png", s.dir, stem, frame);
}

std::string formatValue(double value, const char* format) {
  if (std::isnan(value)) return "–";
  if (std::isinf(value)) return value > 0 ? "∞" : "−∞";
  return fmt::format(fmt::runtime(format), value);
}

// One summary column: its heading, how to print it, and which way is better.
struct Column {
  const char* heading;
  const char* format;
  bool higherIsBetter;
  double (*value)(const SequenceMetrics&);
};

std::string summaryTable(const ReportSettings& settings, const ReportResult& result) {
  static const Column columns[] = {
      {"PSNR (dB)", "{:.2f}", true, [](const SequenceMetrics& m) { return m.psnr; }},
      {"mean SSIM", "{:.4f}", true, [](const SequenceMetrics& m) { return m.meanSsim; }},
      {"flicker mean |Δe|", "{:.5f}", false,
       [](const SequenceMetrics& m) { return m.flicker.meanAbsoluteChange.value_or(kNoValue); }},
      {"flicker 3–8 Hz energy", "{:.3g}", false,
       [](const SequenceMetrics& m) { return m.flicker.bandEnergy.value_or(kNoValue); }}};
  std::string html = "<table id=\"summary-table\"><thead><tr><th>method</th>";
  for (const Column& c : columns) html += fmt::format("<th>{}</th>", escapeHtml(c.heading));
  html += "<th>frames from</th></tr></thead><tbody>\n";
  for (size_t k = 0; k < result.methods.size(); ++k) {
    html += fmt::format("<tr><td><span class=\"swatch\" style=\"background:{}\"></span>{}</td>", seriesColour(k),
                        escapeHtml(result.methods[k].name));
    for (const Column& c : columns) {
      double v = c.value(result.methods[k].metrics);
      bool best = result.methods.size() > 1 && !std::isnan(v) &&
                  std::all_of(result.methods.begin(), result.methods.end(), [&](const ReportedMethod& other) {
                    double o = c.value(other.metrics);
                    return std::isnan(o) || (c.higherIsBetter ? v >= o : v <= o);
                  });
      html += fmt::format("<td{}>{}</td>", best ? " class=\"best\"" : "", formatValue(v, c.format));
    }
    html += fmt::format("<td><code>{}</code></td></tr>\n", escapeHtml(settings.methods[k].dir));
  }
  return html + "</tbody></table>\n";
}

std::string sequenceOptions(const std::vector<Sequence>& sequences, size_t selected) {
  std::string html;
  for (size_t i = 0; i < sequences.size(); ++i)
    html += fmt::format("<option value=\"{}\"{}>{}</option>", i, i == selected ? " selected" : "",
                        escapeHtml(sequences[i].name));
  return html;
}

std::string compareSection(const std::vector<Sequence>& sequences, const ReportResult& result, int width) {
  int displayWidth = width * std::max(1, kViewerWidth / std::max(1, width));
  int first = result.frames.front();
  return fmt::format(R"(<section id="compare"><h2>Before / after</h2>
<div class="controls"><label>left <select id="left">{}</select></label>
<label>right <select id="right">{}</select></label>
<button id="play" type="button">Play</button>
<label>frame <input id="frame" type="range" min="0" max="{}" value="0"></label> <output id="frame-label">{}</output></div>
<div id="slider" class="slider" style="width:{}px"><img id="left-img" alt="left" src="{}"><img id="right-img" class="right" alt="right" src="{}"><div id="split-line" class="split-line"></div><div id="crop-box" class="crop-box"></div></div>
<input id="split" type="range" min="0" max="100" value="50" style="width:{}px" aria-label="split position">
<p class="note">Drag the split to compare; click the image to move the zoomed crops (yellow box).</p>
</section>
)",
                     sequenceOptions(sequences, 1), sequenceOptions(sequences, 0), result.frames.size() - 1, first,
                     displayWidth, framePng(sequences[1], "frame", first), framePng(sequences[0], "frame", first),
                     displayWidth);
}

std::string cropsSection(const std::vector<Sequence>& sequences, int firstFrame) {
  std::string html = R"(<section id="crops-section"><h2>Zoomed crops</h2>
<div class="controls"><label>zoom <select id="zoom"><option>2</option><option selected>4</option><option>8</option><option>16</option></select></label></div>
<div id="crops" class="crops">
)";
  for (size_t i = 0; i < sequences.size(); ++i)
    html += fmt::format("<figure class=\"crop\" data-seq=\"{}\"><div class=\"window\"><img alt=\"{}\" src=\"{}\"></div>"
                        "<figcaption>{}</figcaption></figure>\n",
                        i, escapeHtml(sequences[i].name), framePng(sequences[i], "frame", firstFrame),
                        escapeHtml(sequences[i].name));
  return html + "</div></section>\n";
}

std::string videoLinks(const ReportSettings& settings, const ReportResult& result) {
  if (result.videos.empty()) return "";
  std::string html = "<p id=\"videos\">Videos (H.264):";
  for (const std::string& video : result.videos) {
    std::string relative = fs::relative(video, settings.outDir).generic_string();
    html += fmt::format(" <a href=\"{0}\">{0}</a>", escapeHtml(relative));
  }
  return html + "</p>\n";
}

std::string sequencesSection(const std::vector<Sequence>& sequences, const ReportSettings& settings,
                             const ReportResult& result) {
  int first = result.frames.front();
  std::string html = fmt::format(R"(<section id="sequences"><h2>Sequences and error heat maps</h2>
<p class="legend">heat map of the luma error |Y′(method) − Y′(reference)|: 0 <span class="ramp"></span> {} and above</p>
<div class="players">
)",
                                 settings.heatMapScale);
  for (size_t i = 0; i < sequences.size(); ++i) {
    const Sequence& s = sequences[i];
    std::string heat = s.heatMap ? fmt::format("<img class=\"heat\" alt=\"error of {}\" src=\"{}\">", escapeHtml(s.name),
                                               framePng(s, "error", first))
                                 : "";
    html += fmt::format(R"(<div class="player" data-seq="{}"><h3>{}</h3><div class="pair"><img class="frame" alt="{}" src="{}">{}</div>
<div class="controls"><button type="button" class="play">Play</button><input type="range" class="scrub" min="0" max="{}" value="0" aria-label="frame of {}"><output class="label">{}</output></div></div>
)",
                        i, escapeHtml(s.name), escapeHtml(s.name), framePng(s, "frame", first), heat,
                        result.frames.size() - 1, escapeHtml(s.name), first);
  }
  return html + "</div>\n" + videoLinks(settings, result) + "</section>\n";
}

// One value per frame of every method, NaN where it has none (infinite PSNR included).
std::vector<std::vector<double>> perFrame(const ReportResult& result, double (*value)(const FrameMetrics&)) {
  std::vector<std::vector<double>> series;
  for (const ReportedMethod& m : result.methods) {
    series.emplace_back();
    for (const FrameMetrics& f : m.metrics.frames) {
      double v = value(f);
      series.back().push_back(std::isfinite(v) ? v : kNoValue);
    }
  }
  return series;
}

std::string plotsSection(const ReportResult& result) {
  std::string html = "<section id=\"plots\"><h2>Over frames</h2>\n<ul class=\"legend-list\">";
  for (size_t k = 0; k < result.methods.size(); ++k)
    html += fmt::format("<li><span class=\"swatch\" style=\"background:{}\"></span>{}</li>", seriesColour(k),
                        escapeHtml(result.methods[k].name));
  html += "</ul>\n<p class=\"note\">Click a plot to show that frame above.</p>\n";
  html += svgLinePlot("plot-psnr", "PSNR (dB)", result.frames, perFrame(result, [](const FrameMetrics& f) { return f.psnr; }));
  html += svgLinePlot("plot-ssim", "SSIM", result.frames, perFrame(result, [](const FrameMetrics& f) { return f.ssim; }));
  html += svgLinePlot("plot-flicker", "flicker |Δe|", result.frames, perFrame(result, [](const FrameMetrics& f) {
                        return f.flickerChange.value_or(kNoValue);
                      }));
  return html + "</section>\n";
}

std::string pageData(const std::vector<Sequence>& sequences, const ReportResult& result, int width, int height) {
  nlohmann::json list = nlohmann::json::array();
  for (const Sequence& s : sequences) list.push_back({{"name", s.name}, {"dir", s.dir}, {"heat", s.heatMap}});
  nlohmann::json data = {{"frames", result.frames}, {"fps", result.fps}, {"width", width},
                         {"height", height}, {"sequences", list}};
  std::string text = data.dump();
  // "</" would end the script element early.
  for (size_t at = text.find("</"); at != std::string::npos; at = text.find("</", at + 3)) text.replace(at, 2, "<\\/");
  return text;
}

// "Nice" tick values covering [lo, hi]: steps of 1, 2 or 5 times a power of ten.
std::vector<double> ticks(double lo, double hi, int wanted) {
  double raw = (hi - lo) / wanted, power = std::pow(10.0, std::floor(std::log10(raw)));
  double step = power * (raw / power < 1.5 ? 1 : raw / power < 3.5 ? 2 : raw / power < 7.5 ? 5 : 10);
  std::vector<double> values;
  for (double v = std::ceil(lo / step) * step; v <= hi + step * 1e-9; v += step) values.push_back(std::abs(v) < step * 1e-9 ? 0 : v);
  return values;
}

}  // namespace

std::string svgLinePlot(const std::string& id, const std::string& yLabel, const std::vector<int>& frames,
                        const std::vector<std::vector<double>>& series) {
  const double width = 640, height = 220, left = 64, right = 12, top = 12, bottom = 36;
  double lo = INFINITY, hi = -INFINITY;
  for (const auto& s : series)
    for (double v : s)
      if (std::isfinite(v)) lo = std::min(lo, v), hi = std::max(hi, v);
  if (!(lo <= hi)) lo = 0, hi = 1;
  double pad = hi > lo ? 0.06 * (hi - lo) : std::max(1e-3, 0.05 * std::abs(hi));
  lo -= pad, hi += pad;
  size_t n = frames.size();
  auto x = [&](size_t i) { return n > 1 ? left + (width - left - right) * i / (n - 1) : (left + width - right) / 2; };
  auto y = [&](double v) { return top + (height - top - bottom) * (1 - (v - lo) / (hi - lo)); };
  std::string svg = fmt::format(
      "<svg class=\"plot\" id=\"{}\" xmlns=\"http://www.w3.org/2000/svg\" viewBox=\"0 0 {} {}\" width=\"{}\" "
      "height=\"{}\" data-x0=\"{}\" data-x1=\"{}\" role=\"img\" aria-label=\"{} over frames\">\n",
      id, width, height, width, height, left, width - right, escapeHtml(yLabel));
  for (double v : ticks(lo, hi, 4))
    svg += fmt::format("<line class=\"grid\" x1=\"{0}\" x2=\"{1}\" y1=\"{2:.1f}\" y2=\"{2:.1f}\"/><text x=\"{3}\" "
                       "y=\"{4:.1f}\" text-anchor=\"end\">{5:.4g}</text>\n",
                       left, width - right, y(v), left - 4, y(v) + 4, v);
  size_t step = std::max<size_t>(1, (n + 7) / 8);
  for (size_t i = 0; i < n; i += step)
    svg += fmt::format("<text x=\"{:.1f}\" y=\"{}\" text-anchor=\"middle\">{}</text>\n", x(i), height - bottom + 14, frames[i]);
  svg += fmt::format("<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">frame</text>\n", (left + width - right) / 2, height - 4);
  svg += fmt::format("<text transform=\"translate(12 {}) rotate(-90)\" text-anchor=\"middle\">{}</text>\n",
                     (top + height - bottom) / 2, escapeHtml(yLabel));
  svg += fmt::format("<rect class=\"axis\" x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\"/>\n", left, top,
                     width - left - right, height - top - bottom);
  for (size_t k = 0; k < series.size(); ++k) {
    std::vector<std::pair<double, double>> run;  // consecutive points; a missing value ends a run
    auto flush = [&] {
      if (run.size() == 1)
        svg += fmt::format("<circle cx=\"{:.1f}\" cy=\"{:.1f}\" r=\"2.5\" fill=\"{}\"/>\n", run[0].first,
                           run[0].second, seriesColour(k));
      if (run.size() > 1) {
        std::string points;
        for (auto [px, py] : run) points += fmt::format("{:.1f},{:.1f} ", px, py);
        svg += fmt::format("<polyline fill=\"none\" stroke=\"{}\" stroke-width=\"1.5\" points=\"{}\"/>\n",
                           seriesColour(k), points);
      }
      run.clear();
    };
    for (size_t i = 0; i < series[k].size() && i < n; ++i) {
      if (std::isnan(series[k][i])) flush();
      else run.push_back({x(i), y(series[k][i])});
    }
    flush();
  }
  svg += fmt::format("<line class=\"cursor\" x1=\"{0}\" x2=\"{0}\" y1=\"{1}\" y2=\"{2}\"/>\n</svg>\n", x(0), top, height - bottom);
  return svg;
}

std::string reportPageHtml(const ReportSettings& settings, const ReportResult& result) {
  std::vector<Sequence> sequences = pageSequences(settings);
  const SequenceMetrics& first = result.methods.front().metrics;
  std::string meta = fmt::format("{}×{} pixels, {} frame(s) ({}–{}) at {} fps; reference <code>{}</code>; written by {}.",
                                 first.width, first.height, result.frames.size(), result.frames.front(),
                                 result.frames.back(), result.fps, escapeHtml(settings.referenceDir), kSoftwareName);
  std::string html = fmt::format(R"(<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><meta name="viewport" content="width=device-width, initial-scale=1">
<title>{0}</title>
<script>{1}</script>
<style>{2}</style>
</head><body>
<header><h1>{0}</h1><p class="meta">{3}</p></header>
<pre id="errors" hidden></pre>
<section id="summary"><h2>Summary</h2>
{4}<p class="note">Against the reference, on sRGB display values: PSNR of the mean MSE over frames, mean SSIM on luma,
flicker = mean |e<sub>t</sub> − e<sub>t−1</sub>| of the luma error e and its 3–8 Hz energy (docs/EVAL.md). Bold: best.</p>
</section>
)",
                                 escapeHtml(settings.title), kErrorCapture, kStyle, meta, summaryTable(settings, result));
  html += compareSection(sequences, result, first.width);
  html += cropsSection(sequences, result.frames.front());
  html += plotsSection(result);
  html += sequencesSection(sequences, settings, result);
  html += "<script type=\"application/json\" id=\"report-data\">" + pageData(sequences, result, first.width, first.height) +
          "</script>\n";
  html += std::string("<script>") + kScript + "</script>\n";
  html += "<div id=\"selfcheck\" hidden>pending</div>\n</body></html>\n";
  return html;
}

}  // namespace pixtrace
