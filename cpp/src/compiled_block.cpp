#include "flexjoint/compiled_block.hpp"

#include <dlfcn.h>

#include <cmath>
#include <stdexcept>

namespace flexjoint {

CompiledBlock::CompiledBlock(const std::string& library, const std::string& prefix, int n,
                             Channels reads)
    : library_(library), prefix_(prefix), n_(n), reads_(reads & channel::motor_setpoint) {
  if (n < 1) throw std::invalid_argument("compiled block: n must be >= 1");
  handle_ = dlopen(library.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!handle_) {
    const char* why = dlerror();
    throw std::invalid_argument("compiled block: cannot load '" + library +
                                "': " + (why ? why : "unknown error"));
  }
  try {
    auto size_fn = reinterpret_cast<SizeFn>(symbol("_sim_state_size"));
    auto n_fn = reinterpret_cast<IntFn>(symbol("_sim_n"));
    period_fn_ = reinterpret_cast<PeriodFn>(symbol("_sim_period"));
    init_ = reinterpret_cast<InitFn>(symbol("_sim_init"));
    reset_ = reinterpret_cast<ResetFn>(symbol("_sim_reset"));
    step_ = reinterpret_cast<StepFn>(symbol("_sim_step"));
    if (n_fn() != n) {
      throw std::invalid_argument("compiled block: '" + library + "' (" + prefix +
                                  ") is built for " + std::to_string(n_fn()) +
                                  " joints, expected " + std::to_string(n));
    }
    const double Ts = period_fn_();
    if (!(Ts > 0.0) || !std::isfinite(Ts)) {
      throw std::invalid_argument("compiled block: " + prefix + "_sim_period() returned " +
                                  std::to_string(Ts) + ", expected a positive period [s]");
    }
    const std::size_t bytes = size_fn();
    state_.assign((bytes + sizeof(std::max_align_t) - 1) / sizeof(std::max_align_t) + 1,
                  std::max_align_t{});
  } catch (...) {
    dlclose(handle_);
    handle_ = nullptr;
    throw;
  }
  bus_.assign(static_cast<std::size_t>(bus_size(n)), 0.0);
  u_.assign(static_cast<std::size_t>(n), 0.0);
  init_(state_.data());
}

CompiledBlock::~CompiledBlock() {
  if (handle_) dlclose(handle_);
}

void* CompiledBlock::symbol(const char* suffix) {
  const std::string name = prefix_ + suffix;
  dlerror();
  void* p = dlsym(handle_, name.c_str());
  if (!p) {
    throw std::invalid_argument("compiled block: '" + library_ + "' has no symbol " + name +
                                " (expected the P_sim_* functions of flexjoint export c)");
  }
  return p;
}

void CompiledBlock::configure(double Ts) {
  const double own = period_fn_();
  if (std::abs(Ts - own) > 1e-9 * own) {
    throw std::invalid_argument("compiled block " + prefix_ + ": runs at a period of " +
                                std::to_string(Ts) + " s, expected its own sampling period " +
                                std::to_string(own) + " s");
  }
  Block::configure(Ts);
}

void CompiledBlock::pack(const Bus& bus) {
  double* p = bus_.data();
  *p++ = bus.t;
  for (const Vec* v : bus_fields(bus)) {
    for (int i = 0; i < n_; ++i) *p++ = (*v)[i];
  }
  *p = available(channel::motor_setpoint) ? 1.0 : 0.0;
}

void CompiledBlock::reset(const Bus& bus) {
  init_(state_.data());
  pack(bus);
  reset_(state_.data(), bus_.data());
}

void CompiledBlock::step(Bus& bus) {
  pack(bus);
  step_(state_.data(), bus_.data(), u_.data());
  for (int i = 0; i < n_; ++i) bus.u[i] = u_[static_cast<std::size_t>(i)];
}

}  // namespace flexjoint
