// A designed controller in a C++ real-time loop, without the simulator: the pattern of a
// ros2_control controller or an EtherCAT master's cyclic task (docs/cpp-package.md).
//
//   start-up (allowed to allocate): read the design, build the blocks, size the bus,
//     configure the rate, connect the bus channels, reset;
//   every tick (allocation free): copy the drive's measurements onto the bus, step the
//     block, send bus.u to the drive.
//
// The "drive" here is a two-mass model of the 1-DOF testbed (motor B = 2.3 kg m^2, link
// 1 kg m^2, K = 2e4 Nm/rad) stepped by semi-implicit Euler at 20 kHz, with a constant
// 20 Nm friction-like load on the motor that the motor DOB must reject: the motor PD
// alone would leave 20 / K_C = 0.4 rad of error on a 0.5 rad set-point.
// Usage: example_realtime_loop [design.json]
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

#include "flexjoint/design_json.hpp"
#include "flexjoint/motor_controllers.hpp"

using namespace flexjoint;

namespace {

// Stands in for the hardware: measurements in, torque command out.
struct Drive {
  double theta = 0, dtheta = 0, q = 0, dq = 0;
  double B = 2.3, J = 1.0, K = 2e4, D = 17.0, load = 20.0;
  double tau_s() const { return K * (theta - q) + D * (dtheta - dq); }
  void advance(double u, double dt, int substeps) {
    const double h = dt / substeps;
    for (int k = 0; k < substeps; ++k) {
      const double ts = tau_s();
      dtheta += h * (u - ts - load) / B;
      dq += h * ts / J;
      theta += h * dtheta;
      q += h * dq;
    }
  }
};

}  // namespace

int main(int argc, char** argv) {
  const std::string path = argc > 1 ? argv[1] : FLEXJOINT_EXAMPLES_DATA "/kim-3-2-testbed.json";
  // ---- start-up -----------------------------------------------------------------------
  MotorDobDesign design;
  try {
    design = motor_dob_design_from_json(path);
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "example_realtime_loop: %s\n", e.what());
    return 2;
  }
  const double Ts = design.ts;  // the loop must run at the design's period
  auto pd = std::make_shared<MotorPD>(Vec::Constant(1, 50.0), Vec::Constant(1, 5.0));
  std::shared_ptr<Block> controller = make_motor_dob(pd, {design});
  const BusContract contract = controller->contract();
  if (contract.reads & ~channel::always_provided) {
    std::fprintf(stderr, "the controller needs bus channels an outer block must write: %s\n",
                 channel_names(contract.reads & ~channel::always_provided).c_str());
    return 1;
  }
  Bus bus;
  bus.resize(controller->n());
  controller->configure(Ts);
  controller->connect(channel::always_provided);  // measurements and the reference only
  Drive drive;
  const auto sample = [&](long tick) {
    bus.t = tick * Ts;
    bus.y.theta[0] = drive.theta;
    bus.y.dtheta[0] = drive.dtheta;
    bus.y.q[0] = drive.q;
    bus.y.dq[0] = drive.dq;
    bus.y.tau_s[0] = drive.tau_s();
    bus.y.dtau_s[0] = drive.K * (drive.dtheta - drive.dq);
    bus.q_d[0] = 0.5;  // set-point [rad]
  };
  sample(0);
  controller->reset(bus);

  // ---- cyclic task: 10 s ---------------------------------------------------------------
  const long ticks = std::lround(10.0 / Ts);
  for (long k = 0; k < ticks; ++k) {
    sample(k);
    controller->step(bus);
    drive.advance(bus.u[0], Ts, 40);  // the hardware until the next tick
  }
  std::printf("theta(10 s) = %.5f rad (set-point 0.5 rad, 20 Nm load; PD alone: 0.1 rad)\n",
              drive.theta);
  const bool ok = std::isfinite(drive.theta) && std::fabs(drive.theta - 0.5) < 2e-3;
  std::printf("%s\n", ok ? "ok" : "FAILED");
  return ok ? 0 : 1;
}
