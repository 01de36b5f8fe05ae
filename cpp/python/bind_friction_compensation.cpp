// Binding of the friction compensation of the motor-level blocks
// (friction_compensation.hpp).
#include <nanobind/eigen/dense.h>
#include <nanobind/nanobind.h>
#include <nanobind/stl/shared_ptr.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include "bind.hpp"
#include "flexjoint/friction_compensation.hpp"

using namespace nb::literals;
using namespace flexjoint;

void bind_friction_compensation(nb::module_& m) {
  nb::class_<FrictionCompensator>(m, "FrictionCompensator")
      .def_prop_ro("kind", &FrictionCompensator::kind)
      .def_prop_ro("n", &FrictionCompensator::n);
  nb::class_<LuGreCompensator, FrictionCompensator>(m, "LuGreCompensator")
      .def(nb::init<std::vector<FrictionParams>>(), "params"_a,
           "Model-based LuGre compensation with its own bristle state.");
  nb::class_<FrictionObserver, FrictionCompensator>(m, "FrictionObserver")
      .def(nb::init<const Vec&, const Vec&>(), "Bn"_a, "L"_a,
           "Motor-side friction observer: d tau_f_hat/dt = L (tau_f - tau_f_hat).");
}
