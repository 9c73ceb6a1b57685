// What every pixtrace fuzz target shares: a scratch file per process, and the rule that a
// pixtrace::Error is a clean rejection while any other exception is a finding.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>

namespace pixtrace::fuzz {

/// Writes the fuzzer's bytes to a file of this process named with `extension` and returns its path.
std::string writeScratchFile(const uint8_t* data, size_t size, const std::string& extension);

/// Runs `read`; returns normally when it succeeds or throws pixtrace::Error, and aborts
/// (a libFuzzer finding) on any other exception, printing what it was.
void expectCleanOutcome(const std::function<void()>& read);

}  // namespace pixtrace::fuzz
