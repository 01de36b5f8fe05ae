// Binding of the design-document reader (design_json.hpp): the filters C++ reads from a
// design document, so that a test compares them with the ones Python builds from the same
// document (tests/design/test_document_cpp.py).
#include <nanobind/nanobind.h>
#include <nanobind/stl/string.h>

#include "bind.hpp"
#include "flexjoint/design_json.hpp"

using namespace nb::literals;
using namespace flexjoint;

void bind_design_json(nb::module_& m) {
  m.def(
      "discrete_ss_from_json",
      [](const std::string& text_or_path, const std::string& field) {
        return discrete_ss_from_json(text_or_path, field);
      },
      "text_or_path"_a, "field"_a,
      "The discrete filter at the dotted path `field` (e.g. \"ss.q\") of a design document "
      "(its JSON text or the path of its file), as the C++ reader builds it; ValueError "
      "naming the field otherwise.");
  m.def(
      "design_ts",
      [](const std::string& text_or_path) {
        return design_ts(load_json(text_or_path), json_source(text_or_path));
      },
      "text_or_path"_a, "The sampling period \"ts\" [s] of a design document.");
}
