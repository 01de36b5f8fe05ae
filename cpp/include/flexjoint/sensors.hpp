// Sensors of the digital controller: motor encoder, link encoder and joint-torque sensor,
// each with resolution (encoders), noise and bias (JTS), and one delay (all channels) in
// samples of the sensor rate (the fastest controller rate).  Noise is drawn from a seeded generator
// of our own (xoshiro256** + Box-Muller) so results are identical across platforms.
#pragma once
#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "flexjoint/block.hpp"

namespace flexjoint {

struct SensorParams {
  double theta_resolution = 0.0;  // motor encoder quantum [rad], 0 = ideal
  double q_resolution = 0.0;      // link encoder quantum [rad], 0 = ideal
  double theta_noise = 0.0;       // std of motor encoder noise [rad]
  double q_noise = 0.0;           // std of link encoder noise [rad]
  double tau_noise = 0.0;         // std of JTS noise [Nm]
  double tau_bias = 0.0;          // JTS bias [Nm]
  bool exact_velocity = true;     // else backward differences of the sampled angles
};

// Throws std::invalid_argument naming the field ("<where>.q_noise: got -1, expected a finite
// non-negative number [rad]") unless resolutions and noises are finite and >= 0 and the bias
// is finite.
void check_sensor(const SensorParams& p, const std::string& where);

class Rng {
 public:
  explicit Rng(std::uint64_t seed = 0) { seed_(seed); }
  void seed_(std::uint64_t seed);
  std::uint64_t next();
  double uniform();  // [0, 1)
  double normal();

 private:
  std::uint64_t s_[4];
  bool has_spare_ = false;
  double spare_ = 0.0;
};

class SensorBank {
 public:
  void configure(const std::vector<SensorParams>& params, double Ts, int delay, std::uint64_t seed);
  void reset();
  // Sample the true state (one sensor period) into the delay line: n values from each
  // pointer (the plant's state vector holds q, dq, theta, dtheta one after the other).
  void sample(const double* q, const double* dq, const double* theta, const double* dtheta,
              const double* tau_s, const double* dtau_s);
  // The delayed measurement as seen by the controller.
  const Measurement& read() const { return line_[read_index()]; }
  int n() const { return n_; }

 private:
  int read_index() const;
  std::vector<SensorParams> p_;
  int n_ = 0;
  double Ts_ = 0.0;
  std::uint64_t seed_ = 0;
  Rng rng_;
  std::vector<Measurement> line_;  // ring buffer of max(delay)+1 samples
  int head_ = 0, count_ = 0, delay_ = 0;
  Vec prev_theta_, prev_q_, prev_tau_;
  bool has_prev_ = false;
};

}  // namespace flexjoint
