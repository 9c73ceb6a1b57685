// The program's name and version, as --version prints it and output files record it.
#pragma once

namespace pixtrace {

/// The name and version every output file records as its producer (keep in step with CMakeLists.txt).
inline constexpr const char* kSoftwareName = "pixtrace 0.1.0";

}  // namespace pixtrace
