// Binding of the Le-Tien & Albu-Schaeffer cascade (cascade.hpp).  Readable validation
// happens in flexjoint.sim.controllers.cascade; the checks here are a safety net.
#include <nanobind/eigen/dense.h>
#include <nanobind/nanobind.h>
#include <nanobind/stl/shared_ptr.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include "bind.hpp"
#include "flexjoint/cascade.hpp"

using namespace nb::literals;
using namespace flexjoint;

void bind_cascade(nb::module_& m) {
  nb::class_<CascadeOuter, Block>(m, "CascadeOuter")
      .def(
          "__init__",
          [](CascadeOuter* self, const LinkModel& model, const Vec& K, const Vec& Kq,
             const Vec& Lambda, double diff_cutoff_hz, bool link_from_torque, bool setpoint,
             const std::string& derivatives) {
            CascadeOuterOptions o;
            if (derivatives == "model")
              o.derivatives = TorqueDerivatives::Model;
            else if (derivatives == "difference")
              o.derivatives = TorqueDerivatives::Difference;
            else
              throw std::invalid_argument(
                  "cascade outer: derivatives must be 'model' or "
                  "'difference', got '" +
                  derivatives + "'");
            o.diff_cutoff_hz = diff_cutoff_hz;
            o.link_from_torque = link_from_torque;
            o.setpoint = setpoint;
            new (self) CascadeOuter(model.clone(), K, Kq, Lambda, o);
          },
          "model"_a, "K"_a, "Kq"_a, "Lambda"_a, "diff_cutoff_hz"_a, "link_from_torque"_a,
          "setpoint"_a, "derivatives"_a = "model",
          "tau_d = M ddq_r + C dq_r + g + Kq (de_q + Lambda e_q), theta_d = q_d + K^-1 tau_d.");

  nb::class_<CascadeInner, Block>(m, "CascadeInner")
      .def(
          "__init__",
          [](CascadeInner* self, const Vec& J, const Vec& KP, const Vec& KI, const Vec& KD,
             const Vec& KT, const Vec& KS, bool tracking, bool integrators, int hold_ticks,
             bool extrapolate, std::shared_ptr<FrictionCompensator> friction) {
            StateFeedbackOptions o;
            o.tracking = tracking;
            o.integrators = integrators;
            o.hold_ticks = hold_ticks;
            o.extrapolate = extrapolate;
            new (self) CascadeInner(J, KP, KI, KD, KT, KS, o, std::move(friction));
          },
          "J"_a, "KP"_a, "KI"_a, "KD"_a, "KT"_a, "KS"_a, "tracking"_a, "integrators"_a,
          "hold_ticks"_a, "extrapolate"_a, "friction"_a.none(),
          "u = J ddtheta_d + tau_d + KP e + KD de + KI int e + KT e_tau + KS de_tau - tau_f_hat.")
      .def_prop_ro("integrator_state",
                   [](const CascadeInner& b) { return Vec(b.integrator_state()); });
}
