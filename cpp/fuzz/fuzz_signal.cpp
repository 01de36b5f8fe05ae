// libFuzzer target of the time signals (signal.hpp): the input is read as doubles (8 bytes
// each, any bit pattern: NaN, inf, subnormals): a term kind and parameters, a table of
// (ts, ys) points, then the times to evaluate at.  A Signal either refuses a term with
// std::invalid_argument or evaluates it at every time without reading out of bounds.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <vector>

#include "flexjoint/signal.hpp"

using namespace flexjoint;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::size_t at = 0;
  const auto byte = [&]() -> unsigned { return at < size ? data[at++] : 0u; };
  const auto number = [&]() {
    double x = 0.0;
    if (size - at >= sizeof x) {
      std::memcpy(&x, data + at, sizeof x);
      at += sizeof x;
    } else {
      at = size;
    }
    return x;
  };
  Signal sig;
  const unsigned terms = 1 + byte() % 4;
  for (unsigned k = 0; k < terms && at < size; ++k) {
    SignalTerm s;
    s.kind = static_cast<TermKind>(byte() % 7);
    s.a = number();
    s.b = number();
    s.t0 = number();
    s.t1 = number();
    s.f = number();
    s.phase = number();
    s.ramp = number();
    const unsigned points = byte() % 9;  // 0..8, as many ys as ts or one fewer
    const bool short_ys = byte() & 1;
    for (unsigned i = 0; i < points; ++i) s.ts.push_back(number());
    for (unsigned i = 0; i < points - (short_ys && points > 0 ? 1 : 0); ++i)
      s.ys.push_back(number());
    try {
      sig.add(s);
    } catch (const std::invalid_argument&) {
    }
  }
  volatile double sink = 0.0;
  while (at < size) {
    const SignalValue v = sig.eval(number());
    sink = sink + v.y + v.dy + v.ddy;
  }
  (void)sink;
  return 0;
}
