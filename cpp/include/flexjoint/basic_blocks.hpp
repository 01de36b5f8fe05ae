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

 private:
  int n_;
};

// Calls a function (t, measurement, bus) -> writes bus.u.  May allocate (slow path).
class CallbackBlock : public Block {
 public:
  using Fn = std::function<void(Bus&)>;
  CallbackBlock(int n, Fn fn) : n_(n), fn_(std::move(fn)) {}
  std::string kind() const override { return "callback"; }
  int n() const override { return n_; }
  void reset(const Bus&) override {}
  void step(Bus& bus) override { fn_(bus); }

 private:
  int n_;
  Fn fn_;
};

}  // namespace flexjoint
