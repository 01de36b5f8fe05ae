// Argument checks shared by the core's constructors and the Python binding: one wording
// for every size error ("<where>: <what> has 3 values, expected 7 (one per joint)").
// Each throws std::invalid_argument (ValueError in Python).
#pragma once
#include <Eigen/Core>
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
