// Basic blocks of the engine: open loop, and a generic callback block (used by the Python
// binding for user controllers, the slow path).
#pragma once
#include <functional>

#include "flexjoint/block.hpp"

namespace flexjoint {

// u = 0 (the engine adds the feed-forward signals u_ff): open-loop torque.
class OpenLoop : public Block {
 public:
  explicit OpenLoop(int n) : n_(n) {}
  std::string kind() const override { return "open_loop"; }
  int n() const override { return n_; }
  void reset(const Bus&) override {}
  void step(Bus& bus) override { bus.u.setZero(); }
  BusContract contract() const override { return {0, 0, channel::u}; }

 private:
  int n_;
};

// Calls a function fn(bus) that writes bus.u.  May allocate (slow path).  The function
// sees the whole bus: the measurements, the reference and whatever set-points blocks
// before it wrote (optional reads); `reads` declares set-point channels it cannot do
// without.
class CallbackBlock : public Block {
 public:
  using Fn = std::function<void(Bus&)>;
  CallbackBlock(int n, Fn fn, Channels reads = 0) : n_(n), fn_(std::move(fn)), reads_(reads) {}
  std::string kind() const override { return "callback"; }
  int n() const override { return n_; }
  void reset(const Bus&) override {}
  void step(Bus& bus) override { fn_(bus); }
  BusContract contract() const override {
    return {channel::always_provided | reads_, channel::motor_setpoint & ~reads_, channel::u};
  }

 private:
  int n_;
  Fn fn_;
  Channels reads_;
};

}  // namespace flexjoint
