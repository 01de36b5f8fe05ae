// Binding of CompiledBlock (compiled_block.hpp): a generated C controller loaded from a
// shared object and run by the simulator through function pointers.
#include <nanobind/nanobind.h>
#include <nanobind/stl/shared_ptr.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include <stdexcept>

#include "bind.hpp"
#include "flexjoint/compiled_block.hpp"

using namespace nb::literals;
using namespace flexjoint;

void bind_compiled_block(nb::module_& m) {
  nb::class_<CompiledBlock, Block>(m, "CompiledBlock")
      .def(
          "__init__",
          [](CompiledBlock* self, const std::string& library, const std::string& prefix, int n,
             const std::vector<std::string>& reads) {
            Channels r = 0;
            for (const auto& name : reads) r |= channel_from_name(name);
            new (self) CompiledBlock(library, prefix, n, r);
          },
          "library"_a, "prefix"_a, "n"_a, "reads"_a = std::vector<std::string>{},
          "Load the P_sim_* functions of `prefix` from the shared object `library`; `reads`: "
          "set-point channels (e.g. 'tau_d') it needs from a block before it.")
      .def_prop_ro("period", &CompiledBlock::period, "The controller's sampling period [s].")
      .def_prop_ro("state_size", &CompiledBlock::state_size,
                   "Bytes reserved for the controller's state struct.")
      .def_prop_ro("prefix", &CompiledBlock::prefix)
      .def_static("bus_size", &CompiledBlock::bus_size, "n"_a,
                  "Length of the flat bus the P_sim_* functions read: 2 + 14 n.");
  m.def(
      "bus_layout",
      [](int n) {
        if (n < 1) throw std::invalid_argument("bus_layout: n must be >= 1");
        nb::dict out;
        out["t"] = 0;
        for (int k = 0; k < kBusFieldCount; ++k) {
          out[kBusFields[static_cast<std::size_t>(k)]] = CompiledBlock::field_offset(k, n);
        }
        out["has_setpoint"] = CompiledBlock::setpoint_flag_index(n);
        out["size"] = CompiledBlock::bus_size(n);
        return out;
      },
      "n"_a,
      "The flat bus of the P_sim_* functions for n joints, as the core packs it: the index "
      "of 't', of joint 0 of each per-joint field (in bus order; joint i at +i), of "
      "'has_setpoint', and the 'size'.");
}
