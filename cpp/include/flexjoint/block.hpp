// Controllers and observers are blocks: a declared rate, reset(), and an allocation-free
// step() that reads the bus (measurements, references, set-points of outer blocks) and
// writes its outputs back onto it (set-points for inner blocks, the motor command u).
// The engine runs the blocks in the order they were added, each at its own rate, and
// holds the last command u (zero-order hold) between ticks.
//
// The bus contract: every block declares the channels it reads and writes
// (Block::contract).  When a block is added, the engine checks that each channel it needs
// is always provided (measurements, reference) or written by a block before it, and tells
// it which optional channels are there (Block::connect): e.g. a motor PD uses the outer
// set-point theta_d when a block before it writes one, and the link reference q_d
// otherwise.
#pragma once
#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

namespace flexjoint {

using Vec = Eigen::VectorXd;

// Channels of the bus as a bit set: what a block reads and writes (Block::contract).
using Channels = unsigned;
namespace channel {
constexpr Channels measurement = 1u << 0;  // y: the sampled sensors (engine; always provided)
constexpr Channels reference = 1u << 1;    // t, q_d, dq_d, ddq_d (engine; always provided)
constexpr Channels theta_d = 1u << 2;      // motor set-point [rad] of an outer block
constexpr Channels dtheta_d = 1u << 3;     //   and its derivatives
constexpr Channels ddtheta_d = 1u << 4;
constexpr Channels tau_d = 1u << 5;   // joint-torque set-point [Nm] of an outer block
constexpr Channels dtau_d = 1u << 6;  //   and its rate [Nm/s]
constexpr Channels u = 1u << 7;       // motor torque command [Nm]
constexpr Channels count = 8;
constexpr Channels always_provided = measurement | reference;
// everything Bus::write_motor_setpoint writes
constexpr Channels motor_setpoint = theta_d | dtheta_d | ddtheta_d | tau_d | dtau_d;
constexpr Channels all = (1u << count) - 1;
}  // namespace channel

// Names of the channels in c, in channel order ("theta_d, tau_d").
std::string channel_names(Channels c);
// The channels named ("theta_d", ..., or "motor_setpoint"); throws std::invalid_argument
// listing the names it knows.
Channels channel_from_name(const std::string& name);

// What a block reads from and writes to the bus.
struct BusContract {
  Channels reads = 0;     // needed: always provided, or written by a block before it
  Channels optional = 0;  // used when a block before it writes them, else a fallback
  Channels writes = 0;
};

// What the digital controller sees, as sampled by the sensors (quantised, noisy,
// delayed).  Velocities are either exact or backward differences (sensor options).
struct Measurement {
  Vec theta, dtheta;  // motor angle [rad], velocity [rad/s] (link side of the gear)
  Vec q, dq;          // link angle [rad], velocity [rad/s] (link encoder)
  Vec tau_s, dtau_s;  // joint torque [Nm] (JTS) and its rate [Nm/s]
  void resize(int n);
};

struct Bus {
  int n = 0;
  double t = 0.0;  // time of the tick [s]
  Measurement y;
  // link-side reference trajectory and its derivatives
  Vec q_d, dq_d, ddq_d;
  // motor-level set-points written by outer loops (cascade, gravity compensation)
  Vec theta_d, dtheta_d, ddtheta_d, tau_d, dtau_d;
  // motor torque command [Nm] (before the actuator's saturation)
  Vec u;
  // additive feed-forward torque (e.g. open-loop signal), applied by the engine
  Vec u_ff;
  void resize(int n);
  // Motor-level set-point of joint i from a joint-torque set-point through the spring
  // (Le-Tien eq. 15, Kim & Chung eq. 43): theta_d = q_d + tau_d / K, and its first two
  // derivatives from those of q_d and tau_d (the channels channel::motor_setpoint).
  void write_motor_setpoint(int i, double K, double tau, double dtau, double ddtau) {
    tau_d[i] = tau;
    dtau_d[i] = dtau;
    theta_d[i] = q_d[i] + tau / K;
    dtheta_d[i] = dq_d[i] + dtau / K;
    ddtheta_d[i] = ddq_d[i] + ddtau / K;
  }
};

// Set-point handling shared by the inner blocks: the set-point of an outer block (held
// between its ticks, optionally extrapolated to first order over `hold_ticks` inner ticks),
// or the link reference q_d (tau_d = 0) when there is no outer block.
struct SetpointSource {
  int hold_ticks = 1;  // inner ticks per outer tick; > 1 enables the extrapolation
  bool extrapolate = true;
  bool outer = false;  // a block before the owner writes channel::motor_setpoint
  long tick = 0;
  // The owner's bus contract for the set-point: optional, or needed when the owner was
  // told it runs at a multiple of an outer block's rate (hold_ticks > 1).
  void declare(BusContract& c) const {
    (hold_ticks > 1 ? c.reads : c.optional) |= channel::motor_setpoint;
  }
  // fills theta_d, dtheta_d, ddtheta_d, tau_d, dtau_d of joint i at the current tick
  void get(const Bus& bus, int i, double Ts, double& th, double& dth, double& ddth, double& td,
           double& dtd) const;
};

class Block;

// Receives a block's logged signals in their fixed order (Block::visit_log).  The same
// declaration lists the names (Block::log_names) and writes the values (Block::log), so
// the two cannot drift apart.
class LogVisitor {
 public:
  virtual ~LogVisitor() = default;
  // One logged signal: n values, one per joint (a member of the block).
  virtual void signal(const char* name, const Vec& values) = 0;
  // The signals of a block wrapped by the visited one, named "<inner kind>.<name>".
  virtual void wrapped(const Block& inner);
};

class Block {
 public:
  virtual ~Block() = default;
  virtual std::string kind() const = 0;
  // Number of joints the block was built for (checked by the engine).
  virtual int n() const = 0;
  // Called once by the engine with the block's sample period [s].
  virtual void configure(double Ts) { Ts_ = Ts; }
  double Ts() const { return Ts_; }
  virtual void reset(const Bus& bus) = 0;
  virtual void step(Bus& bus) = 0;
  // The channels the block reads and writes (a wrapper: its own and its wrapped block's).
  virtual BusContract contract() const = 0;
  // Called by the engine when the block is added (after configure()): the channels on the
  // bus by the time the block ticks (always provided ones and those written by the blocks
  // before it).  A wrapper passes them on to its wrapped block.
  virtual void connect(Channels available) { available_ = available; }
  // True if every channel in c is on the bus for this block (see connect()).
  bool available(Channels c) const { return (available_ & c) == c; }
  // The one declaration of the internal signals for the log: v.signal(name, values) for
  // each (values: a vector of n() values), v.wrapped(inner) for a wrapped block.
  virtual void visit_log(LogVisitor& v) const { (void)v; }
  // Names of the logged signals ("<inner kind>.<name>" for those of wrapped blocks).
  std::vector<std::string> log_names() const;
  // Writes the values of the logged signals, signal after signal (log_names().size() * n()
  // values).  Allocation free.
  void log(double* out) const;

 protected:
  double Ts_ = 0.0;
  Channels available_ = channel::always_provided;  // until connect()
};

// A block around another one that runs it at its own tick (a DOB around a motor PD,
// inertia reshaping around any motor-level controller): the wrapped block is configured
// and connected with the wrapper, and the wrapper's contract is the wrapped block's plus
// the measurements it reads and the command u it writes.
class FrictionCompensator;

// The base of the motor-level blocks that follow an outer loop's set-point (MotorPID,
// CascadeInner): the set-point source, the optional friction compensation and what they
// share of configure (the compensator's period), contract (the set-point: optional, or
// needed with hold_ticks > 1), connect (whether an outer block writes it) and reset (tick
// 0, the compensator's state, then the derived block's clear_state()).
class SetpointFollower : public Block {
 public:
  void configure(double Ts) override;
  BusContract contract() const override;
  void connect(Channels available) override;
  void reset(const Bus& bus) override;

 protected:
  // n joints (> 0), hold_ticks (>= 1) inner ticks per outer tick, the compensation (none:
  // null; n joints); `what` names the block in the messages ("motor pid").
  SetpointFollower(int n, int hold_ticks, bool extrapolate,
                   std::shared_ptr<FrictionCompensator> friction, const std::string& what);
  // Zeroes the derived block's state and logged signals (called by reset()).
  virtual void clear_state() = 0;
  std::shared_ptr<FrictionCompensator> fric_;
  SetpointSource sp_;
};

class WrapperBlock : public Block {
 public:
  explicit WrapperBlock(std::shared_ptr<Block> wrapped) : wrapped_(std::move(wrapped)) {}
  void configure(double Ts) override {
    Block::configure(Ts);
    wrapped_->configure(Ts);
  }
  BusContract contract() const override {
    BusContract c = wrapped_->contract();
    c.reads |= channel::measurement;
    c.writes |= channel::u;
    return c;
  }
  void connect(Channels available) override {
    Block::connect(available);
    wrapped_->connect(available);
  }

 protected:
  std::shared_ptr<Block> wrapped_;
};

}  // namespace flexjoint
