// The multi-rate digital control loop: the continuous plant integrated at the physics
// step h; sensors sampled at the fastest block rate; each block ticks at its own rate
// (an integer multiple of h) in the order added; the motor command is held (ZOH).
#pragma once
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "flexjoint/block.hpp"
#include "flexjoint/plant.hpp"
#include "flexjoint/sensors.hpp"
#include "flexjoint/signal.hpp"

namespace flexjoint {

// The default memory budget of a run's log (and of the sensor delay line): 2 GiB.
constexpr std::uint64_t kDefaultMaxLogBytes = std::uint64_t(1) << 31;

struct SimOptions {
  double h = 1e-4;  // physics step [s], finite and > 0
  Integrator integrator = Integrator::RK4;
  std::int64_t log_every = 1;  // log one sample every log_every physics steps (>= 1)
  double state_bound = 1e6;    // |x_i| above this counts as divergence (> 0, inf allowed)
  std::uint64_t seed = 0;
  int sensor_delay = 0;  // [sensor samples], >= 0
  // run() refuses, before allocating anything, a run whose log would need more bytes
  // (LogBudgetError); the constructor refuses a sensor delay line that would.
  std::uint64_t max_log_bytes = kDefaultMaxLogBytes;
  // Also log the sampled bus (SimLog::bus): what the controllers saw at each tick.
  bool log_bus = false;
  // Log only these series (kLogSeries names) and block signals (a full name
  // "<i>.<kind>.<signal>" or its last part); the others stay empty (no rows).  Empty: log
  // everything.  The times are always logged.
  std::vector<std::string> log_only;
};

// The plant's logged series, in SimLog's order (and the names log_only takes).
inline constexpr const char* kLogSeries[] = {
    "q",     "dq", "theta",        "dtheta",        "z",  "tau_s",
    "tau_f", "u",  "tau_ext_link", "tau_ext_motor", "q_d"};
inline constexpr int kLogSeriesCount = 11;

// Thrown by Simulator::run() when the log of the run would pass SimOptions::max_log_bytes.
class LogBudgetError : public std::invalid_argument {
 public:
  LogBudgetError(const std::string& what, double bytes)
      : std::invalid_argument(what), bytes_(bytes) {}
  double bytes() const { return bytes_; }  // what the log would need

 private:
  double bytes_;
};

// The sampled bus as the controllers saw it, one row per controller tick (every step at
// which a block ticks; with one rate, every sensor sample): the tick's time, then per
// joint the bus fields of kBusFields (compiled_block.hpp) -- the set-point fields only
// when a block writes them -- then the command u at the end of the tick (before the
// feed-forward and the saturation) and the feed-forward u_ff.  Row-major (tick, joint).
struct BusLog {
  std::int64_t samples = 0;
  std::vector<double> t;
  std::vector<std::string> names;           // field names, in the order above
  std::vector<std::vector<double>> values;  // one vector (samples * n) per name
};

// Everything recorded by a run, row-major (sample, joint).
struct SimLog {
  int n = 0;
  std::int64_t samples = 0;
  std::vector<double> t;
  std::vector<double> q, dq, theta, dtheta, z, tau_s, tau_f, u, tau_ext_l, tau_ext_m, q_d;
  std::vector<std::string> block_names;           // "<block index>.<kind>.<signal>"
  std::vector<std::vector<double>> block_values;  // one vector (samples * n) per name
  BusLog bus;                                     // empty unless SimOptions::log_bus
  // divergence
  bool diverged = false;
  double t_diverged = 0.0;
  std::string diverged_state;  // e.g. "dtheta[2] = nan"
  std::int64_t steps_done = 0;
};

class Simulator {
 public:
  Simulator(std::unique_ptr<Plant> plant, std::vector<SensorParams> sensors, SimOptions opt);
  int n() const { return plant_->n(); }
  Plant& plant() { return *plant_; }
  // Adds a block ticking every `period_steps` physics steps, after the blocks already
  // added.  Checks the bus contract: every channel the block needs must be always provided
  // or written by a block before it, and it must not write a channel that a block before
  // it reads; throws std::invalid_argument naming the blocks and the channels.
  void add_block(std::shared_ptr<Block> block, int period_steps);
  void set_reference(int joint, Signal s);
  void set_external_torque(int joint, bool motor_side, Signal s);
  void set_feedforward(int joint, Signal s);
  void set_initial_state(const Vec& x0);
  // SimOptions::log_only, for the runs from here on.
  void set_log_only(std::vector<std::string> names) { opt_.log_only = std::move(names); }
  // Runs for `duration` seconds (finite, > 0) from t = 0 (resets everything first).
  // Throws LogBudgetError before allocating anything when the log would need more than
  // SimOptions::max_log_bytes (log_bytes()).
  SimLog run(double duration);
  // Physics steps of a run of `duration` seconds, and the bytes of its log (all the
  // samples, the plant's signals and the blocks' ones); both throw std::invalid_argument
  // for a duration that is not finite and > 0 or whose step count passes 2^62.
  std::int64_t run_steps(double duration) const;
  double log_bytes(double duration) const;
  const SimOptions& options() const { return opt_; }
  // Lower-level API for benchmarks and real-time style use.
  void reset();
  void step();  // one physics step
  double time() const { return t_; }
  const Vec& state() const { return x_; }
  const Bus& bus() const { return bus_; }
  const std::vector<std::shared_ptr<Block>>& blocks() const { return blocks_; }
  // Swaps block `index` for another one built for the same n (keeps its period; the
  // new block is not configured again).  For instrumentation (tick timing) only.
  void replace_block(std::size_t index, std::shared_ptr<Block> block);

 private:
  friend class BatchSimulator;  // batch.hpp: steps many runs' plants together
  void tick_controllers();
  void prepare_inputs();
  void integrate();
  void record(SimLog& log, std::int64_t row);
  // Allocates every series of the log of a run of `steps` physics steps (after reset();
  // run() and the batched engine), and hands the sampled-bus log over at the end.
  void open_log(SimLog& log, std::int64_t steps);
  void close_log(SimLog& log);
  // Rows of the sampled-bus log of a run of `steps` steps (0 unless log_bus), the fields
  // it holds per joint, and one row written at the end of a tick.
  std::int64_t bus_log_rows(std::int64_t steps) const;
  std::size_t bus_log_fields() const;
  void record_bus();
  // False when a state value is not finite or beyond the bound (after each step); then
  // report_divergence() writes the first such value into the log.
  bool state_ok() const;
  void report_divergence(SimLog& log) const;
  std::unique_ptr<Plant> plant_;
  std::vector<SensorParams> sensor_params_;
  SimOptions opt_;
  SensorBank sensors_;
  std::vector<std::shared_ptr<Block>> blocks_;
  std::vector<Channels> available_;  // bus channels each block sees (Block::connect)
  std::vector<int> periods_;
  int sensor_period_ = 1;
  // Step index of each block's next tick and of the next sensor sample (counters instead
  // of a 64-bit modulo per step on the hot path).
  std::vector<long> next_tick_;
  long next_sample_ = 0;
  std::vector<Signal> ref_, ext_l_, ext_m_, ff_;
  Vec x0_, x_;
  Bus bus_;
  PlantInputs in_;
  PlantOutputs out_;
  Vec u_held_;
  std::vector<std::size_t> log_counts_;  // signals each block logs (set by open_log())
  // what open_log() chose of SimOptions::log_only: the plant series (bit k: kLogSeries[k])
  // and, per block, the indices of its signals in the log (-1: not logged)
  unsigned log_series_ = 0;
  std::vector<std::vector<int>> log_pick_;
  std::vector<double> log_buf_;
  BusLog bus_log_;           // filled during run() when log_bus (moved into the SimLog)
  bool bus_log_on_ = false;  // set by open_log(), cleared by reset() and close_log()
  long k_ = 0;               // physics step counter
  double t_ = 0.0;
};

}  // namespace flexjoint
