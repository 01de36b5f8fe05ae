// A controller run against the plant from C++ alone, as in a user's real-time program:
// the 1-DOF testbed of Kim & Chung (B = 2.3 kg m^2) with LuGre friction and a motor PD
// (K_C = 50 Nm/rad, K_D = 5 Nm s/rad) at 500 Hz, physics at 10 kHz with RK4.
#include <cmath>
#include <cstdio>

#include "flexjoint/motor_controllers.hpp"
#include "flexjoint/simulator.hpp"

using namespace flexjoint;

int main() {
  Vec J(1);
  J[0] = 1.0;
  DriveParams d;
  d.B = 2.3;
  d.K = 2e4;
  d.D = 17.0;
  FrictionParams f;
  f.kind = FrictionKind::LuGre;
  f.f_c = 1.0;
  f.f_s = 1.5;
  f.v_s = 0.05;
  f.sigma0 = 5000.0;
  f.sigma1 = 50.0;
  f.f_v = 0.5;
  auto plant = std::make_unique<Plant>(make_inertia_link(J), std::vector<DriveParams>{d},
                                       std::vector<FrictionParams>{f});
  SimOptions opt;
  opt.h = 1e-4;
  Simulator sim(std::move(plant), std::vector<SensorParams>(1), opt);
  Vec Kc(1), Kd(1);
  Kc[0] = 50.0;
  Kd[0] = 5.0;
  sim.add_block(std::make_shared<MotorPD>(Kc, Kd), 20);  // 500 Hz
  SignalTerm step;
  step.kind = TermKind::Step;
  step.a = 0.2;
  step.t0 = 0.1;
  sim.set_reference(0, Signal({step}));
  sim.reset();
  while (sim.time() < 5.0) sim.step();
  const double theta = sim.state()[2];
  std::printf("theta(5 s) = %.5f rad (set-point 0.2 rad)\n", theta);
  // The friction leaves a small position error, never more than f_s / K_C.
  const bool ok = std::isfinite(theta) && std::fabs(theta - 0.2) < f.f_s / Kc[0] + 1e-3;
  std::printf("%s\n", ok ? "ok" : "FAILED");
  return ok ? 0 : 1;
}
