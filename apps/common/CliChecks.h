#pragma once
// CLI11 validators for numbers: they refuse nan and inf (CLI11's own ranges let nan through) and
// print their bounds readably ("must be > 0", "must be in 1..64"), not as 17976931348623157...
#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <cmath>
#include <limits>
#include <string>

namespace vdbpaint::cli {

namespace internal {

/// A validator accepting a finite number x with lo <= x <= hi (or lo < x when @a open).
inline CLI::Validator finiteBetween(double lo, double hi, bool open, std::string description)
{
    return CLI::Validator(
        [lo, hi, open, description](std::string& text) -> std::string {
            double x = 0.0;
            size_t used = 0;
            try {
                x = std::stod(text, &used);
            } catch (const std::exception&) {
                used = 0;
            }
            if (used == 0 || used != text.size()) return fmt::format("'{}' is not a number", text);
            if (!std::isfinite(x)) return fmt::format("must be a finite number, got '{}'", text);
            if (x < lo || x > hi || (open && x == lo)) return fmt::format("must be {}, got {}", description, text);
            return {};
        },
        description);
}

} // namespace internal

/// A finite number > 0.
inline CLI::Validator positive() { return internal::finiteBetween(0.0, std::numeric_limits<double>::max(), true, "> 0"); }
/// A finite number >= 0.
inline CLI::Validator nonNegative() { return internal::finiteBetween(0.0, std::numeric_limits<double>::max(), false, ">= 0"); }
/// Any finite number.
inline CLI::Validator finite() { return internal::finiteBetween(-std::numeric_limits<double>::max(), std::numeric_limits<double>::max(), false, "finite"); }
/// A finite number in [lo, hi].
inline CLI::Validator between(double lo, double hi) { return internal::finiteBetween(lo, hi, false, fmt::format("in {}..{}", lo, hi)); }

} // namespace vdbpaint::cli
