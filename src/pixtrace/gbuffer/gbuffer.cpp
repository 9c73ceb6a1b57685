#include "pixtrace/gbuffer/gbuffer.h"

#include <cstdio>

#include "pixtrace/core/error.h"

namespace pixtrace {

void NodeLayer::resize(size_t n) {
  for (auto* channel : {&r, &g, &b, &a, &z, &u, &v, &px, &py, &pz, &weight}) channel->assign(n, 0.f);
  for (auto* channel : {&objectId, &parent, &matrixId}) channel->assign(n, kNone);
  faceId.assign(n, 0);
  shadowBits.assign(n, 0);
  kind.assign(n, static_cast<uint32_t>(NodeKind::Primary));
}

void GBufferFrame::allocate(int w, int h, uint32_t slots) {
  width = w;
  height = h;
  size_t n = pixelCount();
  for (auto* channel : {&r, &g, &b, &a, &sampleX, &sampleY}) channel->assign(n, 0.f);
  nodes.assign(slots, NodeLayer{});
  for (NodeLayer& layer : nodes) layer.resize(n);
  matrices.clear();
}

JitterMode parseJitterMode(const std::string& name) {
  if (name == "none") return JitterMode::None;
  if (name == "random") return JitterMode::Random;
  if (name == "halton") return JitterMode::Halton;
  throw Error("unknown jitter mode '" + name + "' (expected none, random or halton)");
}

const char* jitterModeName(JitterMode mode) {
  switch (mode) {
    case JitterMode::None: return "none";
    case JitterMode::Random: return "random";
    case JitterMode::Halton: return "halton";
  }
  return "none";
}

std::string Manifest::frameFileName(int frame) {
  char name[32];
  std::snprintf(name, sizeof(name), "frame_%06d.exr", frame);
  return name;
}

int Manifest::indexOf(int frame) const {
  for (size_t i = 0; i < frames.size(); ++i)
    if (frames[i] == frame) return static_cast<int>(i);
  return -1;
}

}  // namespace pixtrace
