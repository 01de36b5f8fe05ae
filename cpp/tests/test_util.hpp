// Small helpers shared by the C++ unit tests.
#pragma once

#include <stdexcept>
#include <string>

namespace flexjoint_test {

// The message of the std::invalid_argument that f() throws ("" when none).
template <class F>
std::string error_of(F f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

inline bool contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

}  // namespace flexjoint_test
