// The Le-Tien & Albu-Schaeffer joint testbed (Table I: J = 0.6322 kg m^2, K = 7743 Nm/rad,
// link inertia 0.3405 kg m^2, LuGre of joint 1 from Table II) under the cascaded controller
// with position integrators and a friction observer, from C++ alone: outer loop 1 kHz,
// inner loop 3 kHz, physics at 12 kHz; a quintic point-to-point move of 0.5 rad in 1 s.
// Returns 0 only if the final motor-position error is below 1e-4 rad and the tracking
// error stayed below 5e-3 rad.
#include <cmath>
#include <cstdio>

#include "flexjoint/cascade.hpp"
#include "flexjoint/simulator.hpp"

using namespace flexjoint;

int main() {
  const double J = 0.6322, K = 7743.0, M = 0.3405;
  FrictionParams f;
  f.kind = FrictionKind::LuGre;
  f.f_c = f.f_s = 2.451;
  f.f_l = 0.1263;
  f.f_v = 9.2123;
  f.sigma0 = 278.8535;
  f.sigma1 = 28.29;
  DriveParams d;
  d.B = J;
  d.K = K;
  auto plant = std::make_unique<Plant>(make_inertia_link(Vec::Constant(1, M)),
                                       std::vector<DriveParams>{d}, std::vector<FrictionParams>{f});
  SimOptions o;
  o.h = 1.0 / 12000.0;
  Simulator sim(std::move(plant), std::vector<SensorParams>(1), o);
  const Vec one = Vec::Ones(1);
  // Gains: pole placement (flexjoint.design.cascade_gains.place_cascade_poles) for
  // p = 5 rad/s, w1 = 95.40 rad/s, xi1 = 0.76, w2 = 179.57 rad/s, xi2 = 0.61 with
  // K_q = 5 Nm s/rad, Lambda = 5 1/s.
  const double KP = 8957.4116, KI = 40658.219, KD = 168.31457, KT = 1.5369421, KS = 0.0067893567;
  CascadeOuterOptions oo;
  oo.diff_cutoff_hz = 200.0;
  sim.add_block(std::make_shared<CascadeOuter>(make_inertia_link(Vec::Constant(1, M)), K * one,
                                               5.0 * one, 5.0 * one, oo),
                12);
  StateFeedbackOptions so;
  so.hold_ticks = 3;
  sim.add_block(std::make_shared<CascadeInner>(
                    J * one, KP * one, KI * one, KD * one, KT * one, KS * one, so,
                    std::make_shared<FrictionObserver>(J * one, 2 * M_PI * 20 * one)),
                4);
  SignalTerm s;
  s.kind = TermKind::Quintic;
  s.a = 0.5;
  s.t0 = 0.0;
  s.t1 = 1.0;
  sim.set_reference(0, Signal({s}));
  SimLog log = sim.run(2.0);
  if (log.diverged) {
    std::printf("diverged at t = %g: %s\n", log.t_diverged, log.diverged_state.c_str());
    return 1;
  }
  double peak = 0.0;
  for (int k = 0; k < log.samples; ++k)
    peak = std::fmax(peak, std::fabs(log.theta[k] - log.q_d[k]));
  const double final_err = std::fabs(log.q[log.samples - 1] - 0.5);
  std::printf("cascade_joint: peak |theta - q_d| = %.3e rad, final |q - q_d| = %.3e rad\n", peak,
              final_err);
  return (final_err < 1e-4 && peak < 5e-3) ? 0 : 1;
}
