// A block whose step is a compiled C controller loaded at run time from a shared object,
// e.g. the code `flexjoint export c` generates: the simulator calls it through function
// pointers, with no Python in the loop, so "designed = simulated = exported" can be shown
// on the very code that goes onto the joint.
//
// The shared object provides, for a symbol prefix P (docs/export.md):
//   size_t P_sim_state_size(void);   int P_sim_n(void);   double P_sim_period(void);
//   void P_sim_init(void* state);    void P_sim_reset(void* state, const double* bus);
//   void P_sim_step(void* state, const double* bus, double* u);
// `bus` is flat: t, then the n values of each field of kBusFields in that order, then
// has_setpoint (1 or 0): 2 + 14 n doubles.  kBusFields and bus_fields() below are the one
// definition of this layout; Python reads it from the binding (`_core.bus_layout`), and the
// exporter's simulator adapter is generated from that.
#pragma once
#include <array>
#include <cstddef>
#include <string>
#include <vector>

#include "flexjoint/block.hpp"

namespace flexjoint {

// The per-joint fields of the flat bus, in order (each n values).
inline constexpr int kBusFieldCount = 14;
inline constexpr std::array<const char*, kBusFieldCount> kBusFields = {
    "theta", "dtheta", "q",       "dq",       "tau_s",     "dtau_s", "q_d",
    "dq_d",  "ddq_d",  "theta_d", "dtheta_d", "ddtheta_d", "tau_d",  "dtau_d"};

// The vectors of `bus` named by kBusFields, in the same order.
inline std::array<const Vec*, kBusFieldCount> bus_fields(const Bus& bus) {
  return {&bus.y.theta,  &bus.y.dtheta,  &bus.y.q,   &bus.y.dq,  &bus.y.tau_s,
          &bus.y.dtau_s, &bus.q_d,       &bus.dq_d,  &bus.ddq_d, &bus.theta_d,
          &bus.dtheta_d, &bus.ddtheta_d, &bus.tau_d, &bus.dtau_d};
}

class CompiledBlock : public Block {
 public:
  // Loads `library` (a path) and resolves the P_sim_* symbols of `prefix`; `n` must equal
  // P_sim_n().  `reads`: set-point channels the controller cannot do without (they are
  // read when present in any case).  Throws std::invalid_argument naming what is wrong.
  CompiledBlock(const std::string& library, const std::string& prefix, int n, Channels reads = 0);
  ~CompiledBlock() override;
  CompiledBlock(const CompiledBlock&) = delete;
  CompiledBlock& operator=(const CompiledBlock&) = delete;

  std::string kind() const override { return "compiled"; }
  int n() const override { return n_; }
  // The block period must be the controller's own sampling period P_sim_period().
  void configure(double Ts) override;
  void reset(const Bus& bus) override;
  void step(Bus& bus) override;  // allocation free
  BusContract contract() const override {
    return {channel::always_provided | reads_, channel::motor_setpoint & ~reads_, channel::u};
  }
  double period() const { return period_fn_(); }
  std::size_t state_size() const { return state_.size() * sizeof(std::max_align_t); }
  const std::string& prefix() const { return prefix_; }
  // Layout of the flat bus for n joints: t at 0, field k of kBusFields for joint i at
  // 1 + k n + i, has_setpoint at 1 + 14 n; 2 + 14 n values.
  static int bus_size(int n) { return 2 + kBusFieldCount * n; }
  static int field_offset(int k, int n) { return 1 + k * n; }
  static int setpoint_flag_index(int n) { return 1 + kBusFieldCount * n; }

 private:
  using SizeFn = std::size_t (*)();
  using IntFn = int (*)();
  using PeriodFn = double (*)();
  using InitFn = void (*)(void*);
  using ResetFn = void (*)(void*, const double*);
  using StepFn = void (*)(void*, const double*, double*);

  void* symbol(const char* suffix);
  void pack(const Bus& bus);

  std::string library_, prefix_;
  int n_;
  Channels reads_;
  void* handle_ = nullptr;
  PeriodFn period_fn_ = nullptr;
  InitFn init_ = nullptr;
  ResetFn reset_ = nullptr;
  StepFn step_ = nullptr;
  std::vector<std::max_align_t> state_;  // the controller's state struct, caller owned
  std::vector<double> bus_, u_;
};

}  // namespace flexjoint
