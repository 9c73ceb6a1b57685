#include "cli_common.h"

#include <cstdio>
#include <thread>

#include <tbb/global_control.h>

#include "pixtrace/core/error.h"
#include "pixtrace/core/files.h"
#include "pixtrace/core/image.h"

namespace pixtrace::cli {

void addCommonOptions(CLI::App* command, CommonOptions& options) {
  command->add_flag("-q,--quiet", options.quiet, "Print nothing but errors and the final summary");
  command->add_option("--threads", options.threads, "Worker threads (0 = all cores)")->check(CLI::NonNegativeNumber);
}

void addForceFlag(CLI::App* command, bool& force) { command->add_flag("--force", force, sequence_help::kForce); }

void writeJsonSummary(const std::string& path, const std::string& json) {
  if (path == "-") std::fputs(json.c_str(), stdout);
  else writeFileAtomically(path, json);
}

ThreadScope::ThreadScope(const CommonOptions& options) {
  setExrThreads(options.threads > 0 ? options.threads : static_cast<int>(std::thread::hardware_concurrency()));
  if (options.threads > 0)
    control = new tbb::global_control(tbb::global_control::max_allowed_parallelism, options.threads);
}

ThreadScope::~ThreadScope() { delete static_cast<tbb::global_control*>(control); }

FrameRange parseFrameRange(const std::string& text, FrameRange fallback, int limit) {
  FrameRange r = fallback;
  if (!text.empty()) {
    size_t colon = text.find(':');
    try {
      size_t used = 0;
      if (colon == std::string::npos) {
        r.begin = std::stoi(text, &used);
        if (used != text.size()) throw std::invalid_argument(text);
        r.end = r.begin + 1;
      } else {
        std::string a = text.substr(0, colon), b = text.substr(colon + 1);
        r.begin = std::stoi(a, &used);
        if (used != a.size()) throw std::invalid_argument(text);
        r.end = std::stoi(b, &used);
        if (used != b.size()) throw std::invalid_argument(text);
      }
    } catch (const std::exception&) {
      throw Error("--frames '" + text + "': expected A:B (half-open, frames A to B-1)");
    }
  }
  // A default range may start below 0 (a sequence's handles); one the user types may not.
  if ((!text.empty() && r.begin < 0) || r.end <= r.begin)
    throw Error("--frames '" + text + "': empty or negative range [" + std::to_string(r.begin) + ", " +
                std::to_string(r.end) + ")");
  if (limit >= 0 && r.end > limit)
    throw Error("--frames '" + text + "': out of range, only frames 0:" + std::to_string(limit) + " exist");
  return r;
}

}  // namespace pixtrace::cli
