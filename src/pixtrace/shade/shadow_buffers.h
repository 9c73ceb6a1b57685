// Shadow buffers stored with a G-buffer sequence: `shadows_%06d.exr` beside each frame,
// holding every light's depth map at that frame (docs/FORMAT.md).
#pragma once

#include <string>
#include <vector>

#include "pixtrace/shade/shadow_map.h"

namespace pixtrace {

/// The automatic depth-map size: 4 texels per image pixel along the larger image side,
/// as a power of two in [512, 2048] (docs/FILTER.md gives the measurements behind it).
int autoShadowMapSize(int width, int height);

/// File name of frame f's shadow buffers ("shadows_000012.exr").
std::string shadowBufferFileName(int frame);

/// Rasterises one depth map per light of `state` from the scene's geometry at that instant,
/// reusing the storage of `storage` (an earlier frame's maps) when given.
std::vector<ShadowMap> buildShadowMaps(const Scene& scene, const FrameState& state, int size,
                                       std::vector<ShadowMap> storage = {});

/// Writes the maps of one frame (temporary name, then rename).
void writeShadowBuffers(const std::string& path, const std::vector<ShadowMap>& maps);

/// Reads one frame's maps; throws Error naming the file if it is missing, truncated, holds
/// a different number of lights than `lights`, or maps of a size other than `size`.
std::vector<ShadowMap> readShadowBuffers(const std::string& path, const std::vector<LightState>& lights, int size);

}  // namespace pixtrace
