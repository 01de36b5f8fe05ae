// Motor-level blocks and disturbance observers (Kim & Chung, Lee & Jung): allocation-free
// stepping and basic behaviour.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <vector>

#include "flexjoint/basic_blocks.hpp"
#include "flexjoint/dob.hpp"
#include "flexjoint/motor_controllers.hpp"
#include "flexjoint/simulator.hpp"

long flexjoint_test_alloc_count();  // defined in test_alloc.cpp

using namespace flexjoint;

namespace {

DiscreteSS integrator_plus_gain(double ki_ts, double kp) {
  Eigen::MatrixXd A(1, 1);
  A(0, 0) = 1.0;
  Eigen::VectorXd B(1);
  B[0] = 1.0;
  Eigen::RowVectorXd C(1);
  C[0] = ki_ts;
  return DiscreteSS(A, B, C, kp + 0.5 * ki_ts);
}

DiscreteSS lowpass(double a) {  // (1 - a) / (z - a)
  Eigen::MatrixXd A(1, 1);
  A(0, 0) = a;
  Eigen::VectorXd B(1);
  B[0] = 1.0;
  Eigen::RowVectorXd C(1);
  C[0] = 1.0 - a;
  return DiscreteSS(A, B, C, 0.0);
}

std::unique_ptr<Simulator> planar_sim() {
  FrictionParams f;
  f.kind = FrictionKind::LuGre;
  f.f_c = 2.0;
  f.f_s = 3.0;
  f.sigma0 = 1000.0;
  f.sigma1 = 10.0;
  f.f_v = 0.5;
  std::vector<DriveParams> d(2);
  for (auto& x : d) {
    x.B = 0.5;
    x.K = 2000.0;
    x.D = 5.0;
  }
  auto plant = std::make_unique<Plant>(make_planar2(1, 1, 0.5, 0.5, 0.25, 0.25, 0.02, 0.02, 9.81),
                                       d, std::vector<FrictionParams>{f, f});
  return std::make_unique<Simulator>(std::move(plant), std::vector<SensorParams>(2), SimOptions{});
}

}  // namespace

TEST_CASE("gravity compensation, inertia reshaping, DOBs: no heap allocation per step") {
  auto link = make_planar2(1, 1, 0.5, 0.5, 0.25, 0.25, 0.02, 0.02, 9.81);
  const Vec Kc = Vec::Constant(2, 100.0), Kd = Vec::Constant(2, 10.0), K = Vec::Constant(2, 2000.0);
  // (1 - a)/(z - a), a = 0.9, then (z + 0.5)/(z + 0.2), as delta-form sections
  // {b0, b1, b2, a1, a2} (cpp/kernels/fj_sos.h)
  const std::vector<double> sections{0.0, 0.1, 0.1, 1.1, 0.1, 1.0, 2.5, 1.5, 2.2, 1.2};
  for (int variant = 0; variant < 5; ++variant) {
    auto sim = planar_sim();
    auto gc = std::make_shared<GravityCompPD>(Kc, Kd, K, *link);
    std::shared_ptr<Block> top;
    if (variant == 0) top = gc;
    if (variant == 1) top = std::make_shared<InertiaReshaping>(gc, Vec::Constant(2, 2.0));
    if (variant == 2)
      top = std::make_shared<MotorDOB>(
          gc, Vec::Constant(2, 0.5), Vec::Constant(2, 0.5),
          std::vector<DiscreteSS>{integrator_plus_gain(1.0, 50.0), integrator_plus_gain(1.0, 50.0)},
          Vec::Constant(2, 150.0), true, Vec::Constant(2, 1e-3));
    if (variant == 3)
      top =
          std::make_shared<ClassicDOB>(gc, std::vector<DiscreteSS>{lowpass(0.9), lowpass(0.9)},
                                       std::vector<DiscreteSS>{lowpass(0.9), lowpass(0.9)}, false);
    if (variant == 4)
      top = ClassicDOB::sections(gc, {sections, sections}, {sections, sections}, false);
    sim->add_block(top, 10);
    SignalTerm s;
    s.kind = TermKind::Sine;
    s.a = 0.1;
    s.f = 0.5;
    sim->set_reference(0, Signal({s}));
    sim->reset();
    for (int k = 0; k < 2000; ++k) sim->step();  // warm-up
    const long before = flexjoint_test_alloc_count();
    for (int k = 0; k < 5000; ++k) sim->step();
    const long allocs = flexjoint_test_alloc_count() - before;  // read before any doctest macro
    CHECK_MESSAGE(allocs == 0, "variant " << variant);
    CHECK(std::isfinite(sim->state()[0]));
  }
}

TEST_CASE("classic DOB: second-order sections run the state-space form's filters") {
  // the same first-order filters, (1 - a)/(z - a), as fj_dss and as one fj_sos section
  // (delta form: 0.1 (d + 1) / ((d + 1)(d + 0.1)), d = z - 1)
  const std::vector<double> section{0.0, 0.1, 0.1, 1.1, 0.1};
  auto run = [](std::shared_ptr<Block> top) {
    auto sim = planar_sim();
    sim->add_block(top, 10);
    SignalTerm s;
    s.kind = TermKind::Sine;
    s.a = 0.1;
    s.f = 0.5;
    sim->set_reference(0, Signal({s}));
    sim->reset();
    std::vector<double> u;
    for (int k = 0; k < 3000; ++k) {
      sim->step();
      u.push_back(sim->state()[0]);
    }
    return u;
  };
  const Vec Kc = Vec::Constant(2, 100.0), Kd = Vec::Constant(2, 10.0);
  auto ss = std::make_shared<ClassicDOB>(
      std::make_shared<MotorPD>(Kc, Kd), std::vector<DiscreteSS>{lowpass(0.9), lowpass(0.9)},
      std::vector<DiscreteSS>{lowpass(0.9), lowpass(0.9)}, false);
  auto sos = ClassicDOB::sections(std::make_shared<MotorPD>(Kc, Kd), {section, section},
                                  {section, section}, false);
  CHECK(ss->realization() == "ss");
  CHECK(sos->realization() == "sos");
  CHECK(sos->n() == 2);
  const auto a = run(ss), b = run(sos);
  double peak = 0.0, diff = 0.0;
  for (size_t k = 0; k < a.size(); ++k) {
    peak = std::max(peak, std::fabs(a[k]));
    diff = std::max(diff, std::fabs(a[k] - b[k]));
  }
  CHECK(peak > 1e-3);
  CHECK(diff <= 1e-12 * peak);
  CHECK_THROWS_AS(ClassicDOB::sections(std::make_shared<MotorPD>(Kc, Kd),
                                       {{0.0, 0.1, 0.0, -0.9}, section}, {section, section}, false),
                  std::invalid_argument);
}

TEST_CASE("motor DOB: nominal ZOH model is exact for a free motor") {
  // A free motor (no spring torque): u = tau_c = const through an open loop inner block,
  // C = 0: theta_n after N ticks must equal the exact solution of Bn th'' + Dn th' = u.
  auto inner = std::make_shared<CallbackBlock>(1, [](Bus& b) { b.u[0] = 2.0; });
  DiscreteSS zero = DiscreteSS::gain(0.0);
  MotorDOB dob(inner, Vec::Constant(1, 2.0), Vec::Constant(1, 0.5), {zero}, Vec::Zero(1), true,
               Vec::Zero(1));
  const double Ts = 0.01;
  dob.configure(Ts);
  Bus bus;
  bus.resize(1);
  dob.reset(bus);
  for (int k = 0; k < 100; ++k) dob.step(bus);
  const double a = 0.25, t = 1.0, u = 2.0, Dn = 0.5;
  const double w = u / Dn * (1.0 - std::exp(-a * t));
  const double th = u / Dn * (t - (1.0 - std::exp(-a * t)) / a);
  CHECK(dob.dtheta_n()[0] == doctest::Approx(w).epsilon(1e-12));
  CHECK(dob.theta_n()[0] == doctest::Approx(th).epsilon(1e-12));
}
