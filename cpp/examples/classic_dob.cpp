// Lee & Jung's classic DOB run from C++ alone: the one-wheel robot's body as an inverted
// stick (M L^2 + I = 10.5 kg m^2, M g L = 58.5 Nm; nominal plant P_n = 0.095 / (s^2 - 5.57))
// driven through a very stiff, damped drive (500 Hz joint mode, 40 Nm torque limit), a
// position PD K_p = 70, K_d = 10 at the design's rate (100 Hz), and a disturbance
// 5 sin(pi t) Nm on the link from t = 2 s.  The PD alone and the PD inside the classic DOB
// with the binomial Q20 filter (tau = 0.2 s): the DOB must cut the peak tilt by more than
// 40 % (the claim "dob-rejects" of the scenario leejung-onewheel).
//
// The DOB is built from the design that `flexjoint design` prints (no filter retyped here):
//   flexjoint design dob --num 0.095 --den 1 0 -5.57 --q Q20 --tau 0.2 --ts 0.01
//       --method zoh --json > data/leejung-q20.json
// Usage: example_classic_dob [design.json]
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

#include "flexjoint/design_json.hpp"
#include "flexjoint/dob.hpp"
#include "flexjoint/motor_controllers.hpp"
#include "flexjoint/simulator.hpp"

using namespace flexjoint;

namespace {

struct Run {
  double peak_q = 0.0, final_q = 0.0;
  bool diverged = false;
};

// 20 s of the stick under `controller`, ticking every `period_steps` physics steps.
Run run(std::shared_ptr<Block> controller, int period_steps, double h) {
  DriveParams d;
  d.B = 0.01;
  d.K = 1e5;
  d.D = 44.0;
  d.tau_max = 40.0;
  auto plant = std::make_unique<Plant>(make_inverted_stick(10.5, 58.5), std::vector<DriveParams>{d},
                                       std::vector<FrictionParams>(1));
  SimOptions opt;
  opt.h = h;
  Simulator sim(std::move(plant), std::vector<SensorParams>(1), opt);
  sim.add_block(std::move(controller), period_steps);
  SignalTerm dist;
  dist.kind = TermKind::Sine;
  dist.a = 5.0;
  dist.f = 0.5;
  dist.t0 = 2.0;
  sim.set_external_torque(0, false, Signal({dist}));
  sim.reset();
  Run r;
  while (sim.time() < 20.0 - 1e-9) {
    sim.step();
    const double q = sim.state()[0];
    if (!std::isfinite(q) || std::fabs(q) > 10.0) {
      r.diverged = true;
      break;
    }
    r.peak_q = std::fmax(r.peak_q, std::fabs(q));
  }
  r.final_q = sim.state()[0];
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string design = argc > 1 ? argv[1] : FLEXJOINT_EXAMPLES_DATA "/leejung-q20.json";
  const double h = 1e-4;
  ClassicDobDesign q20;
  try {
    q20 = classic_dob_design_from_json(design);
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "example_classic_dob: %s\n", e.what());
    return 2;
  }
  const int ticks = design_period_steps(q20.ts, h);
  std::printf("design %s (%s, tau = %g s, ts = %g s): Q(z) of order %d, Pn^-1 Q(z) of order %d\n",
              design.c_str(), q20.q_spec.c_str(), q20.tau, q20.ts, q20.q.order(),
              q20.pn_inv_q.order());
  const Vec Kp = Vec::Constant(1, 70.0), Kd = Vec::Constant(1, 10.0);
  const Run pd = run(std::make_shared<MotorPD>(Kp, Kd), ticks, h);
  auto dob = std::make_shared<ClassicDOB>(std::make_shared<MotorPD>(Kp, Kd),
                                          std::vector<DiscreteSS>{q20.pn_inv_q},
                                          std::vector<DiscreteSS>{q20.q}, /*measure_link=*/true);
  const Run with_dob = run(dob, ticks, h);
  std::printf("peak |q|: PD alone %.4f rad, PD + DOB %.4f rad (ratio %.3f)\n", pd.peak_q,
              with_dob.peak_q, with_dob.peak_q / pd.peak_q);
  std::printf("final q %.17g\n", with_dob.final_q);
  const bool ok = !pd.diverged && !with_dob.diverged && with_dob.peak_q < 0.6 * pd.peak_q;
  std::printf("%s\n", ok ? "ok" : "FAILED");
  return ok ? 0 : 1;
}
