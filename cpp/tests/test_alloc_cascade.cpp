// The cascade (outer computed-torque loop on a closed-form 2-DOF arm, inner state feedback
// with integrators, LuGre compensation or friction observer) and the motor PID must not
// allocate per physics step once warmed up.
#include <doctest/doctest.h>

#include "flexjoint/cascade.hpp"
#include "flexjoint/motor_controllers.hpp"
#include "flexjoint/simulator.hpp"

long flexjoint_test_alloc_count();

using namespace flexjoint;

namespace {

Simulator make_arm_sim(std::vector<FrictionParams> fr) {
  std::vector<DriveParams> d(2);
  for (auto& di : d) {
    di.B = 0.6;
    di.K = 7743.0;
  }
  std::vector<SensorParams> sp(2);
  sp[1].exact_velocity = false;
  auto plant =
      std::make_unique<Plant>(make_planar2(1, 1, 0.5, 0.5, 0.25, 0.25, 0.02, 0.02, 9.81), d, fr);
  SimOptions o;
  o.h = 1.0 / 12000.0;
  return Simulator(std::move(plant), sp, o);
}

}  // namespace

TEST_CASE("cascade outer + inner + friction compensation: no allocation per step") {
  FrictionParams f;
  f.kind = FrictionKind::LuGre;
  f.f_c = 2.451;
  f.f_s = 2.451;
  f.f_l = 0.1263;
  f.f_v = 9.2123;
  f.sigma0 = 278.8535;
  f.sigma1 = 28.29;
  const Vec one = Vec::Ones(2);
  for (int variant = 0; variant < 3; ++variant) {
    Simulator sim = make_arm_sim({f, f});
    CascadeOuterOptions oo;
    oo.diff_cutoff_hz = 100.0;
    sim.add_block(
        std::make_shared<CascadeOuter>(make_planar2(1, 1, 0.5, 0.5, 0.25, 0.25, 0.02, 0.02, 9.81),
                                       7743.0 * one, 5.0 * one, 2.0 * one, oo),
        12);
    std::shared_ptr<FrictionCompensator> comp;
    if (variant == 0) comp = std::make_shared<FrictionObserver>(0.6 * one, 120.0 * one);
    if (variant == 1) comp = std::make_shared<LuGreCompensator>(std::vector<FrictionParams>{f, f});
    if (variant < 2) {
      StateFeedbackOptions so;
      so.hold_ticks = 3;
      sim.add_block(std::make_shared<CascadeInner>(0.6 * one, 8000 * one, 4000 * one, 150 * one,
                                                   1.5 * one, 0.006 * one, so, comp),
                    4);
    } else {
      sim.add_block(
          std::make_shared<MotorPID>(2000 * one, 500 * one, 40 * one, true, 3,
                                     std::make_shared<FrictionObserver>(0.6 * one, 120.0 * one)),
          4);
    }
    SignalTerm s;
    s.kind = TermKind::Sine;
    s.a = 0.1;
    s.f = 0.5;
    sim.set_reference(0, Signal({s}));
    sim.set_reference(1, Signal({s}));
    sim.reset();
    for (int k = 0; k < 120; ++k) sim.step();  // warm-up
    const long before = flexjoint_test_alloc_count();
    for (int k = 0; k < 12000; ++k) sim.step();
    CHECK(flexjoint_test_alloc_count() - before == 0);
    CHECK(std::isfinite(sim.state()[0]));
    // bounded (these hand-picked gains are not designed for the light 2-link arm)
    CHECK(std::abs(sim.state()[0] - 0.1 * std::sin(2 * M_PI * 0.5 * sim.time())) < 0.5);
  }
}

TEST_CASE("friction observer converges to a constant motor-side torque") {
  // pure motor B = 0.6 with a stiff spring to a fixed... here: 1 joint, constant friction-like
  // load tau_ext_m, observer must estimate it (d/dt r = L (tau_f - r)).
  std::vector<DriveParams> d(1);
  d[0].B = 0.6;
  d[0].K = 7743.0;
  auto plant = std::make_unique<Plant>(make_inertia_link(Vec::Constant(1, 0.34)), d,
                                       std::vector<FrictionParams>(1));
  SimOptions o;
  o.h = 1.0 / 12000.0;
  Simulator sim(std::move(plant), std::vector<SensorParams>(1), o);
  const Vec one = Vec::Ones(1);
  auto obs = std::make_shared<FrictionObserver>(0.6 * one, 100.0 * one);
  StateFeedbackOptions so;
  sim.add_block(std::make_shared<CascadeInner>(0.6 * one, 8000 * one, 0 * one, 150 * one, 1.5 * one,
                                               0.006 * one, so, obs),
                4);
  SignalTerm c;
  c.kind = TermKind::Constant;
  c.a = -3.0;
  sim.set_external_torque(0, true, Signal({c}));
  SimLog log = sim.run(0.5);
  REQUIRE(!log.diverged);
  // block signal 3 = tau_f_hat; the observer sees the external motor torque as friction
  const auto& fhat = log.block_values[3];
  CHECK(fhat.back() == doctest::Approx(-3.0).epsilon(1e-3));
  // and the motor returns to the set-point (the disturbance is compensated)
  CHECK(std::abs(log.theta.back()) < 1e-5);
}
