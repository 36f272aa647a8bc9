#pragma once
/// @file Error.h
/// @brief The exception every user-facing failure is reported with.
///
/// Messages always name the file (or argument) at fault and the problem, so the CLI can print them
/// verbatim and exit non-zero.

#include <stdexcept>
#include <string>

namespace vdbpaint {

/// Bad input: a missing folder, an unreadable or damaged file, an invalid argument.
class InputError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

/// One frame of a sequence could not be used (unreadable image, wrong size, non-finite pose).
/// Fusion skips it with a warning, or stops with `--strict`.
class FrameError : public InputError {
public:
    using InputError::InputError;
};

} // namespace vdbpaint
