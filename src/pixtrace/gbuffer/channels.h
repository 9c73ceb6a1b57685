// The table of G-buffer EXR channels: one place that maps channel names to members,
// shared by the reader and the writer so the two cannot drift apart (docs/FORMAT.md).
#pragma once

#include <string>
#include <vector>

#include "pixtrace/gbuffer/gbuffer.h"

namespace pixtrace::gbuffer_channels {

/// Which slots store a channel: every slot, or only those where it is not implied.
enum class StoredIn { AllSlots, SecondarySlots, ReflectionSlots };

/// True when a channel kept `in` these slots is stored for slot s (slot 0's weight is
/// always 1; only reflections reference beam matrices).
inline bool storedFor(StoredIn in, uint32_t slot) {
  switch (in) {
    case StoredIn::AllSlots: return true;
    case StoredIn::SecondarySlots: return slot != 0;
    case StoredIn::ReflectionSlots: return holdsMatrixIds(slot);
  }
  return true;
}

/// A float channel of a node layer and whether it must be finite (Z may be +inf on a miss).
struct FloatChannel {
  const char* suffix;
  std::vector<float> NodeLayer::*member;
  bool mustBeFinite;
  StoredIn storedIn;
};
/// An unsigned-integer channel of a node layer.
struct UintChannel {
  const char* suffix;
  std::vector<uint32_t> NodeLayer::*member;
  StoredIn storedIn;
};

inline const std::vector<FloatChannel>& nodeFloatChannels() {
  static const std::vector<FloatChannel> channels = {
      {"R", &NodeLayer::r, true, StoredIn::AllSlots},   {"G", &NodeLayer::g, true, StoredIn::AllSlots},
      {"B", &NodeLayer::b, true, StoredIn::AllSlots},   {"Z", &NodeLayer::z, false, StoredIn::AllSlots},
      {"u", &NodeLayer::u, true, StoredIn::AllSlots},   {"v", &NodeLayer::v, true, StoredIn::AllSlots},
      {"weight", &NodeLayer::weight, true, StoredIn::SecondarySlots}};
  return channels;
}

inline const std::vector<UintChannel>& nodeUintChannels() {
  static const std::vector<UintChannel> channels = {
      {"objectId", &NodeLayer::objectId, StoredIn::AllSlots},
      {"faceId", &NodeLayer::faceId, StoredIn::AllSlots},
      {"shadowBits", &NodeLayer::shadowBits, StoredIn::AllSlots},
      {"matrixId", &NodeLayer::matrixId, StoredIn::ReflectionSlots}};
  return channels;
}

/// An optional AOV channel (AovLayer); every one is finite. The names are the layers
/// compositors read: `albedo` and `N` (OIDN's albedo and normal inputs), `Z` (depth), and
/// Nuke's `forward` motion layer (u, v: the pixel's displacement to the next frame).
struct AovChannel {
  const char* name;
  std::vector<float> AovLayer::*member;
};

inline const std::vector<AovChannel>& aovChannels() {
  static const std::vector<AovChannel> channels = {
      {"albedo.R", &AovLayer::albedoR}, {"albedo.G", &AovLayer::albedoG}, {"albedo.B", &AovLayer::albedoB},
      {"N.X", &AovLayer::normalX},      {"N.Y", &AovLayer::normalY},      {"N.Z", &AovLayer::normalZ},
      {"Z", &AovLayer::depth},          {"forward.u", &AovLayer::motionX}, {"forward.v", &AovLayer::motionY}};
  return channels;
}

/// "node3.objectId" and so on.
inline std::string nodeChannelName(size_t slot, const char* suffix) {
  return "node" + std::to_string(slot) + "." + suffix;
}

}  // namespace pixtrace::gbuffer_channels
