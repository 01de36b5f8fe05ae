// Binding of the friction models (friction.hpp).
#include <nanobind/nanobind.h>

#include "bind.hpp"
#include "flexjoint/friction.hpp"

using namespace nb::literals;
using namespace flexjoint;

void bind_friction(nb::module_& m) {
  nb::enum_<FrictionKind>(m, "FrictionKind")
      .value("none", FrictionKind::None)
      .value("viscous", FrictionKind::Viscous)
      .value("coulomb", FrictionKind::Coulomb)
      .value("stribeck", FrictionKind::Stribeck)
      .value("lugre", FrictionKind::LuGre);
  nb::class_<FrictionParams>(m, "FrictionParams")
      .def(nb::init<>())
      .def_rw("kind", &FrictionParams::kind)
      .def_rw("f_v", &FrictionParams::f_v)
      .def_rw("f_c", &FrictionParams::f_c)
      .def_rw("f_s", &FrictionParams::f_s)
      .def_rw("v_s", &FrictionParams::v_s)
      .def_rw("f_l", &FrictionParams::f_l)
      .def_rw("sigma0", &FrictionParams::sigma0)
      .def_rw("sigma1", &FrictionParams::sigma1)
      .def_rw("v_eps", &FrictionParams::v_eps);
  m.def("lugre_static_friction", [](const FrictionParams& p, double v, double tau_s) {
    // Steady sliding friction of LuGre (dz/dt = 0): -(g(v) sgn v + f_v v).
    const double g = friction_level(p, v, tau_s);
    return -(g * (v > 0 ? 1.0 : (v < 0 ? -1.0 : 0.0)) + p.f_v * v);
  });
  m.def("static_friction", &static_friction, "p"_a, "v"_a, "tau_s"_a);
}
