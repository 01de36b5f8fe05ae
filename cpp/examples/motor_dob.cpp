// Kim & Chung's motor-side DOB run from C++ alone: the 1-DOF heavy-friction testbed
// (B = 2.3 kg m^2, link 1 kg m^2, K = 2e4 Nm/rad with ~8 % joint damping, LuGre
// F_c = 12 Nm, F_s = 14 Nm), motor PD K_C = 50, K_D = 5 at 500 Hz wrapped by the 3-2
// order DOB (tau = 0.01 s) with estimated-signal feedback.  A +15 Nm link torque ramped in
// over 1.5 s from t = 5 s: the realised stiffness 15 / theta must be 50 Nm/rad (+-2).
#include <cmath>
#include <cstdio>

#include "flexjoint/dob.hpp"
#include "flexjoint/motor_controllers.hpp"
#include "flexjoint/simulator.hpp"

using namespace flexjoint;

int main() {
  const double B = 2.3, J = 1.0, K = 2e4, Bn = 2.3, Dn = 0.01, tau = 0.01, Ts = 0.002;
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
  f.f_v = Dn;
  auto plant = std::make_unique<Plant>(make_inertia_link(Jv), std::vector<DriveParams>{d},
                                       std::vector<FrictionParams>{f});
  SimOptions opt;
  opt.h = 1e-4;
  Simulator sim(std::move(plant), std::vector<SensorParams>(1), opt);

  // 3-2 order inner controller (Kim & Chung Remark 3, all poles of Q at -1/tau):
  //   C(s) = k (s + K_P + K_I / s) = c1 s + C0(s),  C0 = k K_P + k K_I / s  (Tustin)
  const double k = 3.0 * Bn / tau - Dn, KP = 3.0 * Bn / (tau * tau * k),
               KI = Bn / (tau * tau * tau * k);
  Eigen::MatrixXd A(1, 1);
  A(0, 0) = 1.0;
  Eigen::VectorXd Bv(1);
  Bv[0] = 1.0;
  Eigen::RowVectorXd C(1);
  C[0] = k * KI * Ts;
  DiscreteSS C0(A, Bv, C, k * KP + 0.5 * k * KI * Ts);
  Vec Kc = Vec::Constant(1, 50.0), Kd = Vec::Constant(1, 5.0);
  auto pd = std::make_shared<MotorPD>(Kc, Kd);
  auto dob = std::make_shared<MotorDOB>(pd, Vec::Constant(1, Bn), Vec::Constant(1, Dn),
                                        std::vector<DiscreteSS>{C0}, Vec::Constant(1, k),
                                        /*estimated_feedback=*/true, Vec::Zero(1));
  sim.add_block(dob, 20);  // 500 Hz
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
  const bool ok =
      std::isfinite(stiffness) && std::fabs(stiffness - 50.0) < 2.0 && std::fabs(e_n) < 1e-3;
  std::printf("%s\n", ok ? "ok" : "FAILED");
  return ok ? 0 : 1;
}
