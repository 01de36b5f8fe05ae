// The 7-DOF Panda FJR (Pinocchio link model) with LuGre friction under the cascade
// (computed-torque outer loop at 1 kHz on a Pinocchio model, inner state feedback with
// friction observer at 3 kHz): no heap allocation per physics step, for both
// integrators.  The URDF: $FLEXJOINT_PANDA_URDF, else the path CMake found at configure
// time (the example-robot-data wheel of the build environment).
#include <doctest/doctest.h>

#include <cstdlib>
#include <fstream>

#include "flexjoint/cascade.hpp"
#include "flexjoint/simulator.hpp"

long flexjoint_test_alloc_count();

using namespace flexjoint;

TEST_CASE("7-DOF Panda cascade with friction observer: no allocation per step") {
  const char* env = std::getenv("FLEXJOINT_PANDA_URDF");
  const char* urdf = env ? env : FLEXJOINT_PANDA_URDF_DEFAULT;
  REQUIRE_MESSAGE(std::ifstream(urdf).good(), "Panda URDF not found: ", urdf);
  std::vector<std::string> joints;
  for (int i = 1; i <= 7; ++i) joints.push_back("panda_joint" + std::to_string(i));
  const Eigen::Vector3d g(0, 0, -9.81);
  // Drive parameters of flexjoint.models.presets.panda_fjr.
  const double B[7] = {5, 5, 2.5, 2, 0.1, 0.1, 0.015};
  const double K[7] = {21400, 21500, 14800, 10800, 1150, 1100, 224};
  for (auto method : {Integrator::SemiImplicit, Integrator::RK4}) {
    std::vector<DriveParams> d(7);
    std::vector<FrictionParams> fr(7);
    Vec Bv(7), Kv(7);
    for (int i = 0; i < 7; ++i) {
      d[i].B = Bv[i] = B[i];
      d[i].K = Kv[i] = K[i];
      fr[i].kind = FrictionKind::LuGre;
      fr[i].f_c = 0.5;
      fr[i].f_s = 0.7;
      fr[i].v_s = 0.05;
      fr[i].f_l = 0.05;
      fr[i].sigma0 = 200.0;
      fr[i].sigma1 = 5.0;
      fr[i].f_v = 0.2;
    }
    auto plant = std::make_unique<Plant>(make_urdf_link(urdf, joints, g), d, fr);
    SimOptions o;
    o.h = 1.0 / 12000.0;
    o.integrator = method;
    Simulator sim(std::move(plant), std::vector<SensorParams>(7), o);
    CascadeOuterOptions oo;
    oo.diff_cutoff_hz = 100.0;
    sim.add_block(std::make_shared<CascadeOuter>(make_urdf_link(urdf, joints, g), Kv,
                                                 Vec::Constant(7, 1.0), Vec::Constant(7, 5.0), oo),
                  12);
    StateFeedbackOptions so;
    so.hold_ticks = 3;
    auto obs = std::make_shared<FrictionObserver>(Bv, Vec::Constant(7, 60.0));
    sim.add_block(
        std::make_shared<CascadeInner>(Bv, 0.5 * Kv, 0.5 * Kv, 0.02 * Kv, Vec::Constant(7, 1.0),
                                       Vec::Constant(7, 0.001), so, obs),
        4);
    sim.reset();
    for (int k = 0; k < 240; ++k) sim.step();  // warm-up: 20 ms
    const long before = flexjoint_test_alloc_count();
    for (int k = 0; k < 2400; ++k) sim.step();  // 0.2 s
    const long allocs = flexjoint_test_alloc_count() - before;
    CHECK(allocs == 0);
  }
}
