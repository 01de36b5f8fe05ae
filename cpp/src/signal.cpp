#include "flexjoint/signal.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "flexjoint/checks.hpp"

namespace flexjoint {
namespace {

constexpr double kTwoPi = 6.283185307179586;

// Each term adds its value to v.y and, with D (eval), its derivatives to v.dy, v.ddy;
// without D (value) only v.y, by the same operations.

// Smooth-edged pulse: linear ramps of duration r at both edges (r = 0: ideal).
template <bool D>
#if defined(__GNUC__)
__attribute__((always_inline))
#endif
inline void
pulse(const SignalTerm& s, double t, SignalValue& v) {
  const double r = s.ramp;
  if (r <= 0.0) {
    if (t >= s.t0 && t < s.t1) v.y += s.a;
    return;
  }
  if (t < s.t0 || t >= s.t1 + r) return;
  if (t < s.t0 + r) {
    v.y += s.a * (t - s.t0) / r;
    if (D) v.dy += s.a / r;
  } else if (t < s.t1) {
    v.y += s.a;
  } else {
    v.y += s.a * (1.0 - (t - s.t1) / r);
    if (D) v.dy -= s.a / r;
  }
}

template <bool D>
void quintic(const SignalTerm& s, double t, SignalValue& v) {
  if (t <= s.t0) return;
  if (t >= s.t1) {
    v.y += s.a;
    return;
  }
  const double T = s.t1 - s.t0, x = (t - s.t0) / T;
  const double x2 = x * x, x3 = x2 * x;
  v.y += s.a * x3 * (10.0 - 15.0 * x + 6.0 * x2);
  if (!D) return;
  v.dy += s.a * 30.0 * x2 * (1.0 - x) * (1.0 - x) / T;
  v.ddy += s.a * 60.0 * x * (1.0 - x) * (1.0 - 2.0 * x) / (T * T);
}

template <bool D>
void table(const SignalTerm& s, double t, SignalValue& v) {
  const auto& ts = s.ts;
  const auto& ys = s.ys;
  if (ts.empty()) return;
  // (eval() has handled a NaN t; a one-point table is a constant)
  if (t <= ts.front() || ts.size() == 1) {
    v.y += ys.front();
    return;
  }
  if (t >= ts.back()) {
    v.y += ys.back();
    return;
  }
  // ts.front() < t < ts.back(): upper_bound returns an index in [1, size - 1]
  const auto it = std::upper_bound(ts.begin(), ts.end(), t);
  const std::size_t i = static_cast<std::size_t>(it - ts.begin()) - 1;
  const double slope = (ys[i + 1] - ys[i]) / (ts[i + 1] - ts[i]);
  v.y += ys[i] + slope * (t - ts[i]);
  if (D) v.dy += slope;
}

void check_term(const SignalTerm& s) {
  if (s.kind != TermKind::Table) return;
  check_length("signal table: ys", static_cast<Eigen::Index>(s.ys.size()),
               static_cast<Eigen::Index>(s.ts.size()), "one per time in ts");
  for (std::size_t i = 0; i < s.ts.size(); ++i) {
    if (!std::isfinite(s.ts[i]))
      throw std::invalid_argument("signal table: ts[" + std::to_string(i) + "]: got " +
                                  fmt_number(s.ts[i]) + ", expected a finite time [s]");
    if (!std::isfinite(s.ys[i]))
      throw std::invalid_argument("signal table: ys[" + std::to_string(i) + "]: got " +
                                  fmt_number(s.ys[i]) + ", expected a finite value");
  }
  for (std::size_t i = 1; i < s.ts.size(); ++i)
    if (!(s.ts[i] > s.ts[i - 1]))
      throw std::invalid_argument("signal table: ts must increase, got ts[" +
                                  std::to_string(i - 1) + "] = " + std::to_string(s.ts[i - 1]) +
                                  ", ts[" + std::to_string(i) + "] = " + std::to_string(s.ts[i]));
}

}  // namespace

Signal::Signal(std::vector<SignalTerm> terms) : terms_(std::move(terms)) {
  for (const auto& s : terms_) check_term(s);
}

void Signal::add(const SignalTerm& term) {
  check_term(term);
  terms_.push_back(term);
  piece_lo_ = 1.0;  // the kept piece was that of the other terms
  piece_hi_ = 0.0;
}

namespace {
// Adds term s at the K times t[0..K) to v[0..K) (no time NaN): one dispatch on the kind
// for the K times.
template <bool D, int K>
void add_term(const SignalTerm& s, const double* t, SignalValue* v) {
  switch (s.kind) {
    case TermKind::Constant:
      for (int k = 0; k < K; ++k) v[k].y += s.a;
      break;
    case TermKind::Step:
      for (int k = 0; k < K; ++k)
        if (t[k] >= s.t0) v[k].y += s.a;
      break;
    case TermKind::Pulse:
      for (int k = 0; k < K; ++k) pulse<D>(s, t[k], v[k]);
      break;
    case TermKind::Sine:
      for (int k = 0; k < K; ++k) {
        if (!(t[k] >= s.t0)) continue;
        const double w = kTwoPi * s.f, arg = w * (t[k] - s.t0) + s.phase;
        v[k].y += s.a * std::sin(arg) + s.b;
        if (D) {
          v[k].dy += s.a * w * std::cos(arg);
          v[k].ddy -= s.a * w * w * std::sin(arg);
        }
      }
      break;
    case TermKind::Quintic:
      for (int k = 0; k < K; ++k) quintic<D>(s, t[k], v[k]);
      break;
    case TermKind::Table:
      for (int k = 0; k < K; ++k) table<D>(s, t[k], v[k]);
      break;
    case TermKind::Ramp:
      for (int k = 0; k < K; ++k) {
        if (!(t[k] >= s.t0)) continue;
        v[k].y += s.a * (t[k] - s.t0);
        if (D) v[k].dy += s.a;
      }
      break;
  }
}

template <bool D>
SignalValue eval_terms(const std::vector<SignalTerm>& terms, double t) {
  SignalValue v;
  if (std::isnan(t)) {
    // no term is defined at an unknown time (and a table must not search with it)
    const double nan = std::nan("");
    return {nan, nan, nan};
  }
  for (const auto& s : terms) add_term<D, 1>(s, &t, &v);
  return v;
}

constexpr double kInf = std::numeric_limits<double>::infinity();

// Narrows [lo, hi) to the times around t (t in [lo, hi)) at which term s takes the branch
// it takes at t, and returns whether that branch is a constant (adds a fixed number or
// nothing).  A branch taken for t <= b is the piece t < nextafter(b, inf).  False for a
// term that varies at t, or whose bounds are not numbers.
bool constant_piece(const SignalTerm& s, double t, double& lo, double& hi) {
  auto below = [&](double b) { hi = std::min(hi, b); };  // t < b holds on the piece
  auto above = [&](double b) { lo = std::max(lo, b); };  // t >= b holds on the piece
  auto up = [](double b) { return std::nextafter(b, kInf); };
  switch (s.kind) {
    case TermKind::Constant:
      return true;
    case TermKind::Step:
      if (std::isnan(s.t0)) return false;
      t >= s.t0 ? above(s.t0) : below(s.t0);
      return true;
    case TermKind::Pulse: {
      const double r = s.ramp;
      if (std::isnan(r) || std::isnan(s.t0) || std::isnan(s.t1)) return false;
      if (r <= 0.0) {
        if (t < s.t0) {
          below(s.t0);
        } else if (t < s.t1) {
          above(s.t0);
          below(s.t1);
        } else {
          above(s.t1);
        }
        return true;
      }
      const double end = s.t1 + r, rise = s.t0 + r;
      if (t < s.t0) {
        below(s.t0);
        return true;
      }
      if (t >= end) {
        above(end);
        return true;
      }
      if (t >= rise && t < s.t1) {  // the hold (inside [t0, t1 + r), past the ramp up)
        above(std::max(rise, s.t0));
        below(std::min(s.t1, end));
        return true;
      }
      return false;
    }
    case TermKind::Sine:
    case TermKind::Ramp:
      if (std::isnan(s.t0) || t >= s.t0) return false;
      below(s.t0);
      return true;
    case TermKind::Quintic:
      if (std::isnan(s.t0) || std::isnan(s.t1)) return false;
      if (t <= s.t0) {
        below(up(s.t0));
        return true;
      }
      if (t >= s.t1) {  // and t > t0 (the first branch did not return)
        above(s.t1);
        above(up(s.t0));
        return true;
      }
      return false;
    case TermKind::Table: {
      const auto& ts = s.ts;
      if (ts.empty() || ts.size() == 1) return true;
      if (t <= ts.front()) {
        below(up(ts.front()));
        return true;
      }
      if (t >= ts.back()) {
        above(ts.back());
        return true;
      }
      return false;
    }
  }
  return false;
}

}  // namespace

SignalValue Signal::eval(double t) const { return eval_terms<true>(terms_, t); }

double Signal::value(double t) const { return eval_terms<false>(terms_, t).y; }

void Signal::values3(const double t[3], double y[3]) const {
  if (std::isnan(t[0]) || std::isnan(t[1]) || std::isnan(t[2])) {
    for (int k = 0; k < 3; ++k) y[k] = value(t[k]);
    return;
  }
  if (t[0] >= piece_lo_ && t[0] < piece_hi_ && t[1] >= piece_lo_ && t[1] < piece_hi_ &&
      t[2] >= piece_lo_ && t[2] < piece_hi_) {
    y[0] = y[1] = y[2] = piece_y_;
    return;
  }
  SignalValue v[3];
  for (const auto& s : terms_) add_term<false, 3>(s, t, v);
  for (int k = 0; k < 3; ++k) y[k] = v[k].y;
  // The piece around t[0] on which every term takes the same branch with a constant
  // value: there the terms add the same numbers in the same order, so v[0].y is the value
  // at every time of the piece, bit for bit.
  double lo = -kInf, hi = kInf;
  for (const auto& s : terms_)
    if (!constant_piece(s, t[0], lo, hi)) {
      piece_lo_ = 1.0;
      piece_hi_ = 0.0;
      return;
    }
  piece_lo_ = lo;
  piece_hi_ = hi;
  piece_y_ = v[0].y;
}

}  // namespace flexjoint
