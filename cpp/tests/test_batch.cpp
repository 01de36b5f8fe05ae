// The batched engine: its logs equal Simulator::run's bit for bit (in SIMD lanes and per
// run), a diverging run stops alone, a batched step allocates nothing, and runs of
// another structure are refused with the run and field named.
#include <doctest/doctest.h>

#include <cmath>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "flexjoint/batch.hpp"
#include "flexjoint/motor_controllers.hpp"
#include "test_util.hpp"

long flexjoint_test_alloc_count();  // test_alloc.cpp

using namespace flexjoint;

namespace {

// Run i of a family of 1-DOF testbeds (LuGre with Stribeck, a link load, a PD whose gains
// move with i); `kd` overrides the derivative gain (a huge one diverges).
std::unique_ptr<Simulator> testbed(int i, bool planar = false, double kd = 5.0,
                                   bool log_bus = false) {
  FrictionParams f;
  f.kind = FrictionKind::LuGre;
  f.f_c = 10.0 + i;
  f.f_s = 13.0 + i;
  f.v_s = 0.05;
  f.sigma0 = 5000.0;
  f.sigma1 = 50.0;
  f.f_v = 0.5;
  const int n = planar ? 2 : 1;
  std::vector<DriveParams> d(n);
  for (auto& di : d) {
    di.B = 2.0 + 0.1 * i;
    di.K = 2e4;
    di.D = 18.9;
  }
  std::vector<SensorParams> sp(n);
  sp[0].tau_noise = 0.05;
  auto link = planar ? make_planar2(1, 1, 0.5, 0.5, 0.25, 0.25, 0.02, 0.02, 9.81)
                     : make_inertia_link(Vec::Constant(1, 0.8 + 0.05 * i));
  auto plant = std::make_unique<Plant>(std::move(link), d, std::vector<FrictionParams>(n, f));
  SimOptions o;
  o.log_every = 5;
  o.seed = 100 + i;
  o.log_bus = log_bus;
  auto sim = std::make_unique<Simulator>(std::move(plant), sp, o);
  sim->add_block(std::make_shared<MotorPD>(Vec::Constant(n, 40.0 + 5.0 * i), Vec::Constant(n, kd)),
                 20);
  SignalTerm load;
  load.kind = TermKind::Step;
  load.a = 15.0;
  load.t0 = 0.05;
  if (i % 2) sim->set_external_torque(0, false, Signal({load}));
  SignalTerm ref;
  ref.kind = TermKind::Step;
  ref.a = 0.1;
  sim->set_reference(0, Signal({ref}));
  return sim;
}

void check_same(const SimLog& a, const SimLog& b) {
  REQUIRE(a.samples == b.samples);
  CHECK(a.t == b.t);
  CHECK(a.q == b.q);
  CHECK(a.theta == b.theta);
  CHECK(a.dtheta == b.dtheta);
  CHECK(a.z == b.z);
  CHECK(a.tau_s == b.tau_s);
  CHECK(a.tau_f == b.tau_f);
  CHECK(a.u == b.u);
  CHECK(a.block_values == b.block_values);
  CHECK(a.diverged == b.diverged);
  CHECK(a.t_diverged == b.t_diverged);
  CHECK(a.diverged_state == b.diverged_state);
  CHECK(a.bus.samples == b.bus.samples);
  CHECK(a.bus.names == b.bus.names);
  CHECK(a.bus.t == b.bus.t);
  CHECK(a.bus.values == b.bus.values);
}

}  // namespace

TEST_CASE("batched logs equal one-at-a-time logs bit for bit; a diverging run stops alone") {
  for (bool planar : {false, true}) {
    std::vector<std::unique_ptr<Simulator>> alone, batched;
    std::vector<Simulator*> ptrs;
    for (int i = 0; i < 6; ++i) {
      const double kd = i == 2 ? 5000.0 : 5.0;  // run 2 diverges
      alone.push_back(testbed(i, planar, kd));
      batched.push_back(testbed(i, planar, kd));
      ptrs.push_back(batched.back().get());
    }
    BatchSimulator batch(ptrs);
    CHECK(batch.vectorised() == !planar);
    const std::vector<SimLog> logs = batch.run(0.3);
    REQUIRE(logs.size() == 6);
    for (int i = 0; i < 6; ++i) {
      const SimLog one = alone[i]->run(0.3);
      CHECK(one.diverged == (i == 2));
      check_same(logs[i], one);
    }
  }
}

TEST_CASE("the batched engine logs the sampled bus as one run at a time does") {
  std::vector<std::unique_ptr<Simulator>> alone, batched;
  std::vector<Simulator*> ptrs;
  for (int i = 0; i < 5; ++i) {
    const double kd = i == 3 ? 5000.0 : 5.0;  // run 3 diverges: its rows stop there
    alone.push_back(testbed(i, false, kd, true));
    batched.push_back(testbed(i, false, kd, true));
    ptrs.push_back(batched.back().get());
  }
  const std::vector<SimLog> logs = BatchSimulator(ptrs).run(0.3);
  for (int i = 0; i < 5; ++i) {
    const SimLog one = alone[i]->run(0.3);
    check_same(logs[i], one);
    CHECK(one.bus.names.size() == 11);  // 9 bus fields (no set-point), u, u_ff
    if (i != 3) CHECK(one.bus.samples == 3000 / 20 + 1);
  }
  CHECK(logs[3].bus.samples < 3000 / 20);
}

TEST_CASE("step() keeps the state in the lanes; sync() gives each run the state of step() alone") {
  // 6 runs (a full lane group and a padded one), 3000 steps: the controllers tick every
  // 20 steps and sample their sensors from the lanes' state; after sync() every run's
  // state is the one-at-a-time engine's bit for bit (exact) or to 1e-12 (exact = false).
  for (bool exact : {true, false}) {
    std::vector<std::unique_ptr<Simulator>> alone, batched;
    std::vector<Simulator*> ptrs;
    for (int i = 0; i < 6; ++i) {
      alone.push_back(testbed(i));
      batched.push_back(testbed(i));
      ptrs.push_back(batched.back().get());
    }
    BatchSimulator batch(ptrs, exact);
    CHECK(batch.exact() == exact);
    batch.reset();
    for (int k = 0; k < 3000; ++k) batch.step();
    batch.sync();
    for (int i = 0; i < 6; ++i) {
      alone[i]->reset();
      for (int k = 0; k < 3000; ++k) alone[i]->step();
      const Vec& a = alone[i]->state();
      const Vec& b = batched[i]->state();
      CHECK(batched[i]->time() == alone[i]->time());
      CHECK(std::fabs(a[3]) > 1e-3);  // the motor moves (dtheta)
      for (int j = 0; j < 5; ++j) {
        if (exact)
          CHECK(b[j] == a[j]);
        else
          CHECK(std::fabs(b[j] - a[j]) <= 1e-12 * std::fabs(a[j]));
      }
    }
  }
}

TEST_CASE("a batched step allocates nothing") {
  std::vector<std::unique_ptr<Simulator>> runs;
  std::vector<Simulator*> ptrs;
  for (int i = 0; i < 5; ++i) {
    runs.push_back(testbed(i));
    ptrs.push_back(runs.back().get());
  }
  BatchSimulator batch(ptrs);
  REQUIRE(batch.vectorised());
  batch.reset();
  for (int k = 0; k < 100; ++k) batch.step();  // warm-up
  const long before = flexjoint_test_alloc_count();
  for (int k = 0; k < 5000; ++k) batch.step();
  CHECK(flexjoint_test_alloc_count() - before == 0);
}

TEST_CASE("runs of another structure are refused, naming the run and the field") {
  using flexjoint_test::contains;
  using flexjoint_test::error_of;
  auto a = testbed(0), b = testbed(1, true);
  const std::string e = error_of([&] { BatchSimulator({a.get(), b.get()}); });
  CHECK(contains(e, "runs[1].n: got 2, expected the batch's 1 joints"));
  CHECK(contains(error_of([&] {
                   BatchSimulator({a.get(), a.get()});
                 }),
                 "runs[1]: the same simulator as runs[0]"));
  CHECK(contains(error_of([&] { BatchSimulator(std::vector<Simulator*>{}); }),
                 "runs: got an empty batch"));
}

TEST_CASE("every lane code this CPU runs gives the logs bit for bit, with 1 to 4 groups together") {
  // 5, 10 and 14 runs: two, three and four lane groups (the last one padded), stepped
  // together by the AVX2 + FMA code, in pairs by the others; in the 10-run batch run 2
  // diverges and the others go on in new groups.  The step references move every motor
  // through the Stribeck region (the lanes' exponential) and back to rest.
  int codes = 0;
  for (const char* code : {"generic", "avx2", "avx2-fma"}) {
    std::vector<Simulator*> probe_runs;
    auto probe = testbed(0);
    probe_runs.push_back(probe.get());
    try {
      BatchSimulator b(probe_runs, true, code);
      CHECK(b.lane_code() == code);
    } catch (const std::invalid_argument& e) {
      CHECK(std::string(e.what()).rfind(std::string("lanes: got '") + code + "'", 0) == 0);
      continue;  // not on this CPU
    }
    ++codes;
    for (int count : {5, 10, 14}) {
      std::vector<std::unique_ptr<Simulator>> alone, batched;
      std::vector<Simulator*> ptrs;
      for (int i = 0; i < count; ++i) {
        const double kd = count == 10 && i == 2 ? 5000.0 : 5.0;
        alone.push_back(testbed(i, false, kd));
        batched.push_back(testbed(i, false, kd));
        ptrs.push_back(batched.back().get());
      }
      BatchSimulator batch(ptrs, true, code);
      const std::vector<SimLog> logs = batch.run(0.3);
      for (int i = 0; i < count; ++i) {
        const SimLog one = alone[i]->run(0.3);
        CHECK(one.diverged == (count == 10 && i == 2));
        check_same(logs[i], one);
      }
    }
  }
  CHECK(codes >= 1);  // the baseline runs everywhere
  std::vector<Simulator*> one_run;
  auto s = testbed(0);
  one_run.push_back(s.get());
  CHECK_THROWS_WITH_AS(BatchSimulator(one_run, true, "sse9"),
                       doctest::Contains("lanes: got 'sse9', expected one this CPU runs (generic"),
                       std::invalid_argument);
}
