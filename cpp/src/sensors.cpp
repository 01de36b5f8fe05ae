#include "flexjoint/sensors.hpp"

#include <algorithm>
#include <cmath>

#include "flexjoint/checks.hpp"

namespace flexjoint {

void check_sensor(const SensorParams& p, const std::string& where) {
  check_nonnegative(where + ".theta_resolution", p.theta_resolution, "rad");
  check_nonnegative(where + ".q_resolution", p.q_resolution, "rad");
  check_nonnegative(where + ".theta_noise", p.theta_noise, "rad");
  check_nonnegative(where + ".q_noise", p.q_noise, "rad");
  check_nonnegative(where + ".tau_noise", p.tau_noise, "Nm");
  check_finite(where + ".tau_bias", p.tau_bias, "Nm");
}

// xoshiro256** seeded with splitmix64 (public-domain algorithms by Blackman & Vigna).
void Rng::seed_(std::uint64_t seed) {
  std::uint64_t z = seed;
  for (auto& s : s_) {
    z += 0x9e3779b97f4a7c15ULL;
    std::uint64_t r = z;
    r = (r ^ (r >> 30)) * 0xbf58476d1ce4e5b9ULL;
    r = (r ^ (r >> 27)) * 0x94d049bb133111ebULL;
    s = r ^ (r >> 31);
  }
  has_spare_ = false;
}

static inline std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }

std::uint64_t Rng::next() {
  const std::uint64_t result = rotl(s_[1] * 5, 7) * 9;
  const std::uint64_t t = s_[1] << 17;
  s_[2] ^= s_[0];
  s_[3] ^= s_[1];
  s_[1] ^= s_[2];
  s_[0] ^= s_[3];
  s_[2] ^= t;
  s_[3] = rotl(s_[3], 45);
  return result;
}

double Rng::uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }

double Rng::normal() {
  if (has_spare_) {
    has_spare_ = false;
    return spare_;
  }
  double u1 = uniform();
  while (u1 <= 0.0) u1 = uniform();
  const double u2 = uniform();
  const double r = std::sqrt(-2.0 * std::log(u1));
  const double a = 6.283185307179586 * u2;
  spare_ = r * std::sin(a);
  has_spare_ = true;
  return r * std::cos(a);
}

void SensorBank::configure(const std::vector<SensorParams>& params, double Ts, int delay,
                           std::uint64_t seed) {
  p_ = params;
  n_ = static_cast<int>(params.size());
  Ts_ = Ts;
  delay_ = std::max(0, delay);
  seed_ = seed;
  line_.assign(static_cast<std::size_t>(delay_) + 1, Measurement{});
  for (auto& m : line_) m.resize(n_);
  prev_theta_.setZero(n_);
  prev_q_.setZero(n_);
  prev_tau_.setZero(n_);
  reset();
}

void SensorBank::reset() {
  rng_.seed_(seed_);
  head_ = 0;
  count_ = 0;
  has_prev_ = false;
  for (auto& m : line_) m.resize(n_);
}

static inline double quantise(double x, double res) {
  return res > 0.0 ? res * std::floor(x / res + 0.5) : x;
}

void SensorBank::sample(const double* q, const double* dq, const double* theta,
                        const double* dtheta, const double* tau_s, const double* dtau_s) {
  if (++head_ == static_cast<int>(line_.size())) head_ = 0;
  Measurement& m = line_[head_];
  for (int i = 0; i < n_; ++i) {
    const SensorParams& p = p_[i];
    double th = theta[i], qi = q[i], ts = tau_s[i] + p.tau_bias;
    if (p.theta_noise > 0.0) th += p.theta_noise * rng_.normal();
    if (p.q_noise > 0.0) qi += p.q_noise * rng_.normal();
    if (p.tau_noise > 0.0) ts += p.tau_noise * rng_.normal();
    th = quantise(th, p.theta_resolution);
    qi = quantise(qi, p.q_resolution);
    m.theta[i] = th;
    m.q[i] = qi;
    m.tau_s[i] = ts;
    if (p.exact_velocity) {
      m.dtheta[i] = dtheta[i];
      m.dq[i] = dq[i];
      m.dtau_s[i] = dtau_s[i];
    } else if (has_prev_) {
      m.dtheta[i] = (th - prev_theta_[i]) / Ts_;
      m.dq[i] = (qi - prev_q_[i]) / Ts_;
      m.dtau_s[i] = (ts - prev_tau_[i]) / Ts_;
    } else {
      m.dtheta[i] = 0.0;
      m.dq[i] = 0.0;
      m.dtau_s[i] = 0.0;
    }
    prev_theta_[i] = th;
    prev_q_[i] = qi;
    prev_tau_[i] = ts;
  }
  has_prev_ = true;
  if (count_ <= delay_) ++count_;
}

int SensorBank::read_index() const {
  // Until the delay line has filled, the oldest available sample is returned.
  // (0 <= back <= delay_ < L and 0 <= head_ < L: one wrap at most)
  const int back = std::min(delay_, count_ - 1 < 0 ? 0 : count_ - 1);
  const int i = head_ - back;
  return i < 0 ? i + static_cast<int>(line_.size()) : i;
}

}  // namespace flexjoint
