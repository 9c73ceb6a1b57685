#include "pixtrace/core/memory.h"

#include <malloc.h>
#include <sys/resource.h>

#include <cctype>
#include <cmath>
#include <fstream>
#include <sstream>

namespace pixtrace {

void keepFrameBuffersInHeap() {
  constexpr int kLargestHeapBlock = 32 << 20;  // glibc's upper limit for the mmap threshold
  mallopt(M_MMAP_THRESHOLD, kLargestHeapBlock);
  mallopt(M_TRIM_THRESHOLD, 4 * kLargestHeapBlock);
}

long peakResidentBytes() {
  rusage usage{};
  if (getrusage(RUSAGE_SELF, &usage) != 0) return 0;
  return usage.ru_maxrss * 1024L;  // kilobytes on Linux
}

namespace {

size_t cgroupLimitBytes() {
  std::ifstream in("/sys/fs/cgroup/memory.max");  // cgroup v2; "max" when unlimited
  size_t limit = 0;
  return in >> limit ? limit : 0;
}

}  // namespace

size_t availableMemoryBytes() {
  std::ifstream in("/proc/meminfo");
  std::string line;
  size_t available = 0;
  while (std::getline(in, line))
    if (line.rfind("MemAvailable:", 0) == 0) {
      std::istringstream fields(line.substr(13));
      size_t kilobytes = 0;
      if (fields >> kilobytes) available = kilobytes * 1024;
    }
  size_t cgroup = cgroupLimitBytes();
  return cgroup > 0 && (available == 0 || cgroup < available) ? cgroup : available;
}

std::optional<size_t> parseMemorySize(const std::string& text) {
  if (text == "none") return size_t(0);
  if (text == "auto") return availableMemoryBytes();
  size_t used = 0;
  double value = 0;
  try {
    value = std::stod(text, &used);
  } catch (const std::exception&) {
    return std::nullopt;
  }
  std::string suffix = text.substr(used);
  double scale = 1;
  if (suffix.size() == 1) {
    const std::string units = "KMGT";
    size_t power = units.find(static_cast<char>(std::toupper(static_cast<unsigned char>(suffix[0]))));
    if (power == std::string::npos) return std::nullopt;
    scale = std::pow(1024.0, power + 1);
  } else if (!suffix.empty()) {
    return std::nullopt;
  }
  double bytes = value * scale;
  if (!std::isfinite(bytes) || bytes < 1 || bytes > 1e18) return std::nullopt;
  return static_cast<size_t>(bytes);
}

}  // namespace pixtrace
