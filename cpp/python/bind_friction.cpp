// Binding of the friction models (friction.hpp).
#include <nanobind/eigen/dense.h>
#include <nanobind/nanobind.h>

#include "bind.hpp"
#include "flexjoint/checks.hpp"
#include "flexjoint/friction.hpp"

using namespace nb::literals;
using namespace flexjoint;

namespace {

// f(v[i], tau_s[i]) for arrays of equal length.
template <class F>
Vec elementwise(const char* fn, const Vec& v, const Vec& tau_s, F f) {
  check_length(std::string(fn) + ": tau_s", tau_s.size(), v.size(), "one per value of v");
  Vec out(v.size());
  for (Eigen::Index i = 0; i < v.size(); ++i) out[i] = f(v[i], tau_s[i]);
  return out;
}

}  // namespace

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
  m.def(
      "lugre_static_friction",
      [](const FrictionParams& p, double v, double tau_s) {
        return lugre_steady_friction(p, v, tau_s);
      },
      "p"_a, "v"_a, "tau_s"_a,
      "Steady sliding friction of LuGre (dz/dt = 0): -(g(v, tau_s) sgn v + f_v v) [Nm].");
  m.def("static_friction", &static_friction, "p"_a, "v"_a, "tau_s"_a);
  // Vectorised forms used by flexjoint.models.Friction (the Python layer broadcasts).
  m.def(
      "friction_level",
      [](const FrictionParams& p, const Vec& v, const Vec& tau_s) {
        return elementwise("friction_level", v, tau_s,
                           [&p](double vi, double ti) { return friction_level(p, vi, ti); });
      },
      "p"_a, "v"_a, "tau_s"_a,
      "Level g(v, tau_s) = f_c + f_l |tau_s| + (f_s - f_c) exp(-(v/v_s)^2) [Nm], element-wise: "
      "the implementation of the plant, the integrators and the friction compensation.");
  m.def(
      "steady_friction",
      [](const FrictionParams& p, const Vec& v, const Vec& tau_s) {
        return elementwise("steady_friction", v, tau_s,
                           [&p](double vi, double ti) { return steady_friction(p, vi, ti); });
      },
      "p"_a, "v"_a, "tau_s"_a,
      "Steady friction torque at constant velocity v [Nm], element-wise: the LuGre Stribeck "
      "curve -(g sgn v + f_v v), or the memoryless law of the other kinds.");
}
