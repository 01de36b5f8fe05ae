// Binding of the Le-Tien & Albu-Schaeffer blocks (cascade.hpp).  Readable validation
// happens in flexjoint.sim.controllers.cascade; the checks here are a safety net.
#include <nanobind/eigen/dense.h>
#include <nanobind/nanobind.h>
#include <nanobind/stl/shared_ptr.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include <chrono>

#include "flexjoint/cascade.hpp"

namespace nb = nanobind;
using namespace nb::literals;
using namespace flexjoint;

void bind_cascade(nb::module_& m) {
  nb::class_<FrictionCompensator>(m, "FrictionCompensator")
      .def_prop_ro("kind", &FrictionCompensator::kind)
      .def_prop_ro("n", &FrictionCompensator::n);
  nb::class_<LuGreCompensator, FrictionCompensator>(m, "LuGreCompensator")
      .def(nb::init<std::vector<FrictionParams>>(), "params"_a,
           "Model-based LuGre compensation with its own bristle state.");
  nb::class_<FrictionObserver, FrictionCompensator>(m, "FrictionObserver")
      .def(nb::init<const Vec&, const Vec&>(), "Bn"_a, "L"_a,
           "Motor-side friction observer: d tau_f_hat/dt = L (tau_f - tau_f_hat).");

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

  nb::class_<MotorPID, Block>(m, "MotorPID")
      .def(nb::init<const Vec&, const Vec&, const Vec&, bool, int,
                    std::shared_ptr<FrictionCompensator>>(),
           "KP"_a, "KI"_a, "KD"_a, "torque_feedforward"_a, "hold_ticks"_a, "friction"_a.none(),
           "u = tau_ff + KP e + KI int e + KD de - tau_f_hat, e = theta_d - theta.");

  m.def(
      "time_block_step",
      [](Block& block, const Vec& theta, const Vec& tau_s, long calls, bool with_setpoint) {
        // Wall time [s] of each of `calls` step() calls on a synthetic bus (benchmarks).
        const int n = block.n();
        if (theta.size() != n || tau_s.size() != n)
          throw std::invalid_argument("time_block_step: theta and tau_s need n values");
        Bus bus;
        bus.resize(n);
        bus.y.theta = theta;
        bus.y.tau_s = tau_s;
        bus.has_motor_setpoint = with_setpoint;
        if (!(block.Ts() > 0.0)) block.configure(1.0 / 3000.0);
        block.reset(bus);
        std::vector<double> t(static_cast<std::size_t>(calls));
        {
          nb::gil_scoped_release r;
          for (long k = 0; k < calls; ++k) {
            bus.y.dtheta[0] = 1e-3 * static_cast<double>(k % 7);
            const auto t0 = std::chrono::steady_clock::now();
            block.step(bus);
            const auto t1 = std::chrono::steady_clock::now();
            t[static_cast<std::size_t>(k)] = std::chrono::duration<double>(t1 - t0).count();
          }
        }
        return t;
      },
      "block"_a, "theta"_a, "tau_s"_a, "calls"_a, "with_setpoint"_a = true,
      "Wall time [s] of each step() of a block on a synthetic bus (for benchmarks).");
}
