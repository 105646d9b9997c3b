// The two kinds of failure every tait command distinguishes (the exit-status rule of
// docs/architecture.md).
#pragma once

#include <stdexcept>
#include <string>

namespace tait {

/// Bad usage or bad input (a scene, cache or point file at fault): exit status 2.
/// what() is one line naming the file and the field, line or frame at fault.
class InputError : public std::runtime_error {
public:
  using std::runtime_error::runtime_error;
};

/// A failure while running (I/O error on output, numerical blow-up): exit status 1.
class RunError : public std::runtime_error {
public:
  using std::runtime_error::runtime_error;
};

} // namespace tait
