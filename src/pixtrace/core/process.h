// Running an external program (ffmpeg and the like) without a shell, capturing what it prints.
#pragma once

#include <string>
#include <vector>

namespace pixtrace {

/// What a finished program returned and printed.
struct ProgramResult {
  int exitCode = -1;   ///< -1 when it was killed by a signal.
  std::string output;  ///< stdout and stderr together.
};

/// True when `program` is found on PATH (or is an executable path).
bool programAvailable(const std::string& program);

/// Runs argv[0] (looked up on PATH) with the arguments argv[1..], no shell involved, and waits for
/// it. Throws Error("<argv[0]>: not found on PATH ...") when it cannot be started.
ProgramResult runProgram(const std::vector<std::string>& argv);

/// The last non-empty line of a program's output (for one-line error messages).
std::string lastLine(const std::string& output);

}  // namespace pixtrace
