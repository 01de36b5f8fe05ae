// The bus of the blocks (see block.hpp).
#include "flexjoint/block.hpp"

#include "fj_setpoint.h"
#include "flexjoint/friction_compensation.hpp"

#include <stdexcept>

namespace flexjoint {

// ---- channels -------------------------------------------------------------------------

namespace {
const char* const kChannelNames[channel::count] = {
    "measurement", "reference", "theta_d", "dtheta_d", "ddtheta_d", "tau_d", "dtau_d", "u"};
}  // namespace

std::string channel_names(Channels c) {
  std::string out;
  for (Channels k = 0; k < channel::count; ++k) {
    if (!(c & (1u << k))) continue;
    if (!out.empty()) out += ", ";
    out += kChannelNames[k];
  }
  return out;
}

Channels channel_from_name(const std::string& name) {
  for (Channels k = 0; k < channel::count; ++k)
    if (name == kChannelNames[k]) return 1u << k;
  if (name == "motor_setpoint") return channel::motor_setpoint;
  throw std::invalid_argument("bus channel '" + name + "': expected one of " +
                              channel_names(channel::all) + ", motor_setpoint");
}

// ---- bus ------------------------------------------------------------------------------

void Measurement::resize(int n) {
  for (Vec* v : {&theta, &dtheta, &q, &dq, &tau_s, &dtau_s}) v->setZero(n);
}

void Bus::resize(int n_) {
  n = n_;
  t = 0.0;
  y.resize(n);
  for (Vec* v : {&q_d, &dq_d, &ddq_d, &theta_d, &dtheta_d, &ddtheta_d, &tau_d, &dtau_d, &u, &u_ff})
    v->setZero(n);
}

// ---- set-point source -----------------------------------------------------------------

void SetpointSource::get(const Bus& bus, int i, double Ts, double& th, double& dth, double& ddth,
                         double& td, double& dtd) const {
  // time since the outer block's last tick (both blocks start at t = 0)
  const double dt =
      (outer && extrapolate && hold_ticks > 1) ? static_cast<double>(tick % hold_ticks) * Ts : 0.0;
  fj_setpoint sp;
  fj_setpoint_get(&sp, outer ? 1 : 0, dt, bus.theta_d[i], bus.dtheta_d[i], bus.ddtheta_d[i],
                  bus.tau_d[i], bus.dtau_d[i], bus.q_d[i], bus.dq_d[i], bus.ddq_d[i]);
  th = sp.th;
  dth = sp.dth;
  ddth = sp.ddth;
  td = sp.td;
  dtd = sp.dtd;
}

// ---- set-point followers ------------------------------------------------------------

SetpointFollower::SetpointFollower(int n, int hold_ticks, bool extrapolate,
                                   std::shared_ptr<FrictionCompensator> friction,
                                   const std::string& what)
    : fric_(std::move(friction)) {
  if (n == 0) throw std::invalid_argument(what + ": no joints");
  if (fric_ && fric_->n() != n)
    throw std::invalid_argument(what + ": friction compensation has " + std::to_string(fric_->n()) +
                                " joints, expected " + std::to_string(n));
  if (hold_ticks < 1) throw std::invalid_argument(what + ": hold_ticks must be >= 1");
  sp_.hold_ticks = hold_ticks;
  sp_.extrapolate = extrapolate;
}

void SetpointFollower::configure(double Ts) {
  Block::configure(Ts);
  if (fric_) fric_->configure(Ts);
}

BusContract SetpointFollower::contract() const {
  BusContract c{channel::measurement | channel::reference, 0, channel::u};
  sp_.declare(c);
  return c;
}

void SetpointFollower::connect(Channels available) {
  Block::connect(available);
  sp_.outer = this->available(channel::motor_setpoint);
}

void SetpointFollower::reset(const Bus&) {
  clear_state();
  sp_.tick = 0;
  if (fric_) fric_->reset();
}

// ---- log ------------------------------------------------------------------------------

void LogVisitor::wrapped(const Block& inner) { inner.visit_log(*this); }

namespace {

class NameList final : public LogVisitor {
 public:
  void signal(const char* name, const Vec&) override { names.push_back(prefix + name); }
  void wrapped(const Block& inner) override {
    const std::string outer = prefix;
    prefix += inner.kind() + ".";
    inner.visit_log(*this);
    prefix = outer;
  }
  std::vector<std::string> names;
  std::string prefix;
};

class ValueWriter final : public LogVisitor {
 public:
  ValueWriter(double* out, int n) : out_(out), n_(n) {}
  void signal(const char*, const Vec& values) override {
    eigen_assert(values.size() == n_);
    for (int i = 0; i < n_; ++i) *out_++ = values[i];
  }

 private:
  double* out_;
  int n_;
};

}  // namespace

std::vector<std::string> Block::log_names() const {
  NameList list;
  visit_log(list);
  return list.names;
}

void Block::log(double* out) const {
  ValueWriter w(out, n());
  visit_log(w);
}

}  // namespace flexjoint
