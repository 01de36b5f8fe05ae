// Python binding of the native core (nanobind).  Thin: arrays in, arrays out; shaping
// and validation with readable errors happen in the Python layer (flexjoint.sim).
#include <nanobind/eigen/dense.h>
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/function.h>
#include <nanobind/stl/shared_ptr.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/unique_ptr.h>
#include <nanobind/stl/vector.h>

#include <chrono>
#include <stdexcept>

#include "flexjoint/controllers.hpp"
#include "flexjoint/dfilter.hpp"
#include "flexjoint/simulator.hpp"

namespace nb = nanobind;
using namespace nb::literals;
using namespace flexjoint;

namespace {

using Array = nb::ndarray<nb::numpy, double>;

// Copies a row-major (samples x n) buffer into a new numpy array.
nb::object to_numpy(const std::vector<double>& v, std::size_t rows, std::size_t cols) {
  const std::size_t count = rows * (cols == 0 ? 1 : cols);
  auto* data = new double[count];
  std::copy(v.begin(), v.begin() + count, data);
  nb::capsule owner(data, [](void* p) noexcept { delete[] static_cast<double*>(p); });
  if (cols == 0) return nb::cast(Array(data, {rows}, owner));
  return nb::cast(Array(data, {rows, cols}, owner));
}

nb::dict log_to_dict(const SimLog& log) {
  nb::dict d;
  const std::size_t S = log.samples, n = log.n;
  d["t"] = to_numpy(log.t, S, 0);
  d["q"] = to_numpy(log.q, S, n);
  d["dq"] = to_numpy(log.dq, S, n);
  d["theta"] = to_numpy(log.theta, S, n);
  d["dtheta"] = to_numpy(log.dtheta, S, n);
  d["z"] = to_numpy(log.z, S, n);
  d["tau_s"] = to_numpy(log.tau_s, S, n);
  d["tau_f"] = to_numpy(log.tau_f, S, n);
  d["u"] = to_numpy(log.u, S, n);
  d["tau_ext_link"] = to_numpy(log.tau_ext_l, S, n);
  d["tau_ext_motor"] = to_numpy(log.tau_ext_m, S, n);
  d["q_d"] = to_numpy(log.q_d, S, n);
  nb::dict blocks;
  for (std::size_t i = 0; i < log.block_names.size(); ++i)
    blocks[nb::str(log.block_names[i].c_str())] = to_numpy(log.block_values[i], S, n);
  d["blocks"] = blocks;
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
  std::vector<std::string> log_names() const override { return inner_->log_names(); }
  void log(double* out) const override { inner_->log(out); }
  long count() const { return count_; }

 private:
  std::shared_ptr<Block> inner_;
  double* out_;
  long cap_, count_ = 0;
};

template <class T>
std::vector<T> make_vec(std::size_t n) {
  return std::vector<T>(n);
}

}  // namespace

// Further binding units (one per controller family) register themselves here.
void bind_controllers(nb::module_& m);

NB_MODULE(_core, m) {
  m.doc() = "flexjoint native core: plant, friction, integrators, sensors, blocks, engine";

  nb::class_<LinkModel>(m, "LinkModel")
      .def_prop_ro("nq", &LinkModel::nq)
      .def_prop_ro("name", &LinkModel::name)
      .def(
          "forward_dynamics",
          [](LinkModel& l, const Vec& q, const Vec& dq, const Vec& tau) {
            Vec ddq(l.nq());
            l.forward_dynamics(q, dq, tau, ddq);
            return ddq;
          },
          "q"_a, "dq"_a, "tau"_a)
      .def(
          "inverse_dynamics",
          [](LinkModel& l, const Vec& q, const Vec& dq, const Vec& ddq) {
            Vec tau(l.nq());
            l.inverse_dynamics(q, dq, ddq, tau);
            return tau;
          },
          "q"_a, "dq"_a, "ddq"_a)
      .def(
          "computed_torque",
          [](LinkModel& l, const Vec& q, const Vec& dq, const Vec& v, const Vec& a,
             bool with_gravity) {
            Vec tau(l.nq());
            l.computed_torque(q, dq, v, a, with_gravity, tau);
            return tau;
          },
          "q"_a, "dq"_a, "v"_a, "a"_a, "with_gravity"_a = true, "M(q) a + C(q,dq) v (+ g(q)) [Nm].")
      .def(
          "gravity",
          [](LinkModel& l, const Vec& q) {
            Vec g(l.nq());
            l.gravity(q, g);
            return g;
          },
          "q"_a)
      .def(
          "mass_matrix",
          [](LinkModel& l, const Vec& q) {
            Mat M(l.nq(), l.nq());
            l.mass_matrix(q, M);
            return M;
          },
          "q"_a)
      .def(
          "coriolis_matrix",
          [](LinkModel& l, const Vec& q, const Vec& dq) {
            Mat C(l.nq(), l.nq());
            l.coriolis_matrix(q, dq, C);
            return C;
          },
          "q"_a, "dq"_a)
      .def("potential_energy", &LinkModel::potential_energy, "q"_a)
      .def("clone", &LinkModel::clone)
      .def(
          "time_forward_dynamics",
          [](LinkModel& l, const Vec& q, const Vec& dq, const Vec& tau, long calls) {
            Vec ddq(l.nq());
            nb::gil_scoped_release r;
            const auto t0 = std::chrono::steady_clock::now();
            for (long i = 0; i < calls; ++i) l.forward_dynamics(q, dq, tau, ddq);
            const auto t1 = std::chrono::steady_clock::now();
            return std::chrono::duration<double>(t1 - t0).count() / calls;
          },
          "q"_a, "dq"_a, "tau"_a, "calls"_a,
          "Mean wall time [s] of one native forward-dynamics call.");

  m.def("make_inertia_link", &make_inertia_link, "J"_a);
  m.def("make_inverted_stick", &make_inverted_stick, "inertia"_a, "mgl"_a);
  m.def("make_planar2", &make_planar2, "m1"_a, "m2"_a, "l1"_a, "l2"_a, "lc1"_a, "lc2"_a, "I1"_a,
        "I2"_a, "g"_a);
  m.def(
      "make_urdf_link",
      [](const std::string& path, const std::vector<std::string>& joints, const Vec& g,
         const std::string& dynamics) {
        if (g.size() != 3) throw std::invalid_argument("gravity: expected 3 values");
        return make_urdf_link(path, joints, Eigen::Vector3d(g[0], g[1], g[2]), dynamics);
      },
      "path"_a, "joints"_a, "gravity"_a, "dynamics"_a = "auto");
  m.def("urdf_joint_names", &urdf_joint_names, "path"_a);

  nb::enum_<TermKind>(m, "TermKind")
      .value("constant", TermKind::Constant)
      .value("step", TermKind::Step)
      .value("pulse", TermKind::Pulse)
      .value("sine", TermKind::Sine)
      .value("quintic", TermKind::Quintic)
      .value("table", TermKind::Table)
      .value("ramp", TermKind::Ramp);

  nb::class_<SignalTerm>(m, "SignalTerm")
      .def(nb::init<>())
      .def_rw("kind", &SignalTerm::kind)
      .def_rw("a", &SignalTerm::a)
      .def_rw("b", &SignalTerm::b)
      .def_rw("t0", &SignalTerm::t0)
      .def_rw("t1", &SignalTerm::t1)
      .def_rw("f", &SignalTerm::f)
      .def_rw("phase", &SignalTerm::phase)
      .def_rw("ramp", &SignalTerm::ramp)
      .def_rw("ts", &SignalTerm::ts)
      .def_rw("ys", &SignalTerm::ys);

  nb::class_<Signal>(m, "Signal")
      .def(nb::init<>())
      .def("add", &Signal::add, "term"_a)
      .def_prop_ro("empty", &Signal::empty)
      .def(
          "eval",
          [](const Signal& s, const Vec& t) {
            Mat out(t.size(), 3);
            for (int i = 0; i < t.size(); ++i) {
              const SignalValue v = s.eval(t[i]);
              out(i, 0) = v.y;
              out(i, 1) = v.dy;
              out(i, 2) = v.ddy;
            }
            return out;
          },
          "t"_a, "Values and first two derivatives at the times t, shape (len(t), 3).");

  nb::class_<DiscreteSS>(m, "DiscreteSS")
      .def(nb::init<const Eigen::MatrixXd&, const Eigen::VectorXd&, const Eigen::RowVectorXd&,
                    double>(),
           "A"_a, "B"_a, "C"_a, "D"_a)
      .def_prop_ro("order", &DiscreteSS::order)
      .def("reset", &DiscreteSS::reset)
      .def("step", &DiscreteSS::step, "u"_a)
      .def("dc_gain", &DiscreteSS::dc_gain)
      .def(
          "filter",
          [](DiscreteSS& f, const Vec& u) {
            Vec y(u.size());
            for (int i = 0; i < u.size(); ++i) y[i] = f.step(u[i]);
            return y;
          },
          "u"_a);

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
            if (u.size() != b.n)
              throw std::invalid_argument("controller output u: expected " + std::to_string(b.n) +
                                          " values, got " + std::to_string(u.size()));
            b.u = u;
          });

  nb::class_<Block>(m, "Block")
      .def_prop_ro("kind", &Block::kind)
      .def_prop_ro("n", &Block::n)
      .def_prop_ro("Ts", &Block::Ts)
      .def("log_names", &Block::log_names);

  nb::class_<OpenLoop, Block>(m, "OpenLoop").def(nb::init<int>(), "n"_a);
  nb::class_<MotorPD, Block>(m, "MotorPD")
      .def(nb::init<const Vec&, const Vec&, bool>(), "Kc"_a, "Kd"_a,
           "use_setpoint_velocity"_a = false);
  nb::class_<CallbackBlock, Block>(m, "CallbackBlock")
      .def(
          "__init__",
          [](CallbackBlock* self, int n, nb::callable fn) {
            new (self) CallbackBlock(n, [fn](Bus& bus) {
              nb::gil_scoped_acquire g;
              fn(nb::cast(&bus, nb::rv_policy::reference));
            });
          },
          "n"_a, "fn"_a);

  nb::enum_<FrictionKind>(m, "FrictionKind")
      .value("none", FrictionKind::None)
      .value("viscous", FrictionKind::Viscous)
      .value("coulomb", FrictionKind::Coulomb)
      .value("stribeck", FrictionKind::Stribeck)
      .value("lugre", FrictionKind::LuGre);
  nb::class_<FrictionParams>(m, "FrictionParams")
      .def(nb::init<>())
      .def_rw("kind", &FrictionParams::kind)
      .def_rw("f_v", &FrictionParams::f_v)
      .def_rw("f_c", &FrictionParams::f_c)
      .def_rw("f_s", &FrictionParams::f_s)
      .def_rw("v_s", &FrictionParams::v_s)
      .def_rw("f_l", &FrictionParams::f_l)
      .def_rw("sigma0", &FrictionParams::sigma0)
      .def_rw("sigma1", &FrictionParams::sigma1)
      .def_rw("v_eps", &FrictionParams::v_eps);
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
  m.def("lugre_static_friction", [](const FrictionParams& p, double v, double tau_s) {
    // Steady sliding friction of LuGre (dz/dt = 0): -(g(v) sgn v + f_v v).
    const double g = friction_level(p, v, tau_s);
    return -(g * (v > 0 ? 1.0 : (v < 0 ? -1.0 : 0.0)) + p.f_v * v);
  });
  m.def("static_friction", &static_friction, "p"_a, "v"_a, "tau_s"_a);

  nb::enum_<Integrator>(m, "Integrator")
      .value("rk4", Integrator::RK4)
      .value("semi_implicit", Integrator::SemiImplicit);

  nb::class_<Simulator>(m, "Simulator")
      .def(
          "__init__",
          [](Simulator* self, const LinkModel& link, const std::vector<DriveParams>& drives,
             const std::vector<FrictionParams>& friction, const std::vector<SensorParams>& sensors,
             double h, Integrator integrator, int log_every, double state_bound, std::uint64_t seed,
             int sensor_delay) {
            SimOptions o;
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
          "state_bound"_a, "seed"_a, "sensor_delay"_a)
      .def_prop_ro("n", &Simulator::n)
      .def("add_block", &Simulator::add_block, "block"_a, "period_steps"_a)
      .def("set_reference", &Simulator::set_reference, "joint"_a, "signal"_a)
      .def("set_external_torque", &Simulator::set_external_torque, "joint"_a, "motor_side"_a,
           "signal"_a)
      .def("set_feedforward", &Simulator::set_feedforward, "joint"_a, "signal"_a)
      .def("set_initial_state", &Simulator::set_initial_state, "x0"_a)
      .def(
          "run",
          [](Simulator& s, double duration) {
            SimLog log;
            {
              nb::gil_scoped_release r;
              log = s.run(duration);
            }
            return log_to_dict(log);
          },
          "duration"_a)
      .def("reset", &Simulator::reset)
      .def("step", &Simulator::step)
      .def_prop_ro("time", &Simulator::time)
      .def_prop_ro("state", [](const Simulator& s) { return Vec(s.state()); })
      .def(
          "derivative",
          [](Simulator& s, const Vec& x, const Vec& tau_m, const Vec& ext_l, const Vec& ext_m) {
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
          "energy", [](Simulator& s, const Vec& x) { return s.plant().energy(x); }, "x"_a)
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

  bind_controllers(m);
}
