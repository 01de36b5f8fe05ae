// Binding of the motor-level controllers (motor_controllers.hpp).  Validation with readable
// messages happens in flexjoint.sim; the checks here are a safety net.
#include <nanobind/eigen/dense.h>
#include <nanobind/nanobind.h>
#include <nanobind/stl/shared_ptr.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include "bind.hpp"
#include "flexjoint/motor_controllers.hpp"

using namespace nb::literals;
using namespace flexjoint;

void bind_motor_controllers(nb::module_& m) {
  nb::class_<MotorPD, Block>(m, "MotorPD")
      .def(nb::init<const Vec&, const Vec&, bool>(), "Kc"_a, "Kd"_a,
           "use_setpoint_velocity"_a = false);
  nb::class_<GravityCompPD, Block>(m, "GravityCompPD")
      .def(nb::init<const Vec&, const Vec&, const Vec&, const LinkModel&>(), "Kc"_a, "Kd"_a, "K"_a,
           "model"_a,
           "tau_m = -Kc (theta - theta_d) - Kd dtheta + g(q_d), theta_d = q_d + K^-1 g(q_d).");
  nb::class_<InertiaReshaping, Block>(m, "InertiaReshaping")
      .def(nb::init<std::shared_ptr<Block>, const Vec&>(), "inner"_a, "r"_a,
           "tau_m = r tau_c + (1 - r) tau_s, r = B / B_theta.")
      .def_prop_ro("inner", &InertiaReshaping::inner);
  nb::class_<MotorPID, Block>(m, "MotorPID")
      .def(nb::init<const Vec&, const Vec&, const Vec&, bool, int,
                    std::shared_ptr<FrictionCompensator>>(),
           "KP"_a, "KI"_a, "KD"_a, "torque_feedforward"_a, "hold_ticks"_a, "friction"_a.none(),
           "u = tau_ff + KP e + KI int e + KD de - tau_f_hat, e = theta_d - theta.");
}
