// The header attributes every EXR file pixtrace writes carries (output images and G-buffer
// frames alike): `software`, Rec. 709/sRGB `chromaticities` and `framesPerSecond`
// (docs/FORMAT.md, "Output images"). Needs OpenEXR's headers, so only EXR writers include it.
#pragma once

#include <ImfHeader.h>

namespace pixtrace {

/// Adds software (kSoftwareName), chromaticities and, when framesPerSecond > 0, the rational
/// framesPerSecond to `header`.
void insertStandardExrAttributes(Imf::Header& header, double framesPerSecond);

}  // namespace pixtrace
