// Memory safety of the engine's entry points: 64-bit sample counts, the log's memory
// budget (refused before anything is allocated), signals at NaN times and one-point
// tables, and the parameter checks of the simulator, the plant and the sensors.
#include <doctest/doctest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "flexjoint/basic_blocks.hpp"
#include "flexjoint/friction_compensation.hpp"
#include "flexjoint/simulator.hpp"
#include "test_util.hpp"

long flexjoint_test_alloc_count();  // defined in test_alloc.cpp

using namespace flexjoint;

namespace {

using flexjoint_test::contains;
using flexjoint_test::error_of;

std::unique_ptr<Plant> one_joint(DriveParams d = {}, FrictionParams f = {}) {
  return std::make_unique<Plant>(make_inertia_link(Vec::Ones(1)), std::vector<DriveParams>{d},
                                 std::vector<FrictionParams>{f});
}

std::unique_ptr<Simulator> sim(SimOptions o = {}, std::vector<SensorParams> s = {SensorParams{}}) {
  return std::make_unique<Simulator>(one_joint(), std::move(s), o);
}

constexpr double kInf = std::numeric_limits<double>::infinity();
const double kNaN = std::nan("");

}  // namespace

TEST_CASE("a run past 2^32 samples is refused before allocating, naming duration, h, log_every") {
  // 429496.7396 s at h = 1e-4 s: 4294967396 steps, which a 32-bit sample count wraps to 100
  SimOptions o;
  o.log_every = 1;
  auto s = sim(o);
  s->add_block(std::make_shared<OpenLoop>(1), 1);
  CHECK(s->run_steps(429496.7396) == 4294967396LL);
  const double need = s->log_bytes(429496.7396);
  CHECK(need > 1e11);  // 4294967397 samples x (1 + 11) doubles
  const long before = flexjoint_test_alloc_count();
  std::string msg;
  double bytes = 0.0;
  try {
    s->run(429496.7396);
  } catch (const LogBudgetError& e) {
    msg = e.what();
    bytes = e.bytes();
  }
  CHECK(flexjoint_test_alloc_count() - before < 20);  // the message only, no log
  CHECK(bytes == need);
  CHECK(contains(msg, "duration: got 429496.7396 s"));
  CHECK(contains(msg, "h = 0.0001 s"));
  CHECK(contains(msg, "log_every = 1"));
  CHECK(contains(msg, "4294967397 samples"));
  CHECK(contains(msg, "memory budget of 2147483648 bytes"));
}

TEST_CASE("the log budget is configurable and counts the blocks' signals") {
  SimOptions o;
  o.max_log_bytes = 100 * 1000;
  auto s = sim(o);
  // 0.1 s at 1e-4: 1001 samples x 12 doubles = 96096 bytes: fits
  CHECK(s->log_bytes(0.1) == 1001.0 * 12 * 8);
  CHECK(s->run(0.1).samples == 1001);
  CHECK_THROWS_AS(s->run(0.2), LogBudgetError);
  o.log_every = 2;  // 0.2 s with half the samples fits again
  auto s2 = sim(o);
  CHECK(s2->run(0.2).samples == 1001);
}

TEST_CASE("run() rejects durations that are not finite and positive or too many steps") {
  auto s = sim();
  CHECK(error_of([&] { s->run(kInf); }) ==
        "duration: got inf, expected a finite positive number [s]");
  CHECK(error_of([&] { s->run(kNaN); }) ==
        "duration: got nan, expected a finite positive number [s]");
  CHECK(error_of([&] { s->run(-1.0); }) ==
        "duration: got -1, expected a finite positive number [s]");
  CHECK(contains(error_of([&] { s->run(1e300); }), "expected at most 2^62 physics steps"));
}

TEST_CASE("simulator options: NaN or negative bounds, steps and delays are refused") {
  SimOptions o;
  o.state_bound = kNaN;
  CHECK(error_of([&] { sim(o); }) ==
        "state_bound: got nan, expected a positive number (inf: no bound)");
  o.state_bound = -1.0;
  CHECK(contains(error_of([&] { sim(o); }), "state_bound: got -1"));
  o = SimOptions{};
  o.h = kInf;
  CHECK(error_of([&] { sim(o); }) == "h: got inf, expected a finite positive number [s]");
  o = SimOptions{};
  o.log_every = 0;
  CHECK(error_of([&] { sim(o); }) == "log_every: got 0, expected an integer >= 1");
  o = SimOptions{};
  o.sensor_delay = -3;
  CHECK(error_of([&] { sim(o); }) == "sensor_delay: got -3, expected an integer >= 0 [samples]");
  o.sensor_delay = std::numeric_limits<int>::max();  // delay_ + 1 overflowed an int
  CHECK(contains(error_of([&] { sim(o); }),
                 "sensor_delay: got 2147483647, expected a delay line "
                 "within the memory budget"));
  o = SimOptions{};
  o.state_bound = kInf;  // no bound: only non-finite states diverge
  CHECK_NOTHROW(sim(o));
}

TEST_CASE("drive, friction and sensor parameters: infinite, NaN or negative values named") {
  DriveParams d;
  d.K = kInf;
  CHECK(error_of([&] { one_joint(d); }) ==
        "drives[0].K: got inf, expected a finite positive number [Nm/rad]");
  d = DriveParams{};
  d.B = kNaN;
  CHECK(contains(error_of([&] { one_joint(d); }), "drives[0].B: got nan"));
  d = DriveParams{};
  d.D = -1.0;
  CHECK(error_of([&] { one_joint(d); }) ==
        "drives[0].D: got -1, expected a finite non-negative number [Nm s/rad]");
  d = DriveParams{};
  d.tau_max = kInf;
  CHECK(contains(error_of([&] { one_joint(d); }), "drives[0].tau_max: got inf"));
  FrictionParams f;
  f.kind = FrictionKind::LuGre;
  f.f_c = 1.0;
  f.sigma0 = -5.0;
  CHECK(error_of([&] { one_joint({}, f); }) ==
        "friction[0].sigma0: got -5, expected a finite positive number [Nm/rad]");
  f.sigma0 = 1e4;
  f.f_v = kInf;
  CHECK(contains(error_of([&] { one_joint({}, f); }), "friction[0].f_v: got inf"));
  f.f_v = 0.0;
  f.v_s = 0.0;
  CHECK(contains(error_of([&] { one_joint({}, f); }), "friction[0].v_s: got 0"));
  SensorParams p;
  p.q_noise = -1.0;
  CHECK(error_of([&] { sim({}, {p}); }) ==
        "sensors[0].q_noise: got -1, expected a finite non-negative number [rad]");
  p = SensorParams{};
  p.tau_bias = kNaN;
  CHECK(contains(error_of([&] { sim({}, {p}); }), "sensors[0].tau_bias: got nan"));
}

TEST_CASE("signal tables: NaN times, one-point tables and non-finite points") {
  SignalTerm one;
  one.kind = TermKind::Table;
  one.ts = {1.0};
  one.ys = {3.0};
  const Signal s1({one});
  // a one-point table is a constant (it read ys[1] for a NaN time)
  CHECK(s1.eval(0.0).y == 3.0);
  CHECK(s1.eval(5.0).y == 3.0);
  CHECK(std::isnan(s1.eval(kNaN).y));
  SignalTerm tab;
  tab.kind = TermKind::Table;
  tab.ts = {0.0, 1.0, 2.0};
  tab.ys = {0.0, 10.0, 0.0};
  const Signal s3({tab});
  // a NaN time made upper_bound return end(): ys[3] and ts[3] were read
  const SignalValue v = s3.eval(kNaN);
  CHECK(std::isnan(v.y));
  CHECK(std::isnan(v.dy));
  CHECK(std::isnan(v.ddy));
  CHECK(s3.eval(0.5).y == doctest::Approx(5.0));
  tab.ts = {0.0, kNaN, 2.0};
  CHECK(error_of([&] { Signal{{tab}}; }) ==
        "signal table: ts[1]: got nan, expected a finite time [s]");
  tab.ts = {kNaN};
  tab.ys = {1.0};
  CHECK(error_of([&] { Signal{{tab}}; }) ==
        "signal table: ts[0]: got nan, expected a finite time [s]");
  tab.ts = {0.0, 1.0};
  tab.ys = {0.0, kInf};
  Signal added;
  CHECK(error_of([&] { added.add(tab); }) ==
        "signal table: ys[1]: got inf, expected a finite value");
  CHECK(added.empty());
}

TEST_CASE("closed-form link models: infinite, NaN or negative parameters named") {
  CHECK(error_of([] { make_inertia_link(Vec::Constant(2, kInf)); }) ==
        "link inertia J[0]: got inf, expected a finite positive number [kg m^2]");
  CHECK(error_of([] { make_inverted_stick(1.0, kNaN); }) ==
        "stick m g l: got nan, expected a finite number [Nm]");
  CHECK(error_of([] { make_planar2(1, -1, 0.5, 0.5, 0.25, 0.25, 0.02, 0.02, 9.81); }) ==
        "planar2 m2: got -1, expected a finite non-negative number [kg]");
  CHECK(error_of([] { make_planar2(1, 1, 0.5, 0.5, 0.25, 0.25, 0.02, kInf, 9.81); }) ==
        "planar2 I2: got inf, expected a finite non-negative number [kg m^2]");
}

TEST_CASE("the LuGre compensation checks its friction parameters like the plant") {
  FrictionParams f;
  f.kind = FrictionKind::LuGre;
  f.f_c = 1.0;
  f.sigma0 = 1e4;
  CHECK_NOTHROW(LuGreCompensator({f}));
  f.sigma1 = -1.0;
  CHECK(error_of([&] { LuGreCompensator({f}); }) ==
        "lugre compensation: friction[0].sigma1: got -1, expected a finite non-negative number "
        "[Nm s/rad]");
}
