// The bus contract: blocks declare what they read and write; Simulator::add_block refuses a
// block that needs a channel no block before it writes, or that writes a channel a block
// before it reads; optional reads fall back (e.g. a motor PD alone tracks q_d).
#include <doctest/doctest.h>

#include <cmath>
#include <stdexcept>
#include <string>

#include "flexjoint/basic_blocks.hpp"
#include "flexjoint/cascade.hpp"
#include "flexjoint/dob.hpp"
#include "flexjoint/motor_controllers.hpp"
#include "flexjoint/simulator.hpp"

using namespace flexjoint;

namespace {

std::unique_ptr<Simulator> joint_sim() {
  std::vector<DriveParams> d(1);
  d[0].B = 0.6;
  d[0].K = 7743.0;
  auto plant = std::make_unique<Plant>(make_inertia_link(Vec::Constant(1, 0.34)), d,
                                       std::vector<FrictionParams>(1));
  SimOptions o;
  o.h = 1.0 / 12000.0;
  return std::make_unique<Simulator>(std::move(plant), std::vector<SensorParams>(1), o);
}

const Vec one = Vec::Ones(1);

std::shared_ptr<CascadeOuter> outer() {
  return std::make_shared<CascadeOuter>(make_inertia_link(Vec::Constant(1, 0.34)), 7743 * one,
                                        5 * one, 5 * one, CascadeOuterOptions{});
}

std::shared_ptr<CascadeInner> inner(int hold_ticks) {
  StateFeedbackOptions o;
  o.hold_ticks = hold_ticks;
  return std::make_shared<CascadeInner>(0.6 * one, 8000 * one, 0 * one, 150 * one, 1.5 * one,
                                        0.006 * one, o, nullptr);
}

std::string add_error(Simulator& sim, std::shared_ptr<Block> b, int period) {
  try {
    sim.add_block(std::move(b), period);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("bus channels: names") {
  CHECK(channel_names(channel::theta_d | channel::tau_d) == "theta_d, tau_d");
  CHECK(channel_names(channel::motor_setpoint) == "theta_d, dtheta_d, ddtheta_d, tau_d, dtau_d");
  for (Channels k = 0; k < channel::count; ++k)
    CHECK(channel_from_name(channel_names(1u << k)) == (1u << k));
  CHECK(channel_from_name("motor_setpoint") == channel::motor_setpoint);
  CHECK_THROWS_AS(channel_from_name("theta"), std::invalid_argument);
}

TEST_CASE("bus contract: declared reads and writes") {
  CHECK(MotorPD(one, one).contract().optional == channel::theta_d);
  CHECK(MotorPD(one, one, true).contract().optional == (channel::theta_d | channel::dtheta_d));
  CHECK(outer()->contract().writes == channel::motor_setpoint);
  CHECK((inner(1)->contract().reads & channel::motor_setpoint) == 0);
  CHECK(inner(1)->contract().optional == channel::motor_setpoint);
  CHECK((inner(3)->contract().reads & channel::motor_setpoint) == channel::motor_setpoint);
  // a wrapper declares its own and its wrapped block's channels
  auto dob = std::make_shared<MotorDOB>(inner(3), 0.6 * one, 0 * one,
                                        std::vector<DiscreteSS>{DiscreteSS::gain(1.0)}, 0 * one,
                                        false, 0 * one);
  CHECK(dob->contract().reads == inner(3)->contract().reads);
  CHECK(dob->contract().writes == channel::u);
}

TEST_CASE("add_block: a needed channel must be written by a block before") {
  auto sim = joint_sim();
  // an inner loop told it runs at 3x an outer rate, without the outer block
  const std::string e = add_error(*sim, inner(3), 4);
  CHECK(e.find("block 0 'cascade_inner' reads theta_d, dtheta_d, ddtheta_d, tau_d, dtau_d") !=
        std::string::npos);
  CHECK(e.find("no block before it writes them") != std::string::npos);
  CHECK(sim->blocks().empty());  // nothing added
  // with the outer block first it is accepted
  sim->add_block(outer(), 12);
  CHECK(add_error(*sim, inner(3), 4).empty());
  // a callback declaring that it needs tau_d
  auto sim2 = joint_sim();
  auto cb = std::make_shared<CallbackBlock>(
      1, [](Bus&) {}, channel::tau_d);
  CHECK(add_error(*sim2, cb, 12).find("'callback' reads tau_d") != std::string::npos);
  // wrapped: the DOB needs what its wrapped block needs
  auto dob = std::make_shared<MotorDOB>(inner(3), 0.6 * one, 0 * one,
                                        std::vector<DiscreteSS>{DiscreteSS::gain(1.0)}, 0 * one,
                                        false, 0 * one);
  CHECK(add_error(*sim2, dob, 4).find("'motor_dob' reads theta_d") != std::string::npos);
}

TEST_CASE("add_block: a block must not write what a block before it reads") {
  auto sim = joint_sim();
  sim->add_block(inner(1), 4);  // alone: tracks q_d
  const std::string e = add_error(*sim, outer(), 12);
  CHECK(e.find("block 1 'cascade_outer' writes theta_d, dtheta_d, ddtheta_d, tau_d, dtau_d, "
               "which block 0 'cascade_inner' before it reads") != std::string::npos);
  CHECK(sim->blocks().size() == 1);
}

TEST_CASE("optional reads: the outer set-point when written before, else the reference") {
  SignalTerm c;
  c.kind = TermKind::Constant;
  c.a = 0.2;
  for (int with_outer = 0; with_outer < 2; ++with_outer) {
    auto sim = joint_sim();
    sim->set_reference(0, Signal({c}));
    // the outer block: gravity compensation with a model whose g(q_d) is not zero, so that
    // theta_d = q_d + g(q_d) / K differs from q_d
    const double mgl = 5.0, K = 10.0;
    if (with_outer) {
      auto model = make_inverted_stick(0.34, mgl);
      sim->add_block(std::make_shared<GravityCompPD>(one, one, K * one, *model), 12);
    }
    auto pd = std::make_shared<MotorPD>(50 * one, 5 * one, true);
    sim->add_block(pd, 12);
    CHECK(pd->available(channel::theta_d) == bool(with_outer));
    sim->reset();
    sim->step();
    Vec g(1), qd = Vec::Constant(1, 0.2);
    make_inverted_stick(0.34, mgl)->gravity(qd, g);
    REQUIRE(std::abs(g[0]) > 0.5);
    const double theta_d = with_outer ? 0.2 + g[0] / K : 0.2;
    std::vector<double> e(1);  // e_theta = theta - theta_d, theta(0) = 0
    pd->log(e.data());
    CHECK(e[0] == doctest::Approx(-theta_d).epsilon(1e-12));
    CHECK(sim->bus().u[0] == doctest::Approx(50 * theta_d).epsilon(1e-12));
  }
}
