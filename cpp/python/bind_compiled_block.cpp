// Binding of CompiledBlock (compiled_block.hpp): a generated C controller loaded from a
// shared object and run by the simulator through function pointers.
#include <nanobind/nanobind.h>
#include <nanobind/stl/shared_ptr.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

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
}
