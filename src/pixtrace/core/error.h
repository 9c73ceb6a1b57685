// The one exception type pixtrace throws; the CLI turns it into a single error line.
#pragma once

#include <stdexcept>
#include <string>

namespace pixtrace {

/// An error with a message that already names the file (if any) and what is wrong.
class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message) : std::runtime_error(message) {}
  /// "file: what", the form every input error takes.
  Error(const std::string& file, const std::string& what) : std::runtime_error(file + ": " + what) {}
};

}  // namespace pixtrace
