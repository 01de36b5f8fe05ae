// Logged signals come from one declaration per block (Block::visit_log): the names and the
// values written by log() always agree in number and order, wrapped blocks are prefixed
// by their kind, and writing the values allocates nothing.
#include <doctest/doctest.h>

#include <cmath>
#include <string>
#include <vector>

#include "flexjoint/basic_blocks.hpp"
#include "flexjoint/cascade.hpp"
#include "flexjoint/dob.hpp"
#include "flexjoint/motor_controllers.hpp"
#include "flexjoint/simulator.hpp"

long flexjoint_test_alloc_count();  // defined in test_alloc.cpp

using namespace flexjoint;

namespace {

// The planar arm of these tests: two elastic joints, ideal sensors.
std::unique_ptr<Simulator> arm_sim(const SimOptions& o = {}, const std::vector<FrictionParams>& f =
                                                                 std::vector<FrictionParams>(2)) {
  std::vector<DriveParams> d(2);
  for (auto& x : d) {
    x.B = 0.5;
    x.K = 2000.0;
    x.D = 5.0;
  }
  auto plant =
      std::make_unique<Plant>(make_planar2(1, 1, 0.5, 0.5, 0.25, 0.25, 0.02, 0.02, 9.81), d, f);
  return std::make_unique<Simulator>(std::move(plant), std::vector<SensorParams>(2), o);
}

DiscreteSS lowpass(double a) {
  Eigen::MatrixXd A(1, 1);
  A(0, 0) = a;
  Eigen::VectorXd B = Eigen::VectorXd::Ones(1);
  Eigen::RowVectorXd C(1);
  C[0] = 1.0 - a;
  return DiscreteSS(A, B, C, 0.0);
}

}  // namespace

TEST_CASE("log names and values agree for every block, wrapped blocks prefixed") {
  auto link = make_planar2(1, 1, 0.5, 0.5, 0.25, 0.25, 0.02, 0.02, 9.81);
  const Vec one = Vec::Ones(2);
  const auto gc = [&] {
    return std::make_shared<GravityCompPD>(100 * one, 10 * one, 2000 * one, *link);
  };
  struct Case {
    std::shared_ptr<Block> block;
    std::vector<std::string> names;
  };
  std::vector<Case> cases;
  cases.push_back({std::make_shared<OpenLoop>(2), {}});
  cases.push_back({std::make_shared<MotorPD>(50 * one, 5 * one), {"e_theta"}});
  cases.push_back({gc(), {"theta_d", "g_d", "e_theta"}});
  cases.push_back({std::make_shared<MotorPID>(200 * one, 50 * one, 10 * one, true, 1, nullptr),
                   {"e_theta", "xi", "tau_f_hat", "theta_d"}});
  cases.push_back(
      {std::make_shared<MotorDOB>(std::make_shared<InertiaReshaping>(gc(), 2 * one), 0.5 * one,
                                  0.5 * one, std::vector<DiscreteSS>(2, DiscreteSS::gain(50.0)),
                                  150 * one, true, 1e-3 * one),
       {"theta_n", "dtheta_n", "e_n", "tau_a", "tau_c", "tau_k", "inertia_reshaping.tau_c",
        "inertia_reshaping.r", "inertia_reshaping.gravity_comp_pd.theta_d",
        "inertia_reshaping.gravity_comp_pd.g_d", "inertia_reshaping.gravity_comp_pd.e_theta"}});
  cases.push_back({std::make_shared<ClassicDOB>(std::make_shared<MotorPD>(50 * one, 5 * one),
                                                std::vector<DiscreteSS>(2, lowpass(0.9)),
                                                std::vector<DiscreteSS>(2, lowpass(0.9)), true),
                   {"d_hat", "v", "y", "motor_pd.e_theta"}});
  cases.push_back({std::make_shared<CascadeOuter>(link->clone(), 2000 * one, 5 * one, 2 * one,
                                                  CascadeOuterOptions{}),
                   {"tau_d", "theta_d", "dtau_d", "ddtau_d", "e_q"}});
  cases.push_back(
      {std::make_shared<CascadeInner>(0.5 * one, 800 * one, 400 * one, 15 * one, 1.5 * one,
                                      0.006 * one, StateFeedbackOptions{}, nullptr),
       {"e_theta", "e_tau", "xi", "tau_f_hat", "theta_d", "tau_d"}});
  for (auto& c : cases) {
    CAPTURE(c.block->kind());
    auto sim = arm_sim();
    sim->add_block(c.block, 10);
    SignalTerm s;
    s.kind = TermKind::Sine;
    s.a = 0.1;
    s.f = 2.0;
    sim->set_reference(0, Signal({s}));
    sim->reset();
    for (int k = 0; k < 95; ++k) sim->step();
    CHECK(c.block->log_names() == c.names);
    const std::size_t want = c.names.size() * 2;
    std::vector<double> buf(want + 8, -12345.0);
    const long before = flexjoint_test_alloc_count();
    c.block->log(buf.data());
    const long allocs = flexjoint_test_alloc_count() - before;
    CHECK(allocs == 0);
    for (std::size_t i = 0; i < want; ++i) CHECK(buf[i] != -12345.0);
    for (std::size_t i = want; i < buf.size(); ++i) CHECK(buf[i] == -12345.0);
    // names and values in the same order: the gravity set-point of GravityCompPD
    if (c.block->kind() == "gravity_comp_pd") {
      Vec g(2);
      link->gravity(sim->bus().q_d, g);
      CHECK(buf[2] == g[0]);  // "g_d", joint 0
      CHECK(buf[3] == g[1]);
    }
  }
}

TEST_CASE("the sampled bus: one row per tick, counted in the budget, nothing after the run") {
  auto make = [](bool on) {
    SimOptions o;
    o.log_bus = on;
    auto sim = arm_sim(o);
    sim->add_block(std::make_shared<MotorPD>(Vec::Constant(2, 50.0), Vec::Constant(2, 5.0)), 4);
    return sim;
  };
  auto off = make(false), on = make(true);
  // 100 steps, a tick every 4: 26 rows of t and 11 fields of 2 joints
  CHECK(on->log_bytes(0.01) - off->log_bytes(0.01) == 26.0 * (1 + 11 * 2) * 8);
  const SimLog a = off->run(0.01), b = on->run(0.01);
  CHECK(a.bus.samples == 0);
  CHECK(a.bus.names.empty());
  REQUIRE(b.bus.samples == 26);
  CHECK(b.bus.t.size() == 26);
  CHECK(b.bus.values[3].size() == 26 * 2);
  CHECK(b.bus.names.front() == "theta");
  CHECK(b.bus.names.back() == "u_ff");
  CHECK(b.bus.t[1] == 4 * 1e-4);
  CHECK(a.theta == b.theta);
  CHECK(a.u == b.u);
  // ideal sensors: the row of a tick holds the state at that step
  CHECK(b.bus.values[0][2 * 25] == b.theta[2 * 100]);
  // steps after the run write no row anywhere
  for (int k = 0; k < 20; ++k) on->step();
  CHECK(on->run(0.01).bus.values == b.bus.values);
}

TEST_CASE("log_only: the series and block signals asked for, the same numbers, the rest empty") {
  auto make = [](std::vector<std::string> only) {
    SimOptions o;
    o.log_every = 3;
    o.log_only = std::move(only);
    std::vector<FrictionParams> f(2);
    f[1].kind = FrictionKind::LuGre;
    f[1].f_c = 1.0;
    f[1].f_s = 1.2;
    f[1].v_s = 0.05;
    f[1].sigma0 = 1e3;
    f[1].sigma1 = 5.0;
    auto sim = arm_sim(o, f);
    const Vec one = Vec::Ones(2);
    sim->add_block(std::make_shared<MotorPID>(200 * one, 50 * one, 10 * one, true, 1, nullptr), 4);
    SignalTerm r;
    r.kind = TermKind::Sine;
    r.a = 0.3;
    r.f = 20.0;
    sim->set_reference(0, Signal({r}));
    return sim;
  };
  const SimLog all = make({})->run(0.05);
  const SimLog some = make({"tau_f", "u", "xi", "0.motor_pid.theta_d"})->run(0.05);
  REQUIRE(some.samples == all.samples);
  CHECK(some.t == all.t);
  CHECK(some.tau_f == all.tau_f);
  CHECK(some.u == all.u);
  for (const auto* v : {&some.q, &some.dq, &some.theta, &some.dtheta, &some.z, &some.tau_s,
                        &some.tau_ext_l, &some.tau_ext_m, &some.q_d})
    CHECK(v->empty());
  REQUIRE(some.block_names == std::vector<std::string>{"0.motor_pid.xi", "0.motor_pid.theta_d"});
  for (std::size_t k = 0; k < all.block_names.size(); ++k) {
    if (all.block_names[k] == "0.motor_pid.xi") CHECK(some.block_values[0] == all.block_values[k]);
    if (all.block_names[k] == "0.motor_pid.theta_d")
      CHECK(some.block_values[1] == all.block_values[k]);
  }
  // no name of the log: the times alone
  const SimLog none = make({"t"})->run(0.05);
  CHECK(none.t == all.t);
  CHECK(none.q.empty());
  CHECK(none.block_names.empty());
}
