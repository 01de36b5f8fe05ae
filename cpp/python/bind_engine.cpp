// Binding of the engine: the bus, the block base class and the basic blocks, drive and
// sensor parameters, the simulator (block.hpp, basic_blocks.hpp, plant.hpp, sensors.hpp,
// simulator.hpp).
#include <nanobind/eigen/dense.h>
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/function.h>
#include <nanobind/stl/shared_ptr.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include <chrono>
#include <stdexcept>

#include "bind.hpp"
#include "flexjoint/basic_blocks.hpp"
#include "flexjoint/simulator.hpp"

using namespace nb::literals;
using namespace flexjoint;

namespace {

using Array = nb::ndarray<nb::numpy, double>;

// Hands a row-major (samples x n) buffer over to a numpy array, without a copy: the array
// owns the vector's memory from here on (the first rows * cols values; a longer vector,
// after a divergence, keeps its unused tail until the array goes).
nb::object to_numpy(std::vector<double>&& v, std::size_t rows, std::size_t cols) {
  if (v.size() < rows * (cols == 0 ? 1 : cols)) rows = 0;  // a series not logged (log_only)
  auto* owned = new std::vector<double>(std::move(v));
  if (owned->capacity() == 0) owned->reserve(1);  // (an empty log: still a valid pointer)
  nb::capsule owner(owned, [](void* p) noexcept { delete static_cast<std::vector<double>*>(p); });
  double* data = owned->data();
  if (cols == 0) return nb::cast(Array(data, {rows}, owner));
  return nb::cast(Array(data, {rows, cols}, owner));
}

nb::dict log_to_dict(SimLog&& log) {
  nb::dict d;
  const std::size_t S = log.samples, n = log.n;
  d["t"] = to_numpy(std::move(log.t), S, 0);
  d["q"] = to_numpy(std::move(log.q), S, n);
  d["dq"] = to_numpy(std::move(log.dq), S, n);
  d["theta"] = to_numpy(std::move(log.theta), S, n);
  d["dtheta"] = to_numpy(std::move(log.dtheta), S, n);
  d["z"] = to_numpy(std::move(log.z), S, n);
  d["tau_s"] = to_numpy(std::move(log.tau_s), S, n);
  d["tau_f"] = to_numpy(std::move(log.tau_f), S, n);
  d["u"] = to_numpy(std::move(log.u), S, n);
  d["tau_ext_link"] = to_numpy(std::move(log.tau_ext_l), S, n);
  d["tau_ext_motor"] = to_numpy(std::move(log.tau_ext_m), S, n);
  d["q_d"] = to_numpy(std::move(log.q_d), S, n);
  nb::dict blocks;
  for (std::size_t i = 0; i < log.block_names.size(); ++i)
    blocks[nb::str(log.block_names[i].c_str())] = to_numpy(std::move(log.block_values[i]), S, n);
  d["blocks"] = blocks;
  // the sampled bus (SimOptions::log_bus): empty without it
  nb::dict bus;
  const std::size_t B = static_cast<std::size_t>(log.bus.samples);
  if (!log.bus.names.empty()) {
    bus["t"] = to_numpy(std::move(log.bus.t), B, 0);
    for (std::size_t i = 0; i < log.bus.names.size(); ++i)
      bus[nb::str(log.bus.names[i].c_str())] = to_numpy(std::move(log.bus.values[i]), B, n);
  }
  d["bus"] = bus;
  d["diverged"] = log.diverged;
  d["t_diverged"] = log.t_diverged;
  d["diverged_state"] = log.diverged_state;
  d["steps_done"] = log.steps_done;
  return d;
}

// Forwards to a block and records the wall time of each step() call (tick timing).
class TimingBlock final : public Block {
 public:
  TimingBlock(std::shared_ptr<Block> inner, double* out, long capacity)
      : inner_(std::move(inner)), out_(out), cap_(capacity) {
    Ts_ = inner_->Ts();
  }
  std::string kind() const override { return inner_->kind(); }
  int n() const override { return inner_->n(); }
  void reset(const Bus& bus) override { inner_->reset(bus); }
  void step(Bus& bus) override {
    const auto t0 = std::chrono::steady_clock::now();
    inner_->step(bus);
    const auto t1 = std::chrono::steady_clock::now();
    if (count_ < cap_) out_[count_++] = std::chrono::duration<double>(t1 - t0).count();
  }
  void visit_log(LogVisitor& v) const override { inner_->visit_log(v); }
  BusContract contract() const override { return inner_->contract(); }
  void connect(Channels available) override { inner_->connect(available); }
  long count() const { return count_; }

 private:
  std::shared_ptr<Block> inner_;
  double* out_;
  long cap_, count_ = 0;
};

// The names of the channels in c, one per channel.
std::vector<std::string> channel_list(Channels c) {
  std::vector<std::string> out;
  for (Channels k = 0; k < channel::count; ++k)
    if (c & (1u << k)) out.push_back(channel_names(1u << k));
  return out;
}

constexpr const char* kStateMeaning = "5 per joint: q, dq, theta, dtheta, z";

}  // namespace

void bind_engine(nb::module_& m) {
  nb::exception<LogBudgetError>(m, "LogBudgetError", PyExc_ValueError);
  m.attr("DEFAULT_MAX_LOG_BYTES") = kDefaultMaxLogBytes;
  nb::class_<Bus>(m, "Bus")
      .def_ro("n", &Bus::n)
      .def_ro("t", &Bus::t)
      .def_prop_ro("theta", [](const Bus& b) { return Vec(b.y.theta); })
      .def_prop_ro("dtheta", [](const Bus& b) { return Vec(b.y.dtheta); })
      .def_prop_ro("q", [](const Bus& b) { return Vec(b.y.q); })
      .def_prop_ro("dq", [](const Bus& b) { return Vec(b.y.dq); })
      .def_prop_ro("tau_s", [](const Bus& b) { return Vec(b.y.tau_s); })
      .def_prop_ro("dtau_s", [](const Bus& b) { return Vec(b.y.dtau_s); })
      .def_prop_ro("q_d", [](const Bus& b) { return Vec(b.q_d); })
      .def_prop_ro("dq_d", [](const Bus& b) { return Vec(b.dq_d); })
      .def_prop_ro("ddq_d", [](const Bus& b) { return Vec(b.ddq_d); })
      .def_prop_ro("theta_d", [](const Bus& b) { return Vec(b.theta_d); })
      .def_prop_ro("tau_d", [](const Bus& b) { return Vec(b.tau_d); })
      .def_prop_rw(
          "u", [](const Bus& b) { return Vec(b.u); },
          [](Bus& b, const Vec& u) {
            check_length("controller output u", u.size(), b.n);
            b.u = u;
          });

  nb::class_<Block>(m, "Block")
      .def_prop_ro("kind", &Block::kind)
      .def_prop_ro("n", &Block::n)
      .def_prop_ro("Ts", &Block::Ts)
      .def("log_names", &Block::log_names)
      .def_prop_ro(
          "reads", [](const Block& b) { return channel_list(b.contract().reads); },
          "Bus channels the block needs (always provided, or written by a block before it).")
      .def_prop_ro(
          "optional_reads", [](const Block& b) { return channel_list(b.contract().optional); },
          "Bus channels the block uses when a block before it writes them.")
      .def_prop_ro(
          "writes", [](const Block& b) { return channel_list(b.contract().writes); },
          "Bus channels the block writes.");

  nb::class_<OpenLoop, Block>(m, "OpenLoop").def(nb::init<int>(), "n"_a);
  nb::class_<CallbackBlock, Block>(m, "CallbackBlock")
      .def(
          "__init__",
          [](CallbackBlock* self, int n, nb::callable fn, const std::vector<std::string>& reads) {
            Channels r = 0;
            for (const auto& name : reads) r |= channel_from_name(name);
            new (self) CallbackBlock(
                n,
                [fn](Bus& bus) {
                  nb::gil_scoped_acquire g;
                  fn(nb::cast(&bus, nb::rv_policy::reference));
                },
                r);
          },
          "n"_a, "fn"_a, "reads"_a = std::vector<std::string>{},
          "fn(bus) sets bus.u; `reads`: bus channels (e.g. 'tau_d') it needs from a block "
          "before it.");

  nb::class_<DriveParams>(m, "DriveParams")
      .def(nb::init<>())
      .def_rw("B", &DriveParams::B)
      .def_rw("K", &DriveParams::K)
      .def_rw("D", &DriveParams::D)
      .def_rw("tau_max", &DriveParams::tau_max);
  nb::class_<SensorParams>(m, "SensorParams")
      .def(nb::init<>())
      .def_rw("theta_resolution", &SensorParams::theta_resolution)
      .def_rw("q_resolution", &SensorParams::q_resolution)
      .def_rw("theta_noise", &SensorParams::theta_noise)
      .def_rw("q_noise", &SensorParams::q_noise)
      .def_rw("tau_noise", &SensorParams::tau_noise)
      .def_rw("tau_bias", &SensorParams::tau_bias)
      .def_rw("exact_velocity", &SensorParams::exact_velocity);

  nb::enum_<Integrator>(m, "Integrator")
      .value("rk4", Integrator::RK4)
      .value("semi_implicit", Integrator::SemiImplicit);

  nb::class_<Simulator>(m, "Simulator")
      .def(
          "__init__",
          [](Simulator* self, const LinkModel& link, const std::vector<DriveParams>& drives,
             const std::vector<FrictionParams>& friction, const std::vector<SensorParams>& sensors,
             double h, Integrator integrator, std::int64_t log_every, double state_bound,
             std::uint64_t seed, int sensor_delay, std::uint64_t max_log_bytes, bool log_bus) {
            SimOptions o;
            o.log_bus = log_bus;
            o.max_log_bytes = max_log_bytes;
            o.h = h;
            o.integrator = integrator;
            o.log_every = log_every;
            o.state_bound = state_bound;
            o.seed = seed;
            o.sensor_delay = sensor_delay;
            auto plant = std::make_unique<Plant>(link.clone(), drives, friction);
            new (self) Simulator(std::move(plant), sensors, o);
          },
          "link"_a, "drives"_a, "friction"_a, "sensors"_a, "h"_a, "integrator"_a, "log_every"_a,
          "state_bound"_a, "seed"_a, "sensor_delay"_a, "max_log_bytes"_a = kDefaultMaxLogBytes,
          "log_bus"_a = false)
      .def_prop_ro("n", &Simulator::n)
      .def("add_block", &Simulator::add_block, "block"_a, "period_steps"_a)
      .def("set_reference", &Simulator::set_reference, "joint"_a, "signal"_a)
      .def("set_external_torque", &Simulator::set_external_torque, "joint"_a, "motor_side"_a,
           "signal"_a)
      .def("set_feedforward", &Simulator::set_feedforward, "joint"_a, "signal"_a)
      .def("set_initial_state", &Simulator::set_initial_state, "x0"_a)
      .def("set_log_only", &Simulator::set_log_only, "names"_a,
           "Log only these series and block signals (full name or last part) from the next "
           "run on; the others come back with no rows.  [] logs everything.")
      .def(
          "run",
          [](Simulator& s, double duration) {
            SimLog log;
            {
              nb::gil_scoped_release r;
              log = s.run(duration);
            }
            return log_to_dict(std::move(log));
          },
          "duration"_a,
          "Runs from t = 0; LogBudgetError (a ValueError) before anything is allocated when "
          "the log would pass max_log_bytes.")
      .def("log_bytes", &Simulator::log_bytes, "duration"_a,
           "Bytes of the log of a run of `duration` seconds.")
      .def_prop_ro("max_log_bytes", [](const Simulator& s) { return s.options().max_log_bytes; })
      .def("reset", &Simulator::reset)
      .def("step", &Simulator::step)
      .def_prop_ro("time", &Simulator::time)
      .def_prop_ro("state", [](const Simulator& s) { return Vec(s.state()); })
      .def(
          "derivative",
          [](Simulator& s, const Vec& x, const Vec& tau_m, const Vec& ext_l, const Vec& ext_m) {
            check_arg("derivative", "x", x.size(), 5 * s.n(), kStateMeaning);
            check_arg("derivative", "tau_m", tau_m.size(), s.n());
            check_arg("derivative", "tau_ext_link", ext_l.size(), s.n());
            check_arg("derivative", "tau_ext_motor", ext_m.size(), s.n());
            PlantInputs in;
            in.resize(s.n());
            in.tau_m = tau_m;
            in.tau_ext_l = ext_l;
            in.tau_ext_m = ext_m;
            Vec dx(5 * s.n());
            s.plant().derivative(x, in, dx);
            return dx;
          },
          "x"_a, "tau_m"_a, "tau_ext_link"_a, "tau_ext_motor"_a)
      .def(
          "energy",
          [](Simulator& s, const Vec& x) {
            check_arg("energy", "x", x.size(), 5 * s.n(), kStateMeaning);
            return s.plant().energy(x);
          },
          "x"_a)
      .def(
          "time_steps",
          [](Simulator& s, long steps) {
            nb::gil_scoped_release r;
            s.reset();
            const auto t0 = std::chrono::steady_clock::now();
            for (long i = 0; i < steps; ++i) s.step();
            const auto t1 = std::chrono::steady_clock::now();
            return std::chrono::duration<double>(t1 - t0).count();
          },
          "steps"_a, "Wall time [s] of `steps` physics steps (with controllers), no logging.")
      .def(
          "time_block_ticks",
          [](Simulator& s, long block_index, long ticks, long period_steps) {
            if (block_index < 0 || block_index >= static_cast<long>(s.blocks().size()))
              throw std::invalid_argument("block_index: got " + std::to_string(block_index) +
                                          ", expected 0.." +
                                          std::to_string(static_cast<long>(s.blocks().size()) - 1));
            if (ticks < 1) throw std::invalid_argument("ticks: expected >= 1");
            if (period_steps < 1) throw std::invalid_argument("period_steps: expected >= 1");
            auto* data = new double[ticks];
            nb::capsule owner(data, [](void* p) noexcept { delete[] static_cast<double*>(p); });
            long got = 0;
            {
              nb::gil_scoped_release r;
              auto inner = s.blocks()[block_index];
              auto timer = std::make_shared<TimingBlock>(inner, data, ticks);
              s.replace_block(block_index, timer);
              try {
                s.reset();
                const long steps = ticks * period_steps;
                for (long i = 0; i < steps && timer->count() < ticks; ++i) s.step();
              } catch (...) {
                s.replace_block(block_index, inner);
                throw;
              }
              s.replace_block(block_index, inner);
              got = timer->count();
            }
            return Array(data, {static_cast<std::size_t>(got)}, owner);
          },
          "block_index"_a, "ticks"_a, "period_steps"_a,
          "Runs the closed loop from reset() for ticks * period_steps physics steps and "
          "returns the wall time [s] of each step() call of block `block_index` (the "
          "block sees the real bus: sampled plant state, references and outer "
          "set-points; each figure includes one steady_clock reading, ~20 ns).");

  m.def(
      "time_block_step",
      [](Block& block, const Vec& theta, const Vec& tau_s, long calls, bool with_setpoint) {
        // Wall time [s] of each of `calls` step() calls on a synthetic bus (benchmarks).
        const int n = block.n();
        check_arg("time_block_step", "theta", theta.size(), n);
        check_arg("time_block_step", "tau_s", tau_s.size(), n);
        if (n < 1 || calls < 0)
          throw std::invalid_argument(
              "time_block_step: expected a block of >= 1 joint and "
              "calls >= 0");
        Bus bus;
        bus.resize(n);
        bus.y.theta = theta;
        bus.y.tau_s = tau_s;
        block.connect(with_setpoint ? channel::all : channel::always_provided);
        if (!(block.Ts() > 0.0)) block.configure(1.0 / 3000.0);
        block.reset(bus);
        std::vector<double> t(static_cast<std::size_t>(calls));
        {
          nb::gil_scoped_release r;
          for (long k = 0; k < calls; ++k) {
            bus.y.dtheta[0] = 1e-3 * static_cast<double>(k % 7);
            const auto t0 = std::chrono::steady_clock::now();
            block.step(bus);
            const auto t1 = std::chrono::steady_clock::now();
            t[static_cast<std::size_t>(k)] = std::chrono::duration<double>(t1 - t0).count();
          }
        }
        return t;
      },
      "block"_a, "theta"_a, "tau_s"_a, "calls"_a, "with_setpoint"_a = true,
      "Wall time [s] of each step() of a block on a synthetic bus (for benchmarks).");
}

// bind.hpp: the same dict for the runs of a batch (bind_batch.cpp).
nb::dict sim_log_to_dict(SimLog&& log) { return log_to_dict(std::move(log)); }
