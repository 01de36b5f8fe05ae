#include "flexjoint/simulator.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

#include "flexjoint/checks.hpp"
#include "flexjoint/compiled_block.hpp"

namespace flexjoint {

Simulator::Simulator(std::unique_ptr<Plant> plant, std::vector<SensorParams> sensors,
                     SimOptions opt)
    : plant_(std::move(plant)), sensor_params_(std::move(sensors)), opt_(opt) {
  if (!plant_) throw std::invalid_argument("plant: null");
  const int n = plant_->n();
  check_positive("h", opt_.h, "s");
  if (opt_.log_every < 1)
    throw std::invalid_argument("log_every: got " + std::to_string(opt_.log_every) +
                                ", expected an integer >= 1");
  if (!(opt_.state_bound > 0.0))
    bad_parameter("state_bound", opt_.state_bound, "a positive number (inf: no bound)");
  if (opt_.sensor_delay < 0)
    throw std::invalid_argument("sensor_delay: got " + std::to_string(opt_.sensor_delay) +
                                ", expected an integer >= 0 [samples]");
  // the delay line holds sensor_delay + 1 measurements of 6 signals per joint
  const double line_bytes = (static_cast<double>(opt_.sensor_delay) + 1.0) * 6.0 * n * 8.0;
  if (line_bytes > static_cast<double>(opt_.max_log_bytes))
    throw std::invalid_argument("sensor_delay: got " + std::to_string(opt_.sensor_delay) +
                                ", expected a delay line within the memory budget of " +
                                std::to_string(opt_.max_log_bytes) + " bytes (it would need " +
                                fmt_number(line_bytes) + " bytes)");
  if (sensor_params_.size() != static_cast<std::size_t>(n))
    throw std::invalid_argument("sensors: expected " + std::to_string(n) +
                                " entries (one per joint), got " +
                                std::to_string(sensor_params_.size()));
  ref_.assign(n, Signal{});
  ext_l_.assign(n, Signal{});
  ext_m_.assign(n, Signal{});
  ff_.assign(n, Signal{});
  x0_.setZero(5 * n);
  x_.setZero(5 * n);
  bus_.resize(n);
  in_.resize(n);
  out_.resize(n);
  u_held_.setZero(n);
  for (std::size_t i = 0; i < sensor_params_.size(); ++i)
    check_sensor(sensor_params_[i], "sensors[" + std::to_string(i) + "]");
}

void Simulator::add_block(std::shared_ptr<Block> block, int period_steps) {
  if (!block) throw std::invalid_argument("block: null");
  if (period_steps < 1) throw std::invalid_argument("block period must be >= 1 physics step");
  if (block->n() != n())
    throw std::invalid_argument("block '" + block->kind() + "' was built for " +
                                std::to_string(block->n()) + " joints, the robot has " +
                                std::to_string(n()));
  // The bus contract: blocks run in the order added, so a block sees the channels that are
  // always provided and those written by the blocks before it.
  const BusContract c = block->contract();
  Channels available = channel::always_provided;
  for (const auto& b : blocks_) available |= b->contract().writes;
  const std::string self = "block " + std::to_string(blocks_.size()) + " '" + block->kind() + "'";
  if (const Channels missing = c.reads & ~available)
    throw std::invalid_argument(self + " reads " + channel_names(missing) +
                                " from the bus, but no block before it writes " +
                                (missing & (missing - 1) ? "them" : "it") +
                                " (blocks run in the order given: add the outer block that "
                                "writes the set-point, e.g. cascade_outer, before it)");
  for (std::size_t i = 0; i < blocks_.size(); ++i) {
    const BusContract e = blocks_[i]->contract();
    if (const Channels late = c.writes & (e.reads | e.optional) & ~available_[i])
      throw std::invalid_argument(
          self + " writes " + channel_names(late) + ", which block " + std::to_string(i) + " '" +
          blocks_[i]->kind() +
          "' before it reads (blocks run in the order given: add the block that writes the "
          "set-point before the blocks that read it)");
  }
  block->configure(period_steps * opt_.h);
  block->connect(available);
  blocks_.push_back(std::move(block));
  available_.push_back(available);
  periods_.push_back(period_steps);
  // first step index k >= k_ with k % period == 0
  next_tick_.push_back((k_ + period_steps - 1) / period_steps * period_steps);
  sensor_period_ = *std::min_element(periods_.begin(), periods_.end());
  next_sample_ = (k_ + sensor_period_ - 1) / sensor_period_ * sensor_period_;
}

void Simulator::replace_block(std::size_t index, std::shared_ptr<Block> block) {
  if (index >= blocks_.size()) throw std::invalid_argument("block index out of range");
  if (!block || block->n() != n()) throw std::invalid_argument("block: wrong size or null");
  blocks_[index] = std::move(block);
}

static void check_joint(int j, int n) {
  if (j < 0 || j >= n) throw std::invalid_argument("joint index out of range");
}

void Simulator::set_reference(int j, Signal s) {
  check_joint(j, n());
  ref_[j] = std::move(s);
}
void Simulator::set_external_torque(int j, bool motor_side, Signal s) {
  check_joint(j, n());
  (motor_side ? ext_m_ : ext_l_)[j] = std::move(s);
}
void Simulator::set_feedforward(int j, Signal s) {
  check_joint(j, n());
  ff_[j] = std::move(s);
}
void Simulator::set_initial_state(const Vec& x0) {
  check_length("set_initial_state: x0", x0.size(), 5 * n(), "5 per joint: q, dq, theta, dtheta, z");
  x0_ = x0;
}

void Simulator::reset() {
  x_ = x0_;
  k_ = 0;
  t_ = 0.0;
  u_held_.setZero();
  sensors_.configure(sensor_params_, sensor_period_ * opt_.h, opt_.sensor_delay, opt_.seed);
  bus_.resize(n());
  std::fill(next_tick_.begin(), next_tick_.end(), 0L);
  next_sample_ = 0;
  bus_log_on_ = false;
  for (auto& b : blocks_) b->reset(bus_);
}

void Simulator::tick_controllers() {
  const int n = this->n();
  bool any = false;
  // Equivalent to k_ % period == 0 (k_ counts up from 0 after reset()).
  if (blocks_.empty()) {
    // No controller: nothing reads the sensors; a feed-forward (open-loop) torque is
    // then sampled at the physics rate.
    for (int i = 0; i < n; ++i) u_held_[i] = ff_[i].empty() ? 0.0 : ff_[i].value(t_);
    return;
  }
  if (k_ == next_sample_) {
    next_sample_ += sensor_period_;
    plant_->joint_torques(x_, out_);  // what the sensors read (not the friction)
    const double* x = x_.data();
    sensors_.sample(x, x + n, x + 2 * n, x + 3 * n, out_.tau_s.data(), out_.dtau_s.data());
  }
  for (std::size_t b = 0; b < blocks_.size(); ++b) {
    if (k_ != next_tick_[b]) continue;
    next_tick_[b] += periods_[b];
    if (!any) {
      any = true;
      bus_.t = t_;
      bus_.y = sensors_.read();
      for (int i = 0; i < n; ++i) {
        const SignalValue r = ref_[i].eval(t_);
        bus_.q_d[i] = r.y;
        bus_.dq_d[i] = r.dy;
        bus_.ddq_d[i] = r.ddy;
        bus_.u_ff[i] = ff_[i].empty() ? 0.0 : ff_[i].value(t_);
      }
    }
    bus_.t = t_;
    blocks_[b]->step(bus_);
  }
  if (any) {
    u_held_ = bus_.u + bus_.u_ff;
    if (bus_log_on_) record_bus();
  }
}

std::int64_t Simulator::bus_log_rows(std::int64_t steps) const {
  if (!opt_.log_bus || blocks_.empty()) return 0;
  // the blocks tick at the multiples of their periods in k = 0..steps (the last one with
  // the log's last sample): every multiple of the shortest period when the others are
  // multiples of it, else at most the multiples of each period, one row a step
  const int p = *std::min_element(periods_.begin(), periods_.end());
  std::int64_t rows = steps / p + 1;
  if (std::any_of(periods_.begin(), periods_.end(), [p](int per) { return per % p != 0; })) {
    rows = 0;
    for (int per : periods_) rows += steps / per + 1;
    rows = std::min<std::int64_t>(rows, steps + 1);
  }
  return rows;
}

std::size_t Simulator::bus_log_fields() const {
  Channels written = 0;
  for (const auto& b : blocks_) written |= b->contract().writes;
  // the measurement and reference fields, the set-point ones when a block writes them,
  // then u and u_ff
  const std::size_t bus = (written & channel::motor_setpoint) ? kBusFieldCount : 9;
  return bus + 2;
}

void Simulator::record_bus() {
  BusLog& b = bus_log_;
  if (b.samples >= static_cast<std::int64_t>(b.t.size())) return;  // (step() after a run)
  const int n = this->n();
  const std::size_t row = static_cast<std::size_t>(b.samples++);
  const std::size_t o = row * static_cast<std::size_t>(n);
  b.t[row] = bus_.t;
  const auto fields = bus_fields(bus_);
  const std::size_t m = b.values.size() - 2;
  for (std::size_t f = 0; f < m; ++f) {
    const Vec& v = *fields[f];
    double* out = b.values[f].data() + o;
    for (int i = 0; i < n; ++i) out[i] = v[i];
  }
  double* u = b.values[m].data() + o;
  double* ff = b.values[m + 1].data() + o;
  for (int i = 0; i < n; ++i) {
    u[i] = bus_.u[i];
    ff[i] = bus_.u_ff[i];
  }
}

void Simulator::prepare_inputs() {
  const int n = this->n();
  tick_controllers();
  plant_->saturate(u_held_, in_.tau_m);
  // External torques at the start, middle and end of the step (the RK4 stage times).
  // The end value is the left limit, so that a jump exactly on the grid belongs to the
  // next step, as it does for the zero-order-held motor torque.
  const double h = opt_.h;
  const double t_mid = t_ + 0.5 * h, t_end = t_ + h * (1.0 - 1e-9);
  bool varying = false;
  const double ts[3] = {t_, t_mid, t_end};
  double y[3];
  for (int i = 0; i < n; ++i) {
    if (!ext_l_[i].empty()) {
      ext_l_[i].values3(ts, y);
      in_.tau_ext_l[i] = y[0];
      in_.tau_ext_l_mid[i] = y[1];
      in_.tau_ext_l_end[i] = y[2];
      varying = true;
    }
    if (!ext_m_[i].empty()) {
      ext_m_[i].values3(ts, y);
      in_.tau_ext_m[i] = y[0];
      in_.tau_ext_m_mid[i] = y[1];
      in_.tau_ext_m_end[i] = y[2];
      varying = true;
    }
  }
  in_.ext_varying = varying;
}

void Simulator::integrate() {
  plant_->step(opt_.integrator, opt_.h, in_, x_);
  ++k_;
  t_ = static_cast<double>(k_) * opt_.h;
}

void Simulator::step() {
  prepare_inputs();
  integrate();
}

namespace {
// The log's plant series in kLogSeries order.
std::array<std::vector<double>*, kLogSeriesCount> log_series(SimLog& log) {
  return {&log.q,     &log.dq, &log.theta,     &log.dtheta,    &log.z,  &log.tau_s,
          &log.tau_f, &log.u,  &log.tau_ext_l, &log.tau_ext_m, &log.q_d};
}
}  // namespace

void Simulator::record(SimLog& log, std::int64_t row) {
  const int n = this->n();
  log.t[row] = t_;
  const std::size_t o = static_cast<std::size_t>(row) * n;
  const unsigned pick = log_series_;
  if (pick & 0x60u) plant_->outputs(x_, out_);  // (tau_s, tau_f)
  const Vec* src[kLogSeriesCount] = {nullptr,        nullptr,        nullptr,     nullptr,
                                     nullptr,        &out_.tau_s,    &out_.tau_f, &in_.tau_m,
                                     &in_.tau_ext_l, &in_.tau_ext_m, &bus_.q_d};
  const auto dst = log_series(log);
  for (int k = 0; k < kLogSeriesCount; ++k) {
    if (!(pick >> k & 1u)) continue;
    double* out = dst[k]->data() + o;
    const double* in = k < 5 ? x_.data() + k * n : src[k]->data();
    for (int i = 0; i < n; ++i) out[i] = in[i];
  }
  std::size_t col = 0;
  for (std::size_t bi = 0; bi < blocks_.size(); ++bi) {
    const std::vector<int>& take = log_pick_[bi];
    if (take.empty()) continue;  // (a block none of whose signals are logged)
    log_buf_.resize(log_counts_[bi] * n);
    blocks_[bi]->log(log_buf_.data());
    const double* buf = log_buf_.data();
    for (std::size_t s = 0; s < take.size(); ++s) {
      if (take[s] < 0) continue;
      double* out = log.block_values[col++].data() + o;
      for (int i = 0; i < n; ++i) out[i] = buf[s * n + i];
    }
  }
}

bool Simulator::state_ok() const {
  // |v| <= min(state_bound, DBL_MAX) holds exactly for the finite values within the
  // bound: one comparison per value and one branch per step.
  const double lim = std::min(opt_.state_bound, std::numeric_limits<double>::max());
  const double* x = x_.data();
  bool ok = true;
  for (int j = 0, N = 5 * n(); j < N; ++j) ok &= std::fabs(x[j]) <= lim;
  return ok;
}

void Simulator::report_divergence(SimLog& log) const {
  const int n = this->n();
  static const char* names[] = {"q", "dq", "theta", "dtheta", "z"};
  for (int j = 0; j < 5 * n; ++j) {
    const double v = x_[j];
    if (!std::isfinite(v) || std::fabs(v) > opt_.state_bound) {
      char buf[128];
      std::snprintf(buf, sizeof buf, "%s[%d] = %g", names[j / n], j % n, v);
      log.diverged = true;
      log.t_diverged = t_;
      log.diverged_state = buf;
      return;
    }
  }
}

std::int64_t Simulator::run_steps(double duration) const {
  check_positive("duration", duration, "s");
  const double steps = std::nearbyint(duration / opt_.h);
  if (!(steps <= 0x1p62))
    throw std::invalid_argument("duration: got " + fmt_number(duration) + " s, expected at most " +
                                "2^62 physics steps of h = " + fmt_number(opt_.h) + " s");
  return static_cast<std::int64_t>(steps);
}

double Simulator::log_bytes(double duration) const {
  const std::int64_t steps = run_steps(duration);
  const double samples = static_cast<double>(steps / opt_.log_every + 1);
  std::size_t names = 0;
  for (const auto& b : blocks_) names += b->log_names().size();
  // t, then 11 plant signals and every block signal per joint
  const double per_sample = 1.0 + (11.0 + static_cast<double>(names)) * n();
  // the sampled bus: t, then its fields per joint, at each tick
  const double bus_rows = static_cast<double>(bus_log_rows(steps));
  const double per_tick = bus_rows > 0 ? 1.0 + static_cast<double>(bus_log_fields()) * n() : 0.0;
  return (samples * per_sample + bus_rows * per_tick) * sizeof(double);
}

SimLog Simulator::run(double duration) {
  const std::int64_t steps = run_steps(duration);
  const double bytes = log_bytes(duration);
  if (bytes > static_cast<double>(opt_.max_log_bytes)) {
    const std::int64_t rows = steps / opt_.log_every + 1;
    throw LogBudgetError(
        "duration: got " + fmt_number(duration) + " s with h = " + fmt_number(opt_.h) +
            " s and log_every = " + std::to_string(opt_.log_every) + " (" + std::to_string(rows) +
            " samples, a log of " + fmt_number(bytes) +
            " bytes), expected a log within the memory budget of " +
            std::to_string(opt_.max_log_bytes) + " bytes (shorten the run or raise log_every)",
        bytes);
  }
  reset();
  SimLog log;
  open_log(log, steps);
  const std::int64_t samples = steps / opt_.log_every + 1;
  // Row k holds the state at t_k and the inputs applied on [t_k, t_k + h).
  std::int64_t row = 0;
  bool ok = true;
  std::int64_t next_log = 0;  // k % log_every == 0 without a division per step
  for (std::int64_t k = 0; k < steps; ++k) {
    prepare_inputs();
    if (k == next_log) {
      next_log += opt_.log_every;
      record(log, row++);
    }
    integrate();
    if (!state_ok()) {
      report_divergence(log);
      ok = false;
      break;
    }
  }
  if (ok && row < samples) {
    prepare_inputs();
    record(log, row++);
  }
  log.samples = row;
  log.steps_done = k_;
  close_log(log);
  return log;
}

void Simulator::open_log(SimLog& log, std::int64_t steps) {
  const int n = this->n();
  const std::int64_t samples = steps / opt_.log_every + 1;
  const std::size_t cells = static_cast<std::size_t>(samples) * static_cast<std::size_t>(n);
  log.n = n;
  log.t.assign(static_cast<std::size_t>(samples), 0.0);
  // log_only: a name is logged when it is asked for, a block signal also by its last part
  const std::vector<std::string>& only = opt_.log_only;
  auto wanted = [&only](const std::string& full, const std::string& last) {
    if (only.empty()) return true;
    for (const std::string& w : only)
      if (w == full || w == last) return true;
    return false;
  };
  const auto series = log_series(log);
  log_series_ = 0;
  for (int k = 0; k < kLogSeriesCount; ++k) {
    const bool on = wanted(kLogSeries[k], kLogSeries[k]);
    if (on) log_series_ |= 1u << k;
    series[k]->assign(on ? cells : 0, 0.0);
  }
  log_counts_.clear();
  log_pick_.assign(blocks_.size(), {});
  for (std::size_t b = 0; b < blocks_.size(); ++b) {
    const auto names = blocks_[b]->log_names();
    log_counts_.push_back(names.size());
    std::vector<int> take;
    bool any = false;
    for (const auto& s : names) {
      const std::string full = std::to_string(b) + "." + blocks_[b]->kind() + "." + s;
      if (wanted(full, s)) {
        take.push_back(static_cast<int>(log.block_names.size()));
        log.block_names.push_back(full);
        any = true;
      } else {
        take.push_back(-1);
      }
    }
    if (any) log_pick_[b] = std::move(take);
  }
  log.block_values.assign(log.block_names.size(), std::vector<double>(cells, 0.0));
  bus_log_ = BusLog{};
  const std::int64_t rows = bus_log_rows(steps);
  if (rows > 0) {
    const std::size_t fields = bus_log_fields();
    for (std::size_t f = 0; f + 2 < fields; ++f) bus_log_.names.emplace_back(kBusFields[f]);
    bus_log_.names.emplace_back("u");
    bus_log_.names.emplace_back("u_ff");
    bus_log_.t.assign(static_cast<std::size_t>(rows), 0.0);
    bus_log_.values.assign(fields, std::vector<double>(static_cast<std::size_t>(rows) * n, 0.0));
    bus_log_on_ = true;
  }
}

void Simulator::close_log(SimLog& log) {
  bus_log_on_ = false;
  // the rows written (fewer than allocated after a divergence or for unrelated rates)
  const std::size_t rows = static_cast<std::size_t>(bus_log_.samples);
  bus_log_.t.resize(rows);
  for (auto& v : bus_log_.values) v.resize(rows * static_cast<std::size_t>(n()));
  log.bus = std::move(bus_log_);
  bus_log_ = BusLog{};
}

}  // namespace flexjoint
