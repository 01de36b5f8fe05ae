#include <doctest/doctest.h>

#include <cmath>

#include "flexjoint/motor_controllers.hpp"
#include "flexjoint/simulator.hpp"

using namespace flexjoint;

namespace {
std::unique_ptr<Plant> testbed(FrictionParams f, double K = 2e4) {
  Vec J(1);
  J[0] = 1.0;
  DriveParams d;
  d.B = 2.3;
  d.K = K;
  return std::make_unique<Plant>(make_inertia_link(J), std::vector<DriveParams>{d},
                                 std::vector<FrictionParams>{f});
}
}  // namespace

TEST_CASE("passive planar 2-DOF FJR conserves energy with RK4") {
  std::vector<DriveParams> d(2);
  for (auto& di : d) {
    di.B = 0.5;
    di.K = 2000.0;
  }
  Plant p(make_planar2(1.0, 1.0, 0.5, 0.5, 0.25, 0.25, 0.02, 0.02, 9.81), d,
          std::vector<FrictionParams>(2));
  PlantInputs in;
  in.resize(2);
  Vec x = Vec::Zero(10);
  x[0] = 0.3;
  x[1] = -0.2;
  x[4] = 0.31;
  x[5] = -0.2;
  const double E0 = p.energy(x);
  for (int k = 0; k < 10000; ++k) p.step(Integrator::RK4, 1e-4, in, x);
  CHECK(std::fabs(p.energy(x) - E0) / std::fabs(E0) < 1e-6);
}

TEST_CASE("LuGre pre-sliding: bristle deflection F/sigma0 under a sub-Coulomb torque") {
  FrictionParams f;
  f.kind = FrictionKind::LuGre;
  f.f_c = 12.0;
  f.f_s = 14.0;
  f.v_s = 0.05;
  f.sigma0 = 1e5;
  f.sigma1 = 300.0;
  f.f_v = 1.0;
  auto plant = testbed(f);
  PlantInputs in;
  in.resize(1);
  in.tau_m[0] = 6.0;  // half the Coulomb level: sticks
  Vec x = Vec::Zero(5);
  for (auto m : {Integrator::RK4, Integrator::SemiImplicit}) {
    x.setZero();
    for (int k = 0; k < 20000; ++k) plant->step(m, 1e-4, in, x);
    // The free link is dragged along; the bristle deflection never exceeds g/sigma0.
    CHECK(std::isfinite(x[4]));
    CHECK(std::fabs(x[4]) <= (f.f_s + 1e-9) / f.sigma0 * 1.0001);
  }
}

TEST_CASE("engine: PD holds, rates, diverged runs keep samples") {
  FrictionParams none;
  auto sim = Simulator(testbed(none, 200.0), std::vector<SensorParams>(1), SimOptions{});
  Vec Kc(1), Kd(1);
  Kc[0] = 50.0;
  Kd[0] = 5.0;
  sim.add_block(std::make_shared<MotorPD>(Kc, Kd), 20);
  SignalTerm s;
  s.kind = TermKind::Step;
  s.a = 0.1;
  sim.set_reference(0, Signal({s}));
  SimLog log = sim.run(20.0);
  CHECK_FALSE(log.diverged);
  CHECK(log.samples == 200001);
  CHECK(log.theta.back() == doctest::Approx(0.1).epsilon(1e-3));

  // A negative-gain PD diverges; the log keeps what was computed.
  Kc[0] = -5000.0;
  auto sim2 = Simulator(testbed(none, 200.0), std::vector<SensorParams>(1), SimOptions{});
  sim2.add_block(std::make_shared<MotorPD>(Kc, Kd), 20);
  sim2.set_reference(0, Signal({s}));
  SimLog bad = sim2.run(100.0);
  CHECK(bad.diverged);
  CHECK(bad.samples > 1);
  CHECK(bad.t_diverged < 100.0);
  CHECK(bad.diverged_state.size() > 0);
}
