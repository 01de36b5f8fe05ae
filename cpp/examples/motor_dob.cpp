// Kim & Chung's motor-side DOB run from C++ alone: the 1-DOF heavy-friction testbed
// (B = 2.3 kg m^2, link 1 kg m^2, K = 2e4 Nm/rad with ~8 % joint damping, LuGre
// F_c = 12 Nm, F_s = 14 Nm), motor PD K_C = 50, K_D = 5 wrapped by the 3-2 order DOB
// (tau = 0.01 s) with estimated-signal feedback, at the design's rate (500 Hz).  A +15 Nm
// link torque ramped in over 1.5 s from t = 5 s: the realised stiffness 15 / theta must be
// 50 Nm/rad (+-2).
//
// The DOB is built from the design that `flexjoint design` prints (no gain retyped here):
//   flexjoint design dob --num 1 --den 2.3 0.01 0 --q kim:3-2 --tau 0.01 --ts 0.002
//       --method tustin --json > data/kim-3-2-testbed.json
// Usage: example_motor_dob [design.json]
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

#include "flexjoint/design_json.hpp"
#include "flexjoint/dob.hpp"
#include "flexjoint/motor_controllers.hpp"
#include "flexjoint/simulator.hpp"

using namespace flexjoint;

int main(int argc, char** argv) {
  const std::string design = argc > 1 ? argv[1] : FLEXJOINT_EXAMPLES_DATA "/kim-3-2-testbed.json";
  const double B = 2.3, J = 1.0, K = 2e4, f_v = 0.01;  // the plant
  Vec Jv(1);
  Jv[0] = J;
  DriveParams d;
  d.B = B;
  d.K = K;
  d.D = 2.0 * 0.08 * std::sqrt(K * B * J / (B + J));
  FrictionParams f;
  f.kind = FrictionKind::LuGre;
  f.f_c = 12.0;
  f.f_s = 14.0;
  f.v_s = 0.05;
  f.sigma0 = 5000.0;
  f.sigma1 = std::sqrt(5000.0 * B);
  f.f_v = f_v;
  auto plant = std::make_unique<Plant>(make_inertia_link(Jv), std::vector<DriveParams>{d},
                                       std::vector<FrictionParams>{f});
  SimOptions opt;
  opt.h = 1e-4;
  Simulator sim(std::move(plant), std::vector<SensorParams>(1), opt);

  // The 3-2 order DOB of the design: B_n, D_n (from its nominal plant "pn"), c1 and C0(z)
  // (tau_a = C0(z) e_n + c1 (dtheta_n - dtheta)), sampled every ts.
  MotorDobDesign kim;
  try {
    kim = motor_dob_design_from_json(design);
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "example_motor_dob: %s\n", e.what());
    return 2;
  }
  Vec Kc = Vec::Constant(1, 50.0), Kd = Vec::Constant(1, 5.0);
  auto pd = std::make_shared<MotorPD>(Kc, Kd);
  auto dob = make_motor_dob(pd, {kim});  // estimated-signal feedback, tau_k off
  sim.add_block(dob, design_period_steps(kim.ts, opt.h));
  std::printf("design %s (%s, tau = %g s, ts = %g s): B_n = %g, D_n = %g, c1 = %g\n",
              design.c_str(), kim.q_spec.c_str(), kim.tau, kim.ts, kim.Bn, kim.Dn, kim.c1);
  SignalTerm up, flat;
  up.kind = TermKind::Ramp;
  up.a = 10.0;
  up.t0 = 5.0;
  flat.kind = TermKind::Ramp;
  flat.a = -10.0;
  flat.t0 = 6.5;
  sim.set_external_torque(0, false, Signal({up, flat}));
  sim.reset();
  while (sim.time() < 9.9 - 1e-9) sim.step();
  const double theta = sim.state()[2];
  const double stiffness = 15.0 / theta;
  const double e_n = dob->theta_n()[0] - theta;
  std::printf(
      "theta(9.9 s) = %.5f rad, realised stiffness %.2f Nm/rad (K_C = 50), "
      "theta_n - theta = %.2e rad\n",
      theta, stiffness, e_n);
  std::printf("final theta %.17g theta_n %.17g\n", theta, dob->theta_n()[0]);
  const bool ok =
      std::isfinite(stiffness) && std::fabs(stiffness - 50.0) < 2.0 && std::fabs(e_n) < 1e-3;
  std::printf("%s\n", ok ? "ok" : "FAILED");
  return ok ? 0 : 1;
}
