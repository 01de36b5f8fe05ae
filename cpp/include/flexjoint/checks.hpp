// Argument checks shared by the core's constructors and the Python binding: one wording
// for every size error ("<where>: <what> has 3 values, expected 7 (one per joint)").
// Each throws std::invalid_argument (ValueError in Python).
#pragma once
#include <Eigen/Core>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <stdexcept>
#include <string>

#include "flexjoint/block.hpp"

namespace flexjoint {

// Throws unless `got` == `expected`: "<what> has <got> values, expected <expected>
// (<meaning>)"; the parenthesis is left out when `meaning` is empty.
inline void check_length(const std::string& what, Eigen::Index got, Eigen::Index expected,
                         const char* meaning = "one per joint") {
  if (got == expected) return;
  std::string msg = what + " has " + std::to_string(got) + " value" + (got == 1 ? "" : "s") +
                    ", expected " + std::to_string(expected);
  if (meaning && *meaning) msg += std::string(" (") + meaning + ")";
  throw std::invalid_argument(msg);
}

// A number as the messages show it: shortest round-trip form, "inf", "nan".
inline std::string fmt_number(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", x);
  // the shortest of %.15g, %.16g, %.17g that reads back as x
  for (int p = 15; p < 17; ++p) {
    char b[32];
    std::snprintf(b, sizeof b, "%.*g", p, x);
    if (std::strtod(b, nullptr) == x) return b;
  }
  return buf;
}

// Scalar parameter checks of the core's entry points; each throws std::invalid_argument
// "<name>: got <value>, expected <what> [<unit>]" (the wording of flexjoint.ParameterError).
[[noreturn]] inline void bad_parameter(const std::string& name, double got, const char* expected,
                                       const char* unit = "") {
  std::string msg = name + ": got " + fmt_number(got) + ", expected " + expected;
  if (unit && *unit) msg += std::string(" [") + unit + "]";
  throw std::invalid_argument(msg);
}
// finite and > 0
inline void check_positive(const std::string& name, double v, const char* unit = "") {
  if (!(v > 0.0) || !std::isfinite(v)) bad_parameter(name, v, "a finite positive number", unit);
}
// finite and >= 0
inline void check_nonnegative(const std::string& name, double v, const char* unit = "") {
  if (!(v >= 0.0) || !std::isfinite(v))
    bad_parameter(name, v, "a finite non-negative number", unit);
}
inline void check_finite(const std::string& name, double v, const char* unit = "") {
  if (!std::isfinite(v)) bad_parameter(name, v, "a finite number", unit);
}

// A per-joint vector argument of a constructor.
inline void check_size(const Vec& v, int n, const char* what) { check_length(what, v.size(), n); }

// A block wrapped by another one (DOB, inertia reshaping): not null, built for n joints.
inline std::shared_ptr<Block> check_wrapped(std::shared_ptr<Block> b, int n, const char* what) {
  if (!b) throw std::invalid_argument(std::string(what) + ": null block");
  if (b->n() != n)
    throw std::invalid_argument(std::string(what) + ": wrapped block '" + b->kind() + "' has " +
                                std::to_string(b->n()) + " joints, expected " + std::to_string(n));
  return b;
}

}  // namespace flexjoint
