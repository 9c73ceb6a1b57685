// The table of G-buffer EXR channels: one place that maps channel names to members,
// shared by the reader and the writer so the two cannot drift apart.
#pragma once

#include <string>
#include <vector>

#include "pixtrace/gbuffer/gbuffer.h"

namespace pixtrace::gbuffer_channels {

/// A float channel of a node layer and whether it must be finite (Z may be +inf on a miss).
struct FloatChannel {
  const char* suffix;
  std::vector<float> NodeLayer::*member;
  bool mustBeFinite;
};
/// An unsigned-integer channel of a node layer.
struct UintChannel {
  const char* suffix;
  std::vector<uint32_t> NodeLayer::*member;
};

inline const std::vector<FloatChannel>& nodeFloatChannels() {
  static const std::vector<FloatChannel> channels = {
      {"R", &NodeLayer::r, true},   {"G", &NodeLayer::g, true},   {"B", &NodeLayer::b, true},
      {"A", &NodeLayer::a, true},   {"Z", &NodeLayer::z, false},  {"u", &NodeLayer::u, true},
      {"v", &NodeLayer::v, true},   {"Px", &NodeLayer::px, true}, {"Py", &NodeLayer::py, true},
      {"Pz", &NodeLayer::pz, true}, {"weight", &NodeLayer::weight, true}};
  return channels;
}

inline const std::vector<UintChannel>& nodeUintChannels() {
  static const std::vector<UintChannel> channels = {
      {"objectId", &NodeLayer::objectId}, {"faceId", &NodeLayer::faceId},
      {"shadowBits", &NodeLayer::shadowBits}, {"kind", &NodeLayer::kind},
      {"parent", &NodeLayer::parent}, {"matrixId", &NodeLayer::matrixId}};
  return channels;
}

/// "node3.objectId" and so on.
inline std::string nodeChannelName(size_t slot, const char* suffix) {
  return "node" + std::to_string(slot) + "." + suffix;
}

}  // namespace pixtrace::gbuffer_channels
