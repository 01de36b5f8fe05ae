#include "flexjoint/batch.hpp"

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>
#include <memory>
#include <stdexcept>

#include "flexjoint/checks.hpp"
#include "flexjoint/revolute_tree.hpp"

// Lane vectors are GCC/Clang vector extensions: four doubles, one run per lane.  Their +, -,
// *, / are the IEEE operations of the scalar code, lane by lane, so a lane computes exactly
// what Plant::step computes for its run as long as no multiply-add is fused: this file is
// compiled with -ffp-contract=off (CMakeLists.txt), so that the AVX2 + FMA lane code fuses
// only the multiply-adds written as such (glibc's exp, whose own code fuses them).
#pragma GCC diagnostic ignored "-Wpsabi"

#if defined(__x86_64__) && defined(__GNUC__) && defined(__linux__) && !defined(__SANITIZE_ADDRESS__)
// Lane code for AVX2 and for AVX2 + FMA besides the x86-64 baseline, chosen at run time
// from the CPU at hand (cpu_lane_code()); the shipped build never assumes AVX2.
#define FJ_HAVE_CLONES 1
#include <immintrin.h>
#else
#define FJ_HAVE_CLONES 0
#endif
#define FJ_LANE_INLINE inline __attribute__((always_inline))

namespace flexjoint {

namespace {
constexpr int W = 4;  // runs per lane group (one 256-bit register of doubles)
typedef double v4d __attribute__((vector_size(32)));
typedef long long v4l __attribute__((vector_size(32)));
typedef unsigned long long v4q __attribute__((vector_size(32)));
// The same vector read from or written to memory aligned to a double only.
typedef double v4u __attribute__((vector_size(32), aligned(8), may_alias));

FJ_LANE_INLINE v4d ld(const double* p) { return *reinterpret_cast<const v4u*>(p); }
FJ_LANE_INLINE void st(double* p, v4d v) { *reinterpret_cast<v4u*>(p) = v; }
FJ_LANE_INLINE v4d splat(double a) { return v4d{a, a, a, a}; }
FJ_LANE_INLINE v4l splatl(long long a) { return v4l{a, a, a, a}; }
// Lane by lane: a where the mask is all ones, b where it is zero (bits copied, no arithmetic).
FJ_LANE_INLINE v4d blend(v4l mask, v4d a, v4d b) {
  return (v4d)((mask & (v4l)a) | (~mask & (v4l)b));
}
// |x| as fabs computes it: the sign bit cleared (vector casts reinterpret the bits).
FJ_LANE_INLINE v4d vabs(v4d x) { return (v4d)((v4l)x & 0x7fffffffffffffffLL); }

// The exponential-RK4 coefficients of Plant::etd_coefficients for one run and joint (the
// same operations in the same order; tests/sim/test_batch.py holds
// the batched logs bit-identical to Simulator::run's).
// clang-format off
constexpr double kInvFact[19] = {
    1.0, 1.0, 1.0 / 2, 1.0 / 6, 1.0 / 24, 1.0 / 120, 1.0 / 720, 1.0 / 5040, 1.0 / 40320,
    1.0 / 362880, 1.0 / 3628800, 1.0 / 39916800, 1.0 / 479001600, 1.0 / 6227020800.0,
    1.0 / 87178291200.0, 1.0 / 1307674368000.0, 1.0 / 20922789888000.0,
    1.0 / 355687428096000.0, 1.0 / 6402373705728000.0};
constexpr double kTermLimit[17] = {
    0.0,     1e-17,   5.47e-9, 4.93e-6, 1.56e-4, 1.29e-3, 5.41e-3, 1.53e-2, 3.40e-2,
    6.40e-2, 1.07e-1, 1.64e-1, 2.36e-1, 3.24e-1, 4.26e-1, 5.42e-1, 6.73e-1};
// clang-format on

// The same numbers as four-lane rows (memory operands of the lanes' series loop).
template <std::size_t N>
struct Rows4 {
  alignas(32) double v[N][W];
};
template <std::size_t N>
constexpr Rows4<N> rows4(const double (&a)[N]) {
  Rows4<N> t{};
  for (std::size_t i = 0; i < N; ++i)
    for (int l = 0; l < W; ++l) t.v[i][l] = a[i];
  return t;
}
constexpr Rows4<19> kInvFact4 = rows4(kInvFact);
constexpr Rows4<17> kTermLimit4 = rows4(kTermLimit);

struct Etd {
  double eh, ef, p1h, b1, b2, b4;
};

FJ_LANE_INLINE Etd etd(double a0, double h) {
  Etd e;
  if (a0 == 0.0) {
    e.eh = 1.0;
    e.ef = 1.0;
    e.p1h = 1.0;
    e.b1 = 1.0 - 3.0 * 0.5 + 4.0 * kInvFact[3];
    e.b2 = 2.0 * 0.5 - 4.0 * kInvFact[3];
    e.b4 = 4.0 * kInvFact[3] - 0.5;
    return e;
  }
  const double c = -a0 * h;
  const double ac = std::fabs(c);
  double p1, p2, p3, em1h, em1;
  if (ac < 0.5) {
    int m = 1;
    while (m < 16 && !(ac < kTermLimit[m])) ++m;
    double s1 = kInvFact[m], s2 = kInvFact[m + 1], s3 = kInvFact[m + 2];
    for (int j = m - 2; j >= 0; --j) {
      s1 = s1 * c + kInvFact[j + 1];
      s2 = s2 * c + kInvFact[j + 2];
      s3 = s3 * c + kInvFact[j + 3];
    }
    p1 = s1;
    p2 = s2;
    p3 = s3;
    const double ch = 0.5 * c;
    double s = kInvFact[m];
    for (int j = m - 2; j >= 0; --j) s = s * ch + kInvFact[j + 1];
    e.p1h = s;
    em1h = ch * s;
    em1 = em1h * (2.0 + em1h);
  } else {
    em1h = std::expm1(0.5 * c);
    em1 = em1h * (2.0 + em1h);
    p1 = em1 / c;
    p2 = (em1 - c) / (c * c);
    p3 = (em1 - c - 0.5 * c * c) / (c * c * c);
    e.p1h = em1h / (0.5 * c);
  }
  e.eh = 1.0 + em1h;
  e.ef = 1.0 + em1;
  e.b1 = p1 - 3.0 * p2 + 4.0 * p3;
  e.b2 = 2.0 * p2 - 4.0 * p3;
  e.b4 = 4.0 * p3 - p2;
  return e;
}
}  // namespace

struct BatchTreeLanes;  // below: a RevoluteTree link of four runs

// The slots of BatchLanes::buf.
enum Slot : int {
  sK,
  sD,
  sInvB,
  sInvJ,
  sFc,
  sFl,
  sDfs,
  sInvVs,
  sR2m,
  sSigma0,
  sSigma1,
  sFv,
  sA0,
  sEh,
  sEf,
  sP1h,
  sB1,
  sB2,
  sB4,
  sZa,
  sTauM,
  sEl,
  sElMid,
  sElEnd,
  sEm,
  sEmMid,
  sEmEnd,
  kSlots
};

// Four runs side by side: element [j * W + l] is value j of lane l (a state component, or a
// joint's parameter).  Lanes past `used` repeat the last run; their results are dropped.
struct BatchLanes {
  std::size_t run[W] = {0, 0, 0, 0};
  int used = 0;
  // The runs' PlantInputs and state are not gathered yet (a new group): its next step
  // takes the full path (BatchSimulator::full_inputs).
  bool fresh = true;
  // Every run of the group has the same external torque signals (term for term, bit for
  // bit): fast_inputs evaluates them once, with the first run's Signals.
  bool shared_ext = false;
  // An earlier group (index in lanes_) whose shared signals are this group's, term for term
  // (-1: none), and the step at which a group last evaluated its shared signals in
  // fast_inputs: at the same step the values are copied from that group's lanes.
  int ext_src = -1;
  long ext_k = -1;
  double lim[W] = {0, 0, 0, 0};  // per lane: min(state_bound, DBL_MAX) of the run
  // After a step, bit l set: lane l's state failed Simulator::state_ok's test (|x| <= lim,
  // false for NaN), computed by the lane code on the new state.
  int bad = 0;
  long next_event = 0;  // the first step at which one of the runs ticks
  bool vexp = false;    // exact mode: exp_glibc_fma may stand for libm's exp
  // The per-joint values of the lanes, slot by slot in one buffer (Slot; slot s of joint i,
  // lane l at buf[s * P + i * W + l], P = n W), so that the lane code reaches each from one
  // base pointer; the named pointers below point into it.
  std::vector<double> buf;
  int P = 0;
  // parameters; r2m: the Stribeck tail's r^2 limit (friction_level_cache), -1 where
  // f_s == f_c (no lane's r^2 is below it: no exponential)
  double *K = nullptr, *D = nullptr, *inv_B = nullptr, *inv_J = nullptr, *f_c = nullptr,
         *f_l = nullptr, *dfs = nullptr, *inv_vs = nullptr, *r2m = nullptr, *sigma0 = nullptr,
         *sigma1 = nullptr, *f_v = nullptr;
  // the step's exponential-RK4 coefficients, and its inputs
  double *a0 = nullptr, *eh = nullptr, *ef = nullptr, *p1h = nullptr, *b1 = nullptr, *b2 = nullptr,
         *b4 = nullptr, *za = nullptr;
  double *tau_m = nullptr, *el = nullptr, *el_mid = nullptr, *el_end = nullptr, *em = nullptr,
         *em_mid = nullptr, *em_end = nullptr;
  std::vector<const FrictionParams*> fric;    // per joint and lane (the static models)
  std::vector<unsigned char> lugre;           // per joint (the same kind in every lane)
  std::vector<double> x, k1, k2, k3, k4, xs;  // 5 n per lane
  // The runs' links are RevoluteTrees (of one shape): their forward dynamics in the lanes
  // (else the links are independent inertias, inv_J).
  std::unique_ptr<BatchTreeLanes> tree;
  BatchLanes() = default;
  ~BatchLanes();
  BatchLanes(BatchLanes&&) = default;  // (buf's storage moves with it: the pointers stay valid)
  BatchLanes& operator=(BatchLanes&&) = default;
  BatchLanes(const BatchLanes&) = delete;
  BatchLanes& operator=(const BatchLanes&) = delete;
};

namespace {

// exp(x) of four lanes for x <= 0 (the Stribeck tail, exp(-r^2)), within a few ulp of
// libm's (the relaxed mode, exact = false): x = k ln 2 + r with |r| <= ln 2 / 2 (Cody and
// Waite's two-part ln 2, exact products for |k| < 2^21), exp(r) by its Taylor series to
// r^13 / 13! (truncation < 5e-18 relative), times 2^k built in the exponent bits.  Measured
// against glibc's exp on 4e6 arguments in [-44, 0]: at most 1 ulp apart, equal for 90 %.  Lanes
// below -708 (and NaN) give 0: there exp(x) |f_s - f_c| is far below the level's floor.
FJ_LANE_INLINE v4d ifact(int j) { return splat(kInvFact[j]); }

FJ_LANE_INLINE v4d vexp_neg(v4d x) {
  const v4l in = (v4l)(x >= splat(-708.0));
  x = blend(in, x, splat(0.0));
  const v4d shifter = splat(0x1.8p52);
  const v4d t = x * splat(1.4426950408889634) + shifter;  // 1.5 2^52 + round(x / ln 2)
  const v4d kd = t - shifter;
  const v4l ki = (v4l)t - (v4l)shifter;
  const v4d r =
      (x - kd * splat(6.93147180369123816490e-01)) - kd * splat(1.90821492927058770002e-10);
  // 1 + (r + r^2 Q(r)), Q of degree 11 by Estrin's scheme (a short dependency chain: this
  // exp sits on the RK4 stages' critical path); within 1 ulp of libm's exp on [-44, 0].
  const v4d r2 = r * r, r4 = r2 * r2, r8 = r4 * r4;
  const v4d q0 = (ifact(2) + ifact(3) * r) + (ifact(4) + ifact(5) * r) * r2;
  const v4d q1 = (ifact(6) + ifact(7) * r) + (ifact(8) + ifact(9) * r) * r2;
  const v4d q2 = (ifact(10) + ifact(11) * r) + (ifact(12) + ifact(13) * r) * r2;
  const v4d p = splat(1.0) + (r + r2 * ((q0 + q1 * r4) + q2 * r8));
  const v4d scale = (v4d)((ki + splatl(1023)) << 52);
  return blend(in, p * scale, splat(0.0));
}

// exp(x) of four lanes bit for bit as glibc's exp computes it on a CPU with FMA (glibc >=
// 2.28 picks its FMA variant there; e_exp.c): x = k ln 2 / 128 + r, 2^(k/128) from a
// table as scale (1 + tail), a degree-5 polynomial, with the same fused multiply-adds.
// For 2^-54 <= |x| < 512 (glibc's main path); the caller checks the range and, once a
// process, that this function and the process's libm agree (exact_vector_exp()).
// kExpTab[2k] = tail, kExpTab[2k + 1] = bits(scale) - (k << 45), where scale is 2^(k/128)
// rounded to a double and tail (2^(k/128) - scale) / scale rounded: the values of glibc's
// __exp_data.tab, regenerated from that definition with exact arithmetic.
// clang-format off
const std::uint64_t kExpTab[256] = {
    0x0000000000000000ULL, 0x3ff0000000000000ULL, 0x3c9b3b4f1a88bf6eULL, 0x3feff63da9fb3335ULL,
    0xbc7160139cd8dc5dULL, 0x3fefec9a3e778061ULL, 0xbc905e7a108766d1ULL, 0x3fefe315e86e7f85ULL,
    0x3c8cd2523567f613ULL, 0x3fefd9b0d3158574ULL, 0xbc8bce8023f98efaULL, 0x3fefd06b29ddf6deULL,
    0x3c60f74e61e6c861ULL, 0x3fefc74518759bc8ULL, 0x3c90a3e45b33d399ULL, 0x3fefbe3ecac6f383ULL,
    0x3c979aa65d837b6dULL, 0x3fefb5586cf9890fULL, 0x3c8eb51a92fdeffcULL, 0x3fefac922b7247f7ULL,
    0x3c3ebe3d702f9cd1ULL, 0x3fefa3ec32d3d1a2ULL, 0xbc6a033489906e0bULL, 0x3fef9b66affed31bULL,
    0xbc9556522a2fbd0eULL, 0x3fef9301d0125b51ULL, 0xbc5080ef8c4eea55ULL, 0x3fef8abdc06c31ccULL,
    0xbc91c923b9d5f416ULL, 0x3fef829aaea92de0ULL, 0x3c80d3e3e95c55afULL, 0x3fef7a98c8a58e51ULL,
    0xbc801b15eaa59348ULL, 0x3fef72b83c7d517bULL, 0xbc8f1ff055de323dULL, 0x3fef6af9388c8deaULL,
    0x3c8b898c3f1353bfULL, 0x3fef635beb6fcb75ULL, 0xbc96d99c7611eb26ULL, 0x3fef5be084045cd4ULL,
    0x3c9aecf73e3a2f60ULL, 0x3fef54873168b9aaULL, 0xbc8fe782cb86389dULL, 0x3fef4d5022fcd91dULL,
    0x3c8a6f4144a6c38dULL, 0x3fef463b88628cd6ULL, 0x3c807a05b0e4047dULL, 0x3fef3f49917ddc96ULL,
    0x3c968efde3a8a894ULL, 0x3fef387a6e756238ULL, 0x3c875e18f274487dULL, 0x3fef31ce4fb2a63fULL,
    0x3c80472b981fe7f2ULL, 0x3fef2b4565e27cddULL, 0xbc96b87b3f71085eULL, 0x3fef24dfe1f56381ULL,
    0x3c82f7e16d09ab31ULL, 0x3fef1e9df51fdee1ULL, 0xbc3d219b1a6fbffaULL, 0x3fef187fd0dad990ULL,
    0x3c8b3782720c0ab4ULL, 0x3fef1285a6e4030bULL, 0x3c6e149289cecb8fULL, 0x3fef0cafa93e2f56ULL,
    0x3c834d754db0abb6ULL, 0x3fef06fe0a31b715ULL, 0x3c864201e2ac744cULL, 0x3fef0170fc4cd831ULL,
    0x3c8fdd395dd3f84aULL, 0x3feefc08b26416ffULL, 0xbc86a3803b8e5b04ULL, 0x3feef6c55f929ff1ULL,
    0xbc924aedcc4b5068ULL, 0x3feef1a7373aa9cbULL, 0xbc9907f81b512d8eULL, 0x3feeecae6d05d866ULL,
    0xbc71d1e83e9436d2ULL, 0x3feee7db34e59ff7ULL, 0xbc991919b3ce1b15ULL, 0x3feee32dc313a8e5ULL,
    0x3c859f48a72a4c6dULL, 0x3feedea64c123422ULL, 0xbc9312607a28698aULL, 0x3feeda4504ac801cULL,
    0xbc58a78f4817895bULL, 0x3feed60a21f72e2aULL, 0xbc7c2c9b67499a1bULL, 0x3feed1f5d950a897ULL,
    0x3c4363ed60c2ac11ULL, 0x3feece086061892dULL, 0x3c9666093b0664efULL, 0x3feeca41ed1d0057ULL,
    0x3c6ecce1daa10379ULL, 0x3feec6a2b5c13cd0ULL, 0x3c93ff8e3f0f1230ULL, 0x3feec32af0d7d3deULL,
    0x3c7690cebb7aafb0ULL, 0x3feebfdad5362a27ULL, 0x3c931dbdeb54e077ULL, 0x3feebcb299fddd0dULL,
    0xbc8f94340071a38eULL, 0x3feeb9b2769d2ca7ULL, 0xbc87deccdc93a349ULL, 0x3feeb6daa2cf6642ULL,
    0xbc78dec6bd0f385fULL, 0x3feeb42b569d4f82ULL, 0xbc861246ec7b5cf6ULL, 0x3feeb1a4ca5d920fULL,
    0x3c93350518fdd78eULL, 0x3feeaf4736b527daULL, 0x3c7b98b72f8a9b05ULL, 0x3feead12d497c7fdULL,
    0x3c9063e1e21c5409ULL, 0x3feeab07dd485429ULL, 0x3c34c7855019c6eaULL, 0x3feea9268a5946b7ULL,
    0x3c9432e62b64c035ULL, 0x3feea76f15ad2148ULL, 0xbc8ce44a6199769fULL, 0x3feea5e1b976dc09ULL,
    0xbc8c33c53bef4da8ULL, 0x3feea47eb03a5585ULL, 0xbc845378892be9aeULL, 0x3feea34634ccc320ULL,
    0xbc93cedd78565858ULL, 0x3feea23882552225ULL, 0x3c5710aa807e1964ULL, 0x3feea155d44ca973ULL,
    0xbc93b3efbf5e2228ULL, 0x3feea09e667f3bcdULL, 0xbc6a12ad8734b982ULL, 0x3feea012750bdabfULL,
    0xbc6367efb86da9eeULL, 0x3fee9fb23c651a2fULL, 0xbc80dc3d54e08851ULL, 0x3fee9f7df9519484ULL,
    0xbc781f647e5a3ecfULL, 0x3fee9f75e8ec5f74ULL, 0xbc86ee4ac08b7db0ULL, 0x3fee9f9a48a58174ULL,
    0xbc8619321e55e68aULL, 0x3fee9feb564267c9ULL, 0x3c909ccb5e09d4d3ULL, 0x3feea0694fde5d3fULL,
    0xbc7b32dcb94da51dULL, 0x3feea11473eb0187ULL, 0x3c94ecfd5467c06bULL, 0x3feea1ed0130c132ULL,
    0x3c65ebe1abd66c55ULL, 0x3feea2f336cf4e62ULL, 0xbc88a1c52fb3cf42ULL, 0x3feea427543e1a12ULL,
    0xbc9369b6f13b3734ULL, 0x3feea589994cce13ULL, 0xbc805e843a19ff1eULL, 0x3feea71a4623c7adULL,
    0xbc94d450d872576eULL, 0x3feea8d99b4492edULL, 0x3c90ad675b0e8a00ULL, 0x3feeaac7d98a6699ULL,
    0x3c8db72fc1f0eab4ULL, 0x3feeace5422aa0dbULL, 0xbc65b6609cc5e7ffULL, 0x3feeaf3216b5448cULL,
    0x3c7bf68359f35f44ULL, 0x3feeb1ae99157736ULL, 0xbc93091fa71e3d83ULL, 0x3feeb45b0b91ffc6ULL,
    0xbc5da9b88b6c1e29ULL, 0x3feeb737b0cdc5e5ULL, 0xbc6c23f97c90b959ULL, 0x3feeba44cbc8520fULL,
    0xbc92434322f4f9aaULL, 0x3feebd829fde4e50ULL, 0xbc85ca6cd7668e4bULL, 0x3feec0f170ca07baULL,
    0x3c71affc2b91ce27ULL, 0x3feec49182a3f090ULL, 0x3c6dd235e10a73bbULL, 0x3feec86319e32323ULL,
    0xbc87c50422622263ULL, 0x3feecc667b5de565ULL, 0x3c8b1c86e3e231d5ULL, 0x3feed09bec4a2d33ULL,
    0xbc91bbd1d3bcbb15ULL, 0x3feed503b23e255dULL, 0x3c90cc319cee31d2ULL, 0x3feed99e1330b358ULL,
    0x3c8469846e735ab3ULL, 0x3feede6b5579fdbfULL, 0xbc82dfcd978e9db4ULL, 0x3feee36bbfd3f37aULL,
    0x3c8c1a7792cb3387ULL, 0x3feee89f995ad3adULL, 0xbc907b8f4ad1d9faULL, 0x3feeee07298db666ULL,
    0xbc55c3d956dcaebaULL, 0x3feef3a2b84f15fbULL, 0xbc90a40e3da6f640ULL, 0x3feef9728de5593aULL,
    0xbc68d6f438ad9334ULL, 0x3feeff76f2fb5e47ULL, 0xbc91eee26b588a35ULL, 0x3fef05b030a1064aULL,
    0x3c74ffd70a5fddcdULL, 0x3fef0c1e904bc1d2ULL, 0xbc91bdfbfa9298acULL, 0x3fef12c25bd71e09ULL,
    0x3c736eae30af0cb3ULL, 0x3fef199bdd85529cULL, 0x3c8ee3325c9ffd94ULL, 0x3fef20ab5fffd07aULL,
    0x3c84e08fd10959acULL, 0x3fef27f12e57d14bULL, 0x3c63cdaf384e1a67ULL, 0x3fef2f6d9406e7b5ULL,
    0x3c676b2c6c921968ULL, 0x3fef3720dcef9069ULL, 0xbc808a1883ccb5d2ULL, 0x3fef3f0b555dc3faULL,
    0xbc8fad5d3ffffa6fULL, 0x3fef472d4a07897cULL, 0xbc900dae3875a949ULL, 0x3fef4f87080d89f2ULL,
    0x3c74a385a63d07a7ULL, 0x3fef5818dcfba487ULL, 0xbc82919e2040220fULL, 0x3fef60e316c98398ULL,
    0x3c8e5a50d5c192acULL, 0x3fef69e603db3285ULL, 0x3c843a59ac016b4bULL, 0x3fef7321f301b460ULL,
    0xbc82d52107b43e1fULL, 0x3fef7c97337b9b5fULL, 0xbc892ab93b470dc9ULL, 0x3fef864614f5a129ULL,
    0x3c74b604603a88d3ULL, 0x3fef902ee78b3ff6ULL, 0x3c83c5ec519d7271ULL, 0x3fef9a51fbc74c83ULL,
    0xbc8ff7128fd391f0ULL, 0x3fefa4afa2a490daULL, 0xbc8dae98e223747dULL, 0x3fefaf482d8e67f1ULL,
    0x3c8ec3bc41aa2008ULL, 0x3fefba1bee615a27ULL, 0x3c842b94c3a9eb32ULL, 0x3fefc52b376bba97ULL,
    0x3c8a64a931d185eeULL, 0x3fefd0765b6e4540ULL, 0xbc8e37bae43be3edULL, 0x3fefdbfdad9cbe14ULL,
    0x3c77893b4d91cd9dULL, 0x3fefe7c1819e90d8ULL, 0x3c5305c14160cc89ULL, 0x3feff3c22b8f71f1ULL,
};
// clang-format on

#if FJ_HAVE_CLONES
// The four lanes in registers (inlined into the AVX2 + FMA lane code; batch.cpp is compiled
// with -ffp-contract=off, so only the fused multiply-adds written here are fused): the
// table's two words of each lane by two AVX2 gathers.
#define FJ_FMA_TARGET __attribute__((target("avx2,fma")))
FJ_LANE_INLINE FJ_FMA_TARGET v4d exp_fma4(v4d x) {
  v4d kd = __builtin_ia32_vfmaddpd256(x, splat(0x1.71547652b82fep+7), splat(0x1.8p52));
  const v4l ki = (v4l)kd;
  kd = kd - splat(0x1.8p52);
  v4d r = __builtin_ia32_vfmaddpd256(kd, splat(-0x1.62e42fefa0000p-8), x);
  r = __builtin_ia32_vfmaddpd256(kd, splat(-0x1.cf79abc9e3b3ap-47), r);
  // per lane, as glibc: idx = 2 (k % 128), tail = T[idx], sbits = T[idx + 1] + (k << 45),
  // k the bits of kd (unsigned arithmetic)
  const v4q k = (v4q)ki;
  const __m256i idx = (__m256i)((k & 127) << 1);
  const auto* tab = reinterpret_cast<const long long*>(kExpTab);
  const v4d tail = (v4d)_mm256_i64gather_epi64(tab, idx, 8);
  const v4q sbits = (v4q)_mm256_i64gather_epi64(tab + 1, idx, 8) + (k << 45);
  const v4d p23 =
      __builtin_ia32_vfmaddpd256(r, splat(0x1.555555555543cp-3), splat(0x1.ffffffffffdbdp-2));
  const v4d tr = r + tail;
  const v4d r2 = r * r;
  const v4d p45 =
      __builtin_ia32_vfmaddpd256(r, splat(0x1.1111167a4d017p-7), splat(0x1.55555cf172b91p-5));
  const v4d t = __builtin_ia32_vfmaddpd256(p23, r2, tr);
  const v4d tmp = __builtin_ia32_vfmaddpd256(r2 * r2, p45, t);
  const v4d scale = (v4d)sbits;
  return __builtin_ia32_vfmaddpd256(scale, tmp, scale);
}

// The same for four arguments in memory (the probe below, and the lane code built without FMA).
FJ_FMA_TARGET __attribute__((noinline)) void exp_glibc_fma(const double* xp, double* yp) {
  st(yp, exp_fma4(ld(xp)));
}

// Whether the lanes may take exp_glibc_fma for libm's exp: a CPU with AVX2 and FMA, and the
// process's exp giving the same bits on 6000 arguments spread over (-512, 0) (another libm,
// or glibc's variant without FMA, fails this and the lanes call libm per lane).
bool exact_vector_exp() {
  static const bool ok = [] {
    __builtin_cpu_init();
    if (!__builtin_cpu_supports("avx2") || !__builtin_cpu_supports("fma")) return false;
    double x[W], y[W];
    for (int i = 0; i < 6000; i += W) {
      for (int l = 0; l < W; ++l) {
        const int j = i + l;  // 2000 each on (-60, 0), (-1e-3, 0) and (-512, 0)
        const double u = std::fmod((j + 0.5) * 0.6180339887498949, 1.0);
        x[l] = -u * (j < 2000 ? 60.0 : (j < 4000 ? 1e-3 : 511.0)) - 0x1p-50;
      }
      exp_glibc_fma(x, y);
      for (int l = 0; l < W; ++l) {
        const double e = std::exp(x[l]);
        if (std::memcmp(&e, &y[l], sizeof e) != 0) return false;
      }
    }
    return true;
  }();
  return ok;
}
#else
void exp_glibc_fma(const double*, double*) {}
bool exact_vector_exp() { return false; }
#endif

// The instruction-set specifics of the lane code, as template parameters: IsaBase is the
// vector-extension code of every clone (the AVX2 clone without FMA and the x86-64 baseline:
// glibc's exp bits by the out-of-line call); IsaFma the AVX2 + FMA build, which inlines
// that exponential and tests masks with one instruction.
struct IsaBase {
  static FJ_LANE_INLINE bool any(v4l m) { return (m[0] | m[1] | m[2] | m[3]) != 0; }
  // bit l: lane l of the mask is set
  static FJ_LANE_INLINE int bits(v4l m) {
    return (m[0] != 0) | (m[1] != 0) << 1 | (m[2] != 0) << 2 | (m[3] != 0) << 3;
  }
  static FJ_LANE_INLINE v4d exp_glibc(v4d x) {
    double a[W], e[W];
    st(a, x);
    exp_glibc_fma(a, e);
    return ld(e);
  }
};
#if FJ_HAVE_CLONES
// (not always_inline: a template below that calls them has no target of its own; the
// entry points that instantiate them with IsaFma are flattened, which inlines them there)
struct IsaFma {
  static inline FJ_FMA_TARGET bool any(v4l m) {
    return !_mm256_testz_si256((__m256i)m, (__m256i)m);
  }
  static inline FJ_FMA_TARGET v4d exp_glibc(v4d x) { return exp_fma4(x); }
  static inline FJ_FMA_TARGET int bits(v4l m) { return _mm256_movemask_pd((__m256d)m); }
};
#endif

}  // namespace

// ---- The revolute tree of four runs in the lanes ------------------------------------------
// RevoluteTree::forward_dynamics (kinematics_kernel, then passes_kernel) of four runs side by
// side, one run per lane: each scalar of the scalar kernels is a v4d here, and each lane
// performs exactly the scalar kernels' operations in their order (their packets of two rows
// are elementwise IEEE operations, so a row's sum is the same sum either way), sin and cos by
// the same libm calls.  The lanes may hold four different trees of the same shape (parents):
// every fixed number is a lane value too.  (alignas: v4d is 16-byte aligned in the baseline
// build but its AVX2 clones load it 32-byte aligned, so its storage is 32-byte aligned, every
// v4d at a multiple of 32.)
struct alignas(32) BatchTreeBody {
  v4d R[9], p[3], mass, com[3], inertia[9];  // RevoluteTree::Fixed, lane by lane
  int parent = -1;
};
struct alignas(32) BatchTreeWork {
  v4d q, dq, tau, ddq;  // the call's arguments and result
  v4d s, c, R[9], p[3], axis[3], moment[3], w[3], v[3], cw[3], cv[3], com[3], Ic[9], IA[36], pA[6],
      U[6], D, u;  // RevoluteTree::Work
};
struct alignas(32) BatchTreeLanes {
  alignas(32) v4d gravity[3];
  std::vector<BatchTreeBody> body;
  std::vector<BatchTreeWork> work;
  void (*fd)(BatchTreeLanes&) = nullptr;  // the lane code's tree_fd_* below
  // the lanes of runs (BatchLanes::used): the padding lanes after them repeat the last run
  // and take its sines and cosines instead of calling libm again (their results are dropped)
  int used = W;
};

namespace {
// y = A x, A column-major (revolute_tree.cpp's mul3)
FJ_LANE_INLINE void tmul3(const v4d* A, v4d x0, v4d x1, v4d x2, v4d* y) {
  y[0] = (A[0] * x0 + A[3] * x1) + A[6] * x2;
  y[1] = (A[1] * x0 + A[4] * x1) + A[7] * x2;
  y[2] = A[2] * x0 + (A[5] * x1 + A[8] * x2);
}
FJ_LANE_INLINE void tmul33(const v4d* A, const v4d* B, v4d* C) {
  for (int j = 0; j < 3; ++j) tmul3(A, B[3 * j], B[3 * j + 1], B[3 * j + 2], C + 3 * j);
}
FJ_LANE_INLINE v4d tdot3(const v4d* a, const v4d* b) {
  return (a[0] * b[0] + a[1] * b[1]) + a[2] * b[2];
}
FJ_LANE_INLINE void tcross3(const v4d* a, const v4d* b, v4d* r) {
  r[0] = a[1] * b[2] - a[2] * b[1];
  r[1] = a[2] * b[0] - a[0] * b[2];
  r[2] = a[0] * b[1] - a[1] * b[0];
}

// RevoluteTree::kinematics_kernel
FJ_LANE_INLINE void tree_kinematics(BatchTreeLanes& T) {
  const int n = static_cast<int>(T.body.size());
  BatchTreeWork* work = T.work.data();
  const BatchTreeBody* fixed = T.body.data();
  const int used = T.used;
  for (int i = 0; i < n; ++i) {
    BatchTreeWork& w = work[i];
    for (int l = 0; l < used; ++l) {
      const double qi = w.q[l];  // one load: sin and cos of it become one sincos call
      w.s[l] = std::sin(qi);
      w.c[l] = std::cos(qi);
    }
    for (int l = used; l < W; ++l) {
      w.s[l] = w.s[used - 1];
      w.c[l] = w.c[used - 1];
    }
  }
  for (int i = 0; i < n; ++i) {
    const BatchTreeBody& f = fixed[i];
    BatchTreeWork& w = work[i];
    v4d* p = w.p;
    v4d Tm[9];
    if (f.parent < 0) {
      for (int k = 0; k < 9; ++k) Tm[k] = f.R[k];
      for (int k = 0; k < 3; ++k) p[k] = f.p[k];
    } else {
      const BatchTreeWork& wp = work[f.parent];
      tmul33(wp.R, f.R, Tm);
      v4d t[3];
      tmul3(wp.R, f.p[0], f.p[1], f.p[2], t);
      for (int k = 0; k < 3; ++k) p[k] = t[k] + wp.p[k];
    }
    const v4d s = w.s, c = w.c;
    v4d* R = w.R;
    for (int k = 0; k < 3; ++k) {
      R[k] = c * Tm[k] + s * Tm[3 + k];
      R[3 + k] = c * Tm[3 + k] - s * Tm[k];
      R[6 + k] = Tm[6 + k];
    }
    v4d* axis = w.axis;
    for (int k = 0; k < 3; ++k) axis[k] = Tm[6 + k];
    v4d* moment = w.moment;
    tcross3(p, axis, moment);
    const v4d qd = w.dq;
    v4d* vw = w.w;
    v4d* vv = w.v;
    if (f.parent < 0) {
      for (int k = 0; k < 3; ++k) {
        vw[k] = axis[k] * qd;
        vv[k] = moment[k] * qd;
        w.cw[k] = splat(0.0);
        w.cv[k] = splat(0.0);
      }
    } else {
      const BatchTreeWork& wp = work[f.parent];
      for (int k = 0; k < 3; ++k) {
        vw[k] = wp.w[k] + axis[k] * qd;
        vv[k] = wp.v[k] + moment[k] * qd;
      }
      v4d a[3], b[3], d[3];
      tcross3(vw, axis, a);
      tcross3(vw, moment, b);
      tcross3(vv, axis, d);
      for (int k = 0; k < 3; ++k) {
        w.cw[k] = a[k] * qd;
        w.cv[k] = (b[k] + d[k]) * qd;
      }
    }
    v4d t[3];
    tmul3(R, f.com[0], f.com[1], f.com[2], t);
    for (int k = 0; k < 3; ++k) w.com[k] = t[k] + p[k];
    v4d RI[9];
    tmul33(R, f.inertia, RI);
    for (int j = 0; j < 3; ++j) tmul3(RI, R[j], R[j + 3], R[j + 6], w.Ic + 3 * j);
  }
}

// RevoluteTree::passes_kernel (with its articulated_U and articulated_update)
FJ_LANE_INLINE void tree_passes(BatchTreeLanes& T) {
  const int n = static_cast<int>(T.body.size());
  BatchTreeWork* work = T.work.data();
  const BatchTreeBody* fixed = T.body.data();
  const v4d zero = splat(0.0);
  for (int i = 0; i < n; ++i) {
    const v4d m = fixed[i].mass;
    BatchTreeWork& w = work[i];
    const v4d* c = w.com;
    const v4d* Ic = w.Ic;
    v4d* IA = w.IA;
    const v4d sn = tdot3(c, c), snz = sn * zero;
    const v4d mz = m * zero, nm = -m;
    for (int k = 0; k < 3; ++k)
      for (int r = 0; r < 3; ++r)
        IA[r + 6 * k] = Ic[r + 3 * k] + m * ((r == k ? sn : snz) - c[r] * c[k]);
    const v4d cx[9] = {zero, c[2], -c[1], -c[2], zero, c[0], c[1], -c[0], zero};
    for (int k = 0; k < 3; ++k)
      for (int r = 0; r < 3; ++r) {
        IA[r + 6 * (k + 3)] = m * cx[r + 3 * k];
        IA[r + 3 + 6 * k] = nm * cx[r + 3 * k];
      }
    for (int k = 3; k < 6; ++k)
      for (int r = 3; r < 6; ++r) IA[r + 6 * k] = r == k ? m : mz;
    const v4d* vw = w.w;
    const v4d* vv = w.v;
    v4d cxw[3], hl[3], ha[3], t[3];
    tcross3(c, vw, cxw);
    for (int k = 0; k < 3; ++k) hl[k] = m * (vv[k] - cxw[k]);
    ha[0] = (Ic[0] * vw[0] + Ic[3] * vw[1]) + Ic[6] * vw[2];
    ha[1] = (Ic[1] * vw[0] + Ic[4] * vw[1]) + Ic[7] * vw[2];
    ha[2] = Ic[2] * vw[0] + (Ic[5] * vw[1] + Ic[8] * vw[2]);
    tcross3(c, hl, t);
    for (int k = 0; k < 3; ++k) ha[k] += t[k];
    v4d a[3], b[3];
    tcross3(vw, ha, a);
    tcross3(vv, hl, b);
    v4d* pA = w.pA;
    for (int k = 0; k < 3; ++k) pA[k] = a[k] + b[k];
    tcross3(vw, hl, pA + 3);
  }
  for (int i = n - 1; i >= 0; --i) {
    BatchTreeWork& w = work[i];
    const v4d* axis = w.axis;
    const v4d* moment = w.moment;
    const v4d* IA = w.IA;
    v4d* U = w.U;
    for (int r = 0; r < 6; ++r)
      U[r] = ((IA[r] * axis[0] + IA[r + 6] * axis[1]) + IA[r + 12] * axis[2]) +
             ((IA[r + 18] * moment[0] + IA[r + 24] * moment[1]) + IA[r + 30] * moment[2]);
    w.D = tdot3(axis, U) + tdot3(moment, U + 3);
    const v4d* pA = w.pA;
    w.u = w.tau - (tdot3(axis, pA) + tdot3(moment, pA + 3));
    const int p = fixed[i].parent;
    if (p < 0) continue;
    BatchTreeWork& wp = work[p];
    const v4d Dinv = splat(1.0) / w.D;
    v4d UD[6], c6[6];
    for (int r = 0; r < 6; ++r) UD[r] = U[r] * Dinv;
    for (int k = 0; k < 3; ++k) {
      c6[k] = w.cw[k];
      c6[k + 3] = w.cv[k];
    }
    v4d S[6];
    v4d* pIA = wp.IA;
    for (int k = 0; k < 6; ++k) {
      const v4d Uk = U[k], ck = c6[k];
      for (int r = 0; r < 6; ++r) {
        const v4d ia = IA[r + 6 * k] - UD[r] * Uk;
        S[r] = k == 0 ? ia * ck : S[r] + ia * ck;
        pIA[r + 6 * k] += ia;
      }
    }
    v4d* ppA = wp.pA;
    for (int r = 0; r < 6; ++r) {
      ppA[r] += pA[r] + UD[r] * w.u;
      ppA[r] += S[r];
    }
  }
  for (int i = 0; i < n; ++i) {
    BatchTreeWork& w = work[i];
    const int p = fixed[i].parent;
    v4d aw[3], av[3];
    if (p < 0) {
      for (int k = 0; k < 3; ++k) {
        aw[k] = splat(0.0);
        av[k] = -T.gravity[k];
      }
    } else {
      for (int k = 0; k < 3; ++k) {
        aw[k] = work[p].cw[k] + w.cw[k];
        av[k] = work[p].cv[k] + w.cv[k];
      }
    }
    const v4d* U = w.U;
    const v4d a = (w.u - tdot3(U, aw) - tdot3(U + 3, av)) / w.D;
    w.ddq = a;
    for (int k = 0; k < 3; ++k) {
      w.cw[k] = aw[k] + w.axis[k] * a;
      w.cv[k] = av[k] + w.moment[k] * a;
    }
  }
}

// The forward dynamics of the four lanes (work[i].q, dq, tau -> work[i].ddq), one entry
// point per lane code (the function-clone scheme of the plant's lane code below).
void tree_fd_generic(BatchTreeLanes& T) {
  tree_kinematics(T);
  tree_passes(T);
}
#if FJ_HAVE_CLONES
__attribute__((target("avx2"))) void tree_fd_avx2(BatchTreeLanes& T) {
  tree_kinematics(T);
  tree_passes(T);
}
FJ_FMA_TARGET void tree_fd_fma(BatchTreeLanes& T) {
  tree_kinematics(T);
  tree_passes(T);
}
#endif
}  // namespace

BatchLanes::~BatchLanes() = default;

namespace {

// LuGre decay rate a = sigma0 |v| / g(v, tau_s) of every lane (lugre_rate with the level
// cache).  The Stribeck exponential exp(-r^2): 1 where r^2 < 2^-54 (the correctly rounded
// value, which libm returns: glibc's exp takes 1 + x there), so g + (f_s - f_c) exactly;
// elsewhere, exact: libm's exp per lane (the scalar code's call), else one vector exp.
// b: the joint's values in the group's buffer (BatchLanes::buf + i W), P its slot stride.
template <class Isa>
FJ_LANE_INLINE v4d lane_rate(const BatchLanes& L, const double* b, int P, v4d v, v4d tau_s,
                             bool exact) {
  v4d g = ld(b + sFc * P) + ld(b + sFl * P) * vabs(tau_s);
  const v4d r = v * ld(b + sInvVs * P);
  const v4d r2 = r * r;
  const v4l tail = (v4l)(r2 < ld(b + sR2m * P));
  const v4l one = tail & (v4l)(r2 < splat(0x1p-54));
  const v4d dfs = ld(b + sDfs * P);
  g = blend(one, g + dfs, g);
  const v4l rest = tail & ~one;
  if (Isa::any(rest)) {
    if (exact && L.vexp && !Isa::any(rest & ~(v4l)(r2 < splat(512.0)))) {
      // libm's bits by the vector exp (every lane that needs it in glibc's main path)
      g = blend(rest, g + dfs * Isa::exp_glibc(-r2), g);
    } else if (exact) {
      for (int l = 0; l < W; ++l)
        if (rest[l]) g[l] += b[sDfs * P + l] * std::exp(-r2[l]);
    } else {
      g = blend(rest, g + dfs * vexp_neg(-r2), g);
    }
  }
  // g > 1e-12 ? g : 1e-12, lane by lane (a NaN level takes the floor, as in lugre_rate)
  const v4l big = (v4l)(g > splat(1e-12));
  const v4l sel = (big & (v4l)g) | (~big & (v4l)splat(1e-12));
  return ld(b + sSigma0 * P) * vabs(v) / (v4d)sel;
}

// Plant::rhs_split for every lane: the joint forces joint by joint, then the link's forward
// dynamics: independent inertias (ddq = tau_link / J), or the lanes' RevoluteTree.
template <class Isa>
FJ_LANE_INLINE void lane_rhs(const BatchLanes& L, int n, const double* x, double* dx, bool first,
                             int stage, bool exact) {
  const double* el = stage == 0 ? L.el : (stage == 1 ? L.el_mid : L.el_end);
  const double* em = stage == 0 ? L.em : (stage == 1 ? L.em_mid : L.em_end);
  BatchTreeLanes* const tree = L.tree.get();
  for (int i = 0; i < n; ++i) {
    const int o = i * W;
    const v4d qi = ld(x + o), dqi = ld(x + (n + i) * W), th = ld(x + (2 * n + i) * W),
              v = ld(x + (3 * n + i) * W);
    const v4d tau_s = ld(&L.K[o]) * (th - qi) + ld(&L.D[o]) * (v - dqi);
    v4d tau_f, dz = splat(0.0);
    if (L.lugre[i]) {
      const v4d z = ld(x + (4 * n + i) * W);
      const v4d a0 = ld(&L.a0[o]);
      const v4d a = first ? a0 : lane_rate<Isa>(L, L.buf.data() + o, L.P, v, tau_s, exact);
      const v4d zdot = v - a * z;
      tau_f = -(ld(&L.sigma0[o]) * z + ld(&L.sigma1[o]) * zdot + ld(&L.f_v[o]) * v);
      dz = v - (a - a0) * z;
    } else {
      for (int l = 0; l < W; ++l) tau_f[l] = static_friction(*L.fric[o + l], v[l], tau_s[l]);
    }
    const v4d tl = tau_s + ld(el + o);
    st(dx + (2 * n + i) * W, v);
    st(dx + (3 * n + i) * W, (ld(&L.tau_m[o]) + tau_f - tau_s + ld(em + o)) * ld(&L.inv_B[o]));
    st(dx + (4 * n + i) * W, dz);
    st(dx + o, dqi);
    if (tree) {
      BatchTreeWork& w = tree->work[i];
      w.q = qi;
      w.dq = dqi;
      w.tau = tl;
    } else {
      st(dx + (n + i) * W, tl * ld(&L.inv_J[o]));
    }
  }
  if (!tree) return;
  tree->fd(*tree);
  for (int i = 0; i < n; ++i) st(dx + (n + i) * W, tree->work[i].ddq);
}

// etd() for the four lanes at once when each lane's bristle rate is 0 or takes the Taylor
// branch (|a0 h| < 0.5: the sliding and pre-sliding steps); false (nothing written) when
// a lane needs expm1.  Lane l's Horner recursions run j = m_l - 2 ... 0 from
// s = 1 / m_l! (etd()'s m_l terms).  All lanes run j = m_max - 2 ... 0 from
// s = 1 / m_max!: a step j of lane l's own recursion (j <= m_l - 2) multiplies by c, the
// steps before it by +0, so that s = 0 + 1 / (j + 1)! exactly and the first step of its own
// recursion starts from 1 / m_l!, as etd()'s does.  The same operations on the same
// numbers, so the same bits.  j <= m_l - 2 is ac >= kTermLimit[j + 1] (m_l is 1 + the
// number of the increasing limits 1..15 that ac reaches).
template <class Isa>
FJ_LANE_INLINE bool lanes_etd_series(double* b, int P, v4d a0, double h) {
  const v4d c = -a0 * splat(h);
  const v4d ac = vabs(c);
  // a lane at rest has ac = 0: it passes, and takes etd(0, h) below
  if (Isa::any(~(v4l)(ac < splat(0.5)))) return false;  // a lane needs expm1 (NaN too)
  const v4l rest = (v4l)(a0 == splat(0.0));
  const Etd e0 = etd(0.0, h);
  if (!Isa::any(~rest)) {
    st(b + sEh * P, splat(e0.eh));
    st(b + sEf * P, splat(e0.ef));
    st(b + sP1h * P, splat(e0.p1h));
    st(b + sB1 * P, splat(e0.b1));
    st(b + sB2 * P, splat(e0.b2));
    st(b + sB4 * P, splat(e0.b4));
    return true;
  }
  // the largest lane's (std::max's comparisons, written out: no call in the lane code)
  const double a01 = ac[0] < ac[1] ? ac[1] : ac[0], a23 = ac[2] < ac[3] ? ac[3] : ac[2];
  const double am = a01 < a23 ? a23 : a01;
  int j0 = -1;  // m_max - 2
  while (j0 < 14 && !(am < kTermLimit[j0 + 2])) ++j0;
  v4d s1 = ld(kInvFact4.v[j0 + 2]), s2 = ld(kInvFact4.v[j0 + 3]), s3 = ld(kInvFact4.v[j0 + 4]);
  v4d s = s1;
  const v4d ch = splat(0.5) * c;
  for (int j = j0; j >= 0; --j) {
    const v4l on = (v4l)(ac >= ld(kTermLimit4.v[j + 1]));  // lanes whose recursion has step j
    const v4d cj = (v4d)(on & (v4l)c), chj = (v4d)(on & (v4l)ch);
    const v4d f1 = ld(kInvFact4.v[j + 1]);
    s1 = s1 * cj + f1;
    s2 = s2 * cj + ld(kInvFact4.v[j + 2]);
    s3 = s3 * cj + ld(kInvFact4.v[j + 3]);
    s = s * chj + f1;
  }
  const v4d em1h = ch * s;
  const v4d em1 = em1h * (splat(2.0) + em1h);
  const v4d eh = splat(1.0) + em1h, ef = splat(1.0) + em1;
  const v4d b1 = s1 - splat(3.0) * s2 + splat(4.0) * s3;
  const v4d b2 = splat(2.0) * s2 - splat(4.0) * s3;
  const v4d b4 = splat(4.0) * s3 - s2;
  st(b + sEh * P, blend(rest, splat(e0.eh), eh));
  st(b + sEf * P, blend(rest, splat(e0.ef), ef));
  st(b + sP1h * P, blend(rest, splat(e0.p1h), s));
  st(b + sB1 * P, blend(rest, splat(e0.b1), b1));
  st(b + sB2 * P, blend(rest, splat(e0.b2), b2));
  st(b + sB4 * P, blend(rest, splat(e0.b4), b4));
  return true;
}

// The exponential-RK4 coefficients of joint offset o of a group: the lanes' series, or
// etd() lane by lane when one of them needs expm1.
template <class Isa>
FJ_LANE_INLINE void lanes_etd(double* b, int P, v4d a0, double h) {
  st(b + sA0 * P, a0);
  if (lanes_etd_series<Isa>(b, P, a0, h)) return;
  for (int l = 0; l < W; ++l) {
    const Etd e = etd(a0[l], h);
    b[sEh * P + l] = e.eh;
    b[sEf * P + l] = e.ef;
    b[sP1h * P + l] = e.p1h;
    b[sB1 * P + l] = e.b1;
    b[sB2 * P + l] = e.b2;
    b[sB4 * P + l] = e.b4;
  }
}

// Plant::step_rk4 for every lane of a group.
template <class Isa>
FJ_LANE_INLINE void lanes_step_rk4_n(BatchLanes& L, int n, double h, bool exact, bool check) {
  double* x = L.x.data();
  for (int i = 0; i < n; ++i) {
    const int o = i * W;
    v4d a0 = splat(0.0);
    if (L.lugre[i]) {
      const v4d v = ld(x + (3 * n + i) * W);
      const v4d tau_s = ld(&L.K[o]) * (ld(x + (2 * n + i) * W) - ld(x + o)) +
                        ld(&L.D[o]) * (v - ld(x + (n + i) * W));
      a0 = lane_rate<Isa>(L, L.buf.data() + o, L.P, v, tau_s, exact);
    }
    lanes_etd<Isa>(L.buf.data() + o, L.P, a0, h);
  }
  double* k1 = L.k1.data();
  double* k2 = L.k2.data();
  double* k3 = L.k3.data();
  double* k4 = L.k4.data();
  double* xs = L.xs.data();
  const v4d hh = splat(0.5 * h), hv = splat(h), h6 = splat(h / 6.0), two = splat(2.0);
  const int z0 = 4 * n;
  lane_rhs<Isa>(L, n, x, k1, true, 0, exact);
  for (int i = 0; i < n; ++i) {
    for (int j = i; j < z0; j += n) st(xs + j * W, ld(x + j * W) + hh * ld(k1 + j * W));
    const int o = i * W, z = (z0 + i) * W;
    const v4d za = ld(&L.eh[o]) * ld(x + z) + hh * ld(&L.p1h[o]) * ld(k1 + z);
    st(&L.za[o], za);
    st(xs + z, za);
  }
  lane_rhs<Isa>(L, n, xs, k2, false, 1, exact);
  for (int i = 0; i < n; ++i) {
    for (int j = i; j < z0; j += n) st(xs + j * W, ld(x + j * W) + hh * ld(k2 + j * W));
    const int o = i * W, z = (z0 + i) * W;
    st(xs + z, ld(&L.eh[o]) * ld(x + z) + hh * ld(&L.p1h[o]) * ld(k2 + z));
  }
  lane_rhs<Isa>(L, n, xs, k3, false, 1, exact);
  for (int i = 0; i < n; ++i) {
    for (int j = i; j < z0; j += n) st(xs + j * W, ld(x + j * W) + hv * ld(k3 + j * W));
    const int o = i * W, z = (z0 + i) * W;
    st(xs + z, ld(&L.eh[o]) * ld(&L.za[o]) + hh * ld(&L.p1h[o]) * (two * ld(k3 + z) - ld(k1 + z)));
  }
  lane_rhs<Isa>(L, n, xs, k4, false, 2, exact);
  for (int i = 0; i < n; ++i) {
    for (int j = i; j < z0; j += n) {
      const int e = j * W;
      st(x + e, ld(x + e) + h6 * (ld(k1 + e) + two * ld(k2 + e) + two * ld(k3 + e) + ld(k4 + e)));
    }
    const int o = i * W, z = (z0 + i) * W;
    st(x + z, ld(&L.ef[o]) * ld(x + z) +
                  hv * (ld(&L.b1[o]) * ld(k1 + z) + ld(&L.b2[o]) * (ld(k2 + z) + ld(k3 + z)) +
                        ld(&L.b4[o]) * ld(k4 + z)));
  }
  if (!check) return;
  const v4d lim = ld(L.lim);
  v4l ok = (v4l)(vabs(ld(x)) <= lim);
  for (int j = 1; j < 5 * n; ++j) ok &= (v4l)(vabs(ld(x + j * W)) <= lim);
  L.bad = Isa::bits(~ok);
}

// Plant::step_rk4 for every lane of a group of one-joint runs (the 1-DOF testbeds): the
// expressions of lanes_step_rk4_n and lane_rhs with n = 1, in the same order, on local
// vectors instead of the state and stage arrays (so that the compiler keeps them in registers).
struct Rhs1 {
  v4d q, dq, th, v, z;
};

template <class Isa>
FJ_LANE_INLINE Rhs1 lane_rhs1(const BatchLanes& L, const double* b, const Rhs1& x, v4d a0,
                              bool lugre, bool first, v4d el, v4d em, bool exact) {
  const v4d tau_s = ld(b + sK * W) * (x.th - x.q) + ld(b + sD * W) * (x.v - x.dq);
  v4d tau_f, dz = splat(0.0);
  if (lugre) {
    const v4d a = first ? a0 : lane_rate<Isa>(L, b, W, x.v, tau_s, exact);
    const v4d zdot = x.v - a * x.z;
    tau_f = -(ld(b + sSigma0 * W) * x.z + ld(b + sSigma1 * W) * zdot + ld(b + sFv * W) * x.v);
    dz = x.v - (a - a0) * x.z;
  } else {
    for (int l = 0; l < W; ++l) tau_f[l] = static_friction(*L.fric[l], x.v[l], tau_s[l]);
  }
  const v4d tl = tau_s + el;
  Rhs1 d;
  d.th = x.v;
  d.v = (ld(b + sTauM * W) + tau_f - tau_s + em) * ld(b + sInvB * W);
  d.z = dz;
  d.q = x.dq;
  d.dq = tl * ld(b + sInvJ * W);
  return d;
}

// G lane groups at once (their stages interleaved, so that the groups' dependency chains
// overlap: the step is latency-bound); each group computes what it computes alone.
template <int G, class Isa>
FJ_LANE_INLINE void lanes_step_rk4_1g(BatchLanes* const* Ls, double h, bool exact, bool check) {
  Rhs1 x[G], k1[G], k2[G], k3[G], k4[G];
  v4d a0[G], eh[G], p1h[G], za[G];
  bool lugre[G];
  for (int g = 0; g < G; ++g) {
    BatchLanes& L = *Ls[g];
    const double* xp = L.x.data();
    const double* b = L.buf.data();
    x[g] = Rhs1{ld(xp), ld(xp + W), ld(xp + 2 * W), ld(xp + 3 * W), ld(xp + 4 * W)};
    lugre[g] = L.lugre[0];
    a0[g] = splat(0.0);
    if (lugre[g]) {
      const v4d tau_s = ld(b + sK * W) * (x[g].th - x[g].q) + ld(b + sD * W) * (x[g].v - x[g].dq);
      a0[g] = lane_rate<Isa>(L, b, W, x[g].v, tau_s, exact);
    }
  }
  for (int g = 0; g < G; ++g) {
    double* b = Ls[g]->buf.data();
    lanes_etd<Isa>(b, W, a0[g], h);
    eh[g] = ld(b + sEh * W);
    p1h[g] = ld(b + sP1h * W);
  }
  const v4d hh = splat(0.5 * h), hv = splat(h), h6 = splat(h / 6.0), two = splat(2.0);
  for (int g = 0; g < G; ++g) {
    const BatchLanes& L = *Ls[g];
    const double* b = L.buf.data();
    k1[g] =
        lane_rhs1<Isa>(L, b, x[g], a0[g], lugre[g], true, ld(b + sEl * W), ld(b + sEm * W), exact);
  }
  for (int g = 0; g < G; ++g) {
    const BatchLanes& L = *Ls[g];
    const double* b = L.buf.data();
    const Rhs1 &xg = x[g], &k = k1[g];
    za[g] = eh[g] * xg.z + hh * p1h[g] * k.z;
    const Rhs1 x2{xg.q + hh * k.q, xg.dq + hh * k.dq, xg.th + hh * k.th, xg.v + hh * k.v, za[g]};
    k2[g] = lane_rhs1<Isa>(L, b, x2, a0[g], lugre[g], false, ld(b + sElMid * W), ld(b + sEmMid * W),
                           exact);
  }
  for (int g = 0; g < G; ++g) {
    const BatchLanes& L = *Ls[g];
    const double* b = L.buf.data();
    const Rhs1 &xg = x[g], &k = k2[g];
    const Rhs1 x3{xg.q + hh * k.q, xg.dq + hh * k.dq, xg.th + hh * k.th, xg.v + hh * k.v,
                  eh[g] * xg.z + hh * p1h[g] * k.z};
    k3[g] = lane_rhs1<Isa>(L, b, x3, a0[g], lugre[g], false, ld(b + sElMid * W), ld(b + sEmMid * W),
                           exact);
  }
  for (int g = 0; g < G; ++g) {
    const BatchLanes& L = *Ls[g];
    const double* b = L.buf.data();
    const Rhs1 &xg = x[g], &k = k3[g];
    const Rhs1 x4{xg.q + hv * k.q, xg.dq + hv * k.dq, xg.th + hv * k.th, xg.v + hv * k.v,
                  eh[g] * za[g] + hh * p1h[g] * (two * k.z - k1[g].z)};
    k4[g] = lane_rhs1<Isa>(L, b, x4, a0[g], lugre[g], false, ld(b + sElEnd * W), ld(b + sEmEnd * W),
                           exact);
  }
  for (int g = 0; g < G; ++g) {
    BatchLanes& L = *Ls[g];
    double* xp = L.x.data();
    const double* b = L.buf.data();
    const Rhs1 &xg = x[g], &a = k1[g], &bb = k2[g], &c = k3[g], &d = k4[g];
    const v4d q = xg.q + h6 * (a.q + two * bb.q + two * c.q + d.q);
    const v4d dq = xg.dq + h6 * (a.dq + two * bb.dq + two * c.dq + d.dq);
    const v4d th = xg.th + h6 * (a.th + two * bb.th + two * c.th + d.th);
    const v4d v = xg.v + h6 * (a.v + two * bb.v + two * c.v + d.v);
    const v4d z =
        ld(b + sEf * W) * xg.z +
        hv * (ld(b + sB1 * W) * a.z + ld(b + sB2 * W) * (bb.z + c.z) + ld(b + sB4 * W) * d.z);
    st(xp, q);
    st(xp + W, dq);
    st(xp + 2 * W, th);
    st(xp + 3 * W, v);
    st(xp + 4 * W, z);
    // Simulator::state_ok's test of every lane (|x| <= lim, false for NaN)
    if (!check) continue;
    const v4d lim = ld(L.lim);
    const v4l ok = (v4l)(vabs(q) <= lim) & (v4l)(vabs(dq) <= lim) & (v4l)(vabs(th) <= lim) &
                   (v4l)(vabs(v) <= lim) & (v4l)(vabs(z) <= lim);
    L.bad = Isa::bits(~ok);
  }
}

// The entry points, one per lane code: the x86-64 baseline (the vector types on SSE2
// halves), AVX2 without FMA, and AVX2 + FMA (the lane code a CPU with both runs).  The
// lane code is chosen at run time from the CPU (BatchSimulator::lanes_); the shipped build
// never assumes more than x86-64.
#if FJ_HAVE_CLONES
#define FJ_AVX2_TARGET __attribute__((target("avx2")))
#else
#define FJ_AVX2_TARGET
#endif
enum LaneCode : int { kGeneric = 0, kAvx2 = 1, kAvx2Fma = 2 };
constexpr const char* kLaneCodeNames[3] = {"generic", "avx2", "avx2-fma"};

void lanes_n_generic(BatchLanes& L, int n, double h, bool exact, bool check) {
  lanes_step_rk4_n<IsaBase>(L, n, h, exact, check);
}
template <int G>
void lanes1_generic(BatchLanes* const* L, double h, bool exact, bool check) {
  lanes_step_rk4_1g<G, IsaBase>(L, h, exact, check);
}
#if FJ_HAVE_CLONES
FJ_AVX2_TARGET void lanes_n_avx2(BatchLanes& L, int n, double h, bool exact, bool check) {
  lanes_step_rk4_n<IsaBase>(L, n, h, exact, check);
}
template <int G>
FJ_AVX2_TARGET void lanes1_avx2(BatchLanes* const* L, double h, bool exact, bool check) {
  lanes_step_rk4_1g<G, IsaBase>(L, h, exact, check);
}
FJ_FMA_TARGET __attribute__((flatten)) void lanes_n_fma(BatchLanes& L, int n, double h, bool exact,
                                                        bool check) {
  lanes_step_rk4_n<IsaFma>(L, n, h, exact, check);
}
template <int G>
FJ_FMA_TARGET __attribute__((flatten)) void lanes1_fma(BatchLanes* const* L, double h, bool exact,
                                                       bool check) {
  lanes_step_rk4_1g<G, IsaFma>(L, h, exact, check);
}
#endif

// The best lane code of this CPU.
int cpu_lane_code() {
#if FJ_HAVE_CLONES
  static const int code = [] {
    __builtin_cpu_init();
    if (!__builtin_cpu_supports("avx2")) return int{kGeneric};
    return __builtin_cpu_supports("fma") ? int{kAvx2Fma} : int{kAvx2};
  }();
  return code;
#else
  return kGeneric;
#endif
}

// Lane groups stepped together (their RK4 stages interleaved): up to four with AVX2 + FMA
// (its exponential inline, no call that spills the registers), two otherwise.
constexpr int kGroupsTogether = 4;

// The lane code `code` for `count` (1 .. kGroupsTogether) groups of n joints from Ls[0];
// `check`: and each group's divergence test on the new state (BatchLanes::bad).
FJ_LANE_INLINE void lanes_step(int code, BatchLanes* const* Ls, int count, int n, double h,
                               bool exact, bool check) {
#if FJ_HAVE_CLONES
  if (code == kAvx2Fma) {
    if (n != 1) {
      for (int g = 0; g < count; ++g) lanes_n_fma(*Ls[g], n, h, exact, check);
      return;
    }
    switch (count) {
      case 4:
        lanes1_fma<4>(Ls, h, exact, check);
        return;
      case 3:
        lanes1_fma<3>(Ls, h, exact, check);
        return;
      case 2:
        lanes1_fma<2>(Ls, h, exact, check);
        return;
      default:
        lanes1_fma<1>(Ls, h, exact, check);
        return;
    }
  }
  if (code == kAvx2) {
    if (n != 1) {
      for (int g = 0; g < count; ++g) lanes_n_avx2(*Ls[g], n, h, exact, check);
      return;
    }
    for (int g = 0; g < count; g += 2) {
      if (g + 1 < count)
        lanes1_avx2<2>(Ls + g, h, exact, check);
      else
        lanes1_avx2<1>(Ls + g, h, exact, check);
    }
    return;
  }
#endif
  if (n != 1) {
    for (int g = 0; g < count; ++g) lanes_n_generic(*Ls[g], n, h, exact, check);
    return;
  }
  for (int g = 0; g < count; g += 2) {
    if (g + 1 < count)
      lanes1_generic<2>(Ls + g, h, exact, check);
    else
      lanes1_generic<1>(Ls + g, h, exact, check);
  }
}
}  // namespace

std::string BatchSimulator::simd_path() { return cpu_lane_code() >= kAvx2 ? "avx2" : "generic"; }

std::string BatchSimulator::lane_code() const { return kLaneCodeNames[lanes_code_]; }

std::string BatchSimulator::exp_path() { return exact_vector_exp() ? "vector" : "libm"; }

namespace {
// The lane code named `lanes` ("" for the best this CPU runs), or std::invalid_argument.
int lane_code_of(const std::string& lanes) {
  const int best = cpu_lane_code();
  if (lanes.empty()) return best;
  for (int c = 0; c <= best; ++c)
    if (lanes == kLaneCodeNames[c]) return c;
  std::string ok;
  for (int c = 0; c <= best; ++c) ok += std::string(c ? ", " : "") + kLaneCodeNames[c];
  throw std::invalid_argument("lanes: got '" + lanes + "', expected one this CPU runs (" + ok +
                              ")");
}

// The tree forward dynamics of lane code `code`.
void (*tree_fd_of(int code))(BatchTreeLanes&) {
#if FJ_HAVE_CLONES
  if (code == kAvx2Fma) return tree_fd_fma;
  if (code == kAvx2) return tree_fd_avx2;
#endif
  (void)code;
  return tree_fd_generic;
}

// Two trees of the same shape (the same parents): the lanes can hold them side by side.
bool same_shape(const RevoluteTree& a, const RevoluteTree& b) {
  if (a.nq() != b.nq()) return false;
  for (int i = 0; i < a.nq(); ++i)
    if (a.fixed()[i].parent != b.fixed()[i].parent) return false;
  return true;
}

// Lane l of T from `tree` (the fixed data and gravity of the run in that lane).
void load_tree_lane(BatchTreeLanes& T, int l, const RevoluteTree& tree) {
  const int n = tree.nq();
  T.body.resize(n);
  T.work.resize(n);
  for (int i = 0; i < n; ++i) {
    const RevoluteTree::Fixed& f = tree.fixed()[i];
    BatchTreeBody& b = T.body[i];
    b.parent = f.parent;
    for (int k = 0; k < 9; ++k) {
      b.R[k][l] = f.R.data()[k];
      b.inertia[k][l] = f.inertia.data()[k];
    }
    for (int k = 0; k < 3; ++k) {
      b.p[k][l] = f.p[k];
      b.com[k][l] = f.com[k];
    }
    b.mass[l] = f.mass;
  }
  for (int k = 0; k < 3; ++k) T.gravity[k][l] = tree.gravity_vector()[k];
}
}  // namespace

void batch_tree_forward_dynamics(const RevoluteTree* const trees[4], const double* q,
                                 const double* dq, const double* tau, double* ddq,
                                 const std::string& lanes) {
  const int code = lane_code_of(lanes);
  for (int l = 0; l < W; ++l)
    if (!trees[l] || !same_shape(*trees[l], *trees[0]))
      throw std::invalid_argument("trees[" + std::to_string(l) +
                                  "]: expected a tree of trees[0]'s shape");
  BatchTreeLanes T;
  for (int l = 0; l < W; ++l) load_tree_lane(T, l, *trees[l]);
  const int n = trees[0]->nq();
  for (int i = 0; i < n; ++i) {
    T.work[i].q = ld(q + i * W);
    T.work[i].dq = ld(dq + i * W);
    T.work[i].tau = ld(tau + i * W);
  }
  tree_fd_of(code)(T);
  for (int i = 0; i < n; ++i) st(ddq + i * W, T.work[i].ddq);
}

BatchSimulator::BatchSimulator(std::vector<Simulator*> runs, bool exact, const std::string& lanes)
    : runs_(std::move(runs)), exact_(exact) {
  lanes_code_ = lane_code_of(lanes);
  if (runs_.empty()) throw std::invalid_argument("runs: got an empty batch, expected >= 1 run");
  for (std::size_t r = 0; r < runs_.size(); ++r)
    if (!runs_[r]) throw std::invalid_argument("runs[" + std::to_string(r) + "]: null");
  const Simulator& s0 = *runs_[0];
  n_ = s0.n();
  h_ = s0.opt_.h;
  vectorised_ = s0.opt_.integrator == Integrator::RK4;
  // The lanes hold either independent inertias or RevoluteTrees of one shape (the links of
  // run 0 decide which; a run of the other kind, or of another shape, runs per run).
  const RevoluteTree* const tree0 =
      s0.plant_->link().decoupled_inverse_inertia() ? nullptr : s0.plant_->link().revolute_tree();
  tree_ = tree0 != nullptr;
  for (std::size_t r = 0; r < runs_.size(); ++r) {
    Simulator& s = *runs_[r];
    const std::string where = "runs[" + std::to_string(r) + "]";
    if (s.n() != n_)
      throw std::invalid_argument(where + ".n: got " + std::to_string(s.n()) +
                                  ", expected the batch's " + std::to_string(n_) + " joints");
    if (s.opt_.h != h_)
      throw std::invalid_argument(where + ".h: got " + fmt_number(s.opt_.h) +
                                  " s, expected the batch's h = " + fmt_number(h_) + " s");
    if (s.opt_.integrator != s0.opt_.integrator)
      throw std::invalid_argument(where + ".integrator: got " +
                                  std::to_string(static_cast<int>(s.opt_.integrator)) +
                                  ", expected the batch's integrator");
    if (s.opt_.log_every != s0.opt_.log_every)
      throw std::invalid_argument(where + ".log_every: got " + std::to_string(s.opt_.log_every) +
                                  ", expected the batch's " + std::to_string(s0.opt_.log_every));
    for (std::size_t q = 0; q < r; ++q)
      if (runs_[q] == runs_[r])
        throw std::invalid_argument(where + ": the same simulator as runs[" + std::to_string(q) +
                                    "], expected one simulator per run");
    const LinkModel& link = s.plant_->link();
    if (tree0) {
      const RevoluteTree* t = link.revolute_tree();
      if (link.decoupled_inverse_inertia() || !t || !same_shape(*t, *tree0)) vectorised_ = false;
    } else if (!link.decoupled_inverse_inertia()) {
      vectorised_ = false;
    }
    for (int i = 0; i < n_; ++i)
      if ((s.plant_->friction()[i].kind == FrictionKind::LuGre) !=
          (s0.plant_->friction()[i].kind == FrictionKind::LuGre))
        vectorised_ = false;
  }
  for (std::size_t r = 0; r < runs_.size(); ++r) all_.push_back(r);
  next_event_.assign(runs_.size(), 0);
}

BatchSimulator::~BatchSimulator() = default;

namespace {
bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }
bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * 8) == 0);
}
// The same terms, bit for bit: two Signals that evaluate to the same numbers at every time.
bool same_signal(const Signal& a, const Signal& b) {
  const auto &x = a.terms(), &y = b.terms();
  if (x.size() != y.size()) return false;
  for (std::size_t i = 0; i < x.size(); ++i) {
    const SignalTerm &p = x[i], &q = y[i];
    if (p.kind != q.kind || !same_bits(p.a, q.a) || !same_bits(p.b, q.b) ||
        !same_bits(p.t0, q.t0) || !same_bits(p.t1, q.t1) || !same_bits(p.f, q.f) ||
        !same_bits(p.phase, q.phase) || !same_bits(p.ramp, q.ramp) || !same_bits(p.ts, q.ts) ||
        !same_bits(p.ys, q.ys))
      return false;
  }
  return true;
}
}  // namespace

void BatchSimulator::build_lanes(const std::vector<std::size_t>& active) {
  lanes_.clear();
  if (!vectorised_) return;
  const int n = n_;
  for (std::size_t g = 0; g < active.size(); g += W) {
    BatchLanes L;
    L.used = static_cast<int>(std::min<std::size_t>(W, active.size() - g));
    for (int l = 0; l < W; ++l) L.run[l] = active[g + std::min(l, L.used - 1)];
    const std::size_t P = static_cast<std::size_t>(n) * W;
    L.P = static_cast<int>(P);
    L.buf.assign(kSlots * P, 0.0);
    double* const b = L.buf.data();
    double** const slots[kSlots] = {&L.K,   &L.D,      &L.inv_B, &L.inv_J,  &L.f_c,    &L.f_l,
                                    &L.dfs, &L.inv_vs, &L.r2m,   &L.sigma0, &L.sigma1, &L.f_v,
                                    &L.a0,  &L.eh,     &L.ef,    &L.p1h,    &L.b1,     &L.b2,
                                    &L.b4,  &L.za,     &L.tau_m, &L.el,     &L.el_mid, &L.el_end,
                                    &L.em,  &L.em_mid, &L.em_end};
    for (int k = 0; k < kSlots; ++k) *slots[k] = b + k * P;
    for (auto* v : {&L.x, &L.k1, &L.k2, &L.k3, &L.k4, &L.xs}) v->assign(5 * P, 0.0);
    L.fric.assign(P, nullptr);
    L.lugre.assign(n, 0);
    for (int i = 0; i < n; ++i) {
      L.lugre[i] = runs_[L.run[0]]->plant_->friction()[i].kind == FrictionKind::LuGre;
      for (int l = 0; l < W; ++l) {
        Plant& p = *runs_[L.run[l]]->plant_;
        const DriveParams& d = p.drives()[i];
        const FrictionParams& f = p.friction()[i];
        const FrictionLevelCache c = friction_level_cache(f);
        const int o = i * W + l;
        L.K[o] = d.K;
        L.D[o] = d.D;
        L.inv_B[o] = 1.0 / d.B;
        L.inv_J[o] = tree_ ? 0.0 : (*p.link().decoupled_inverse_inertia())[i];
        L.f_c[o] = f.f_c;
        L.f_l[o] = f.f_l;
        L.dfs[o] = f.f_s - f.f_c;
        L.inv_vs[o] = c.inv_vs;
        L.r2m[o] = f.f_s != f.f_c ? c.r2_max : -1.0;
        L.sigma0[o] = f.sigma0;
        L.sigma1[o] = f.sigma1;
        L.f_v[o] = f.f_v;
        L.fric[o] = &f;
      }
    }
    if (tree_) {
      L.tree = std::make_unique<BatchTreeLanes>();
      for (int l = 0; l < W; ++l)
        load_tree_lane(*L.tree, l, *runs_[L.run[l]]->plant_->link().revolute_tree());
      L.tree->fd = tree_fd_of(lanes_code_);
      L.tree->used = L.used;
    }
    L.vexp = exact_vector_exp();
    L.shared_ext = true;
    const Simulator& s0 = *runs_[L.run[0]];
    for (int l = 0; l < W; ++l) {
      const Simulator& s = *runs_[L.run[l]];
      L.lim[l] = std::min(s.opt_.state_bound, std::numeric_limits<double>::max());
      for (int i = 0; i < n; ++i)
        L.shared_ext = L.shared_ext && same_signal(s.ext_l_[i], s0.ext_l_[i]) &&
                       same_signal(s.ext_m_[i], s0.ext_m_[i]);
    }
    for (std::size_t q = 0; q < lanes_.size() && L.shared_ext && L.ext_src < 0; ++q) {
      if (!lanes_[q].shared_ext) continue;
      const Simulator& sq = *runs_[lanes_[q].run[0]];
      bool same = true;
      for (int i = 0; i < n; ++i)
        same = same && same_signal(sq.ext_l_[i], s0.ext_l_[i]) &&
               same_signal(sq.ext_m_[i], s0.ext_m_[i]);
      if (same) L.ext_src = static_cast<int>(q);
    }
    // The lanes keep the state from here on (only the plant changes it during a run); a
    // run gets it back when it samples its sensors, logs, diverges or ends (scatter).
    for (int l = 0; l < W; ++l) {
      const Vec& x = runs_[L.run[l]]->x_;
      for (int j = 0; j < 5 * n; ++j) L.x[j * W + l] = x[j];
    }
    lanes_.push_back(std::move(L));
  }
}

void BatchSimulator::run_controllers(std::size_t r) {
  // A run's sensors, signals and controller blocks for one step, through the engine's own
  // prepare_inputs: the same calls as the one-at-a-time engine.
  runs_[r]->prepare_inputs();
  next_event_[r] = next_event(r);
}

long BatchSimulator::next_event(std::size_t r) const {
  const Simulator& s = *runs_[r];
  if (s.blocks_.empty()) return s.k_ + 1;  // a feed-forward torque sampled every step
  long k = s.next_sample_;
  for (long t : s.next_tick_) k = t < k ? t : k;
  return k;
}

void BatchSimulator::scatter(const BatchLanes& L, int lane) {
  double* x = runs_[L.run[lane]]->x_.data();
  const double* lx = L.x.data() + lane;
  for (int j = 0, states = 5 * n_; j < states; ++j) x[j] = lx[j * W];
}

void BatchSimulator::full_inputs(BatchLanes& L, std::vector<SimLog>* logs,
                                 std::vector<std::int64_t>* rows) {
  const int n = n_;
  for (int l = 0; l < L.used; ++l) {
    const std::size_t r = L.run[l];
    clock(*runs_[r], k_);
    scatter(L, l);
    run_controllers(r);
    if (logs) runs_[r]->record((*logs)[r], (*rows)[r]++);
    L.next_event = l == 0 ? next_event_[r] : std::min(L.next_event, next_event_[r]);
  }
  // The runs' inputs into the lanes: raw pointers, one test of ext_varying a run (the
  // stage values of a held external torque are its start value).
  double *tm = L.tau_m, *el = L.el, *em = L.em;
  double *el_mid = L.el_mid, *el_end = L.el_end;
  double *em_mid = L.em_mid, *em_end = L.em_end;
  for (int l = 0; l < W; ++l) {
    const PlantInputs& in = runs_[L.run[l]]->in_;
    const double *u = in.tau_m.data(), *l0 = in.tau_ext_l.data(), *m0 = in.tau_ext_m.data();
    const bool vary = in.ext_varying;
    const double* l1 = vary ? in.tau_ext_l_mid.data() : l0;
    const double* l2 = vary ? in.tau_ext_l_end.data() : l0;
    const double* m1 = vary ? in.tau_ext_m_mid.data() : m0;
    const double* m2 = vary ? in.tau_ext_m_end.data() : m0;
    for (int i = 0, o = l; i < n; ++i, o += W) {
      tm[o] = u[i];
      el[o] = l0[i];
      em[o] = m0[i];
      el_mid[o] = l1[i];
      el_end[o] = l2[i];
      em_mid[o] = m1[i];
      em_end[o] = m2[i];
    }
  }
  L.fresh = false;
}

// What prepare_inputs would change in the lanes, and nothing else: a run's controllers only
// on its ticks (after its sensors got the state, when they sample), the saturated ZOH torque
// into the lanes then; the external torques at the step's three stage times, once for the
// group when its runs share the signals.  The lanes of the joints without a signal keep the
// values the full path gathered (prepare_inputs does not write them either).  The runs'
// PlantInputs go stale until the next full step, which is the only one that logs them.
void BatchSimulator::fast_inputs(BatchLanes& L) {
  const int n = n_;
  double* tm = L.tau_m;
  const Simulator& s0 = *runs_[L.run[0]];
  const long k = k_;        // (the batch's clock: the runs' own are set when they run)
  if (k >= L.next_event) {  // some run of the group ticks at this step
    long next = std::numeric_limits<long>::max();
    for (int l = 0; l < L.used; ++l) {
      const std::size_t r = L.run[l];
      Simulator& s = *runs_[r];
      if (k == next_event_[r]) {
        clock(s, k);
        if (!s.blocks_.empty() && k == s.next_sample_) scatter(L, l);
        s.tick_controllers();
        s.plant_->saturate(s.u_held_, s.in_.tau_m);
        next_event_[r] = next_event(r);
        const double* u = s.in_.tau_m.data();
        const int last = l + 1 == L.used ? W : l + 1;  // the padding lanes repeat the last run
        for (int i = 0; i < n; ++i)
          for (int d = l; d < last; ++d) tm[i * W + d] = u[i];
      }
      next = std::min(next, next_event_[r]);
    }
    L.next_event = next;
  }
  const double h = h_, t = static_cast<double>(k) * h;          // (Simulator's t_ of step k)
  const double ts[3] = {t, t + 0.5 * h, t + h * (1.0 - 1e-9)};  // prepare_inputs' times
  double y[3];
  double *el = L.el, *el_mid = L.el_mid, *el_end = L.el_end;
  double *em = L.em, *em_mid = L.em_mid, *em_end = L.em_end;
  auto put = [](double* a, double* b, double* c, int o, const double* v) {
    a[o] = v[0];
    b[o] = v[1];
    c[o] = v[2];
  };
  // the three stage values of a joint into all four lanes, or copied from another group's
  auto put4 = [](double* a, double* b, double* c, int o, const double* v) {
    st(a + o, splat(v[0]));
    st(b + o, splat(v[1]));
    st(c + o, splat(v[2]));
  };
  auto copy4 = [](double* a, double* b, double* c, const double* sa, const double* sb,
                  const double* sc, int o) {
    st(a + o, ld(sa + o));
    st(b + o, ld(sb + o));
    st(c + o, ld(sc + o));
  };
  if (L.shared_ext) {
    if (L.ext_src >= 0 && lanes_[L.ext_src].ext_k == k) {
      // the same signals, evaluated by an earlier group at the same times: their values
      const BatchLanes& S = lanes_[L.ext_src];
      for (int i = 0; i < n; ++i) {
        const int o = i * W;
        if (!s0.ext_l_[i].empty()) copy4(el, el_mid, el_end, S.el, S.el_mid, S.el_end, o);
        if (!s0.ext_m_[i].empty()) copy4(em, em_mid, em_end, S.em, S.em_mid, S.em_end, o);
      }
      L.ext_k = k;
      return;
    }
    L.ext_k = k;
    for (int i = 0; i < n; ++i) {
      if (!s0.ext_l_[i].empty()) {
        s0.ext_l_[i].values3(ts, y);
        put4(el, el_mid, el_end, i * W, y);
      }
      if (!s0.ext_m_[i].empty()) {
        s0.ext_m_[i].values3(ts, y);
        put4(em, em_mid, em_end, i * W, y);
      }
    }
    return;
  }
  for (int l = 0; l < W; ++l) {
    const Simulator& s = *runs_[L.run[l]];
    for (int i = 0; i < n; ++i) {
      if (!s.ext_l_[i].empty()) {
        s.ext_l_[i].values3(ts, y);
        put(el, el_mid, el_end, i * W + l, y);
      }
      if (!s.ext_m_[i].empty()) {
        s.ext_m_[i].values3(ts, y);
        put(em, em_mid, em_end, i * W + l, y);
      }
    }
  }
}

// A row of each run's log at a step that fast_inputs prepared: the state and the external
// torques the lanes hold go back to the run (its motor torque is current: fast_inputs
// saturates it at each tick), then the run logs them as Simulator::record does.  The same
// numbers as full_inputs' row, without the full path's second evaluation of the signals.
void BatchSimulator::log_lanes(const BatchLanes& L, std::vector<SimLog>& logs,
                               std::vector<std::int64_t>& rows) {
  const int n = n_;
  for (int l = 0; l < L.used; ++l) {
    const std::size_t r = L.run[l];
    Simulator& s = *runs_[r];
    clock(s, k_);
    scatter(L, l);
    PlantInputs& in = s.in_;
    for (int i = 0, o = l; i < n; ++i, o += W) {
      in.tau_ext_l[i] = L.el[o];
      in.tau_ext_m[i] = L.em[o];
    }
    s.record(logs[r], rows[r]++);
  }
}

void BatchSimulator::step_plants(const std::vector<std::size_t>& active) {
  // (the plants outside the lanes: one run at a time)
  for (std::size_t r : active) {
    Simulator& s = *runs_[r];
    s.plant_->step(s.opt_.integrator, s.opt_.h, s.in_, s.x_);
  }
}

inline void BatchSimulator::advance(std::size_t r) {
  Simulator& s = *runs_[r];
  ++s.k_;
  s.t_ = static_cast<double>(s.k_) * s.opt_.h;
}

inline void BatchSimulator::clock(Simulator& s, long k) {
  s.k_ = k;
  s.t_ = static_cast<double>(k) * s.opt_.h;  // (advance()'s time of step k)
}

int BatchSimulator::together(std::size_t g, BatchLanes** Ls) {
  const int count = static_cast<int>(std::min<std::size_t>(kGroupsTogether, lanes_.size() - g));
  for (int c = 0; c < count; ++c) Ls[c] = &lanes_[g + c];
  return count;
}

void BatchSimulator::reset() {
  for (Simulator* s : runs_) s->reset();
  k_ = 0;
  build_lanes(all_);
}

void BatchSimulator::sync() {
  for (const BatchLanes& L : lanes_)
    for (int l = 0; l < L.used; ++l) {
      scatter(L, l);
      clock(*runs_[L.run[l]], k_);
    }
}

void BatchSimulator::step() {
  if (!vectorised_) {
    for (std::size_t r : all_) run_controllers(r);
    step_plants(all_);
    for (std::size_t r : all_) advance(r);
    return;
  }
  if (lanes_.empty()) build_lanes(all_);
  for (std::size_t g = 0; g < lanes_.size(); g += kGroupsTogether) {
    BatchLanes* Ls[kGroupsTogether];
    const int count = together(g, Ls);
    for (int c = 0; c < count; ++c) {
      BatchLanes& L = *Ls[c];
      if (L.fresh)
        full_inputs(L, nullptr, nullptr);
      else
        fast_inputs(L);
    }
    lanes_step(lanes_code_, Ls, count, n_, h_, exact_, false);
  }
  ++k_;  // (the runs in the lanes: their clocks are set when they run, and by sync())
}

std::vector<SimLog> BatchSimulator::run(double duration) {
  const std::size_t N = runs_.size();
  const std::int64_t steps = runs_[0]->run_steps(duration);
  const std::int64_t log_every = runs_[0]->opt_.log_every;
  // Every run's log budget is checked before any log is allocated (Simulator::run's rule).
  for (std::size_t r = 0; r < N; ++r) {
    const double bytes = runs_[r]->log_bytes(duration);
    if (bytes > static_cast<double>(runs_[r]->opt_.max_log_bytes))
      throw LogBudgetError("runs[" + std::to_string(r) + "]: duration: got " +
                               fmt_number(duration) + " s, a log of " + fmt_number(bytes) +
                               " bytes, expected a log within the memory budget of " +
                               std::to_string(runs_[r]->opt_.max_log_bytes) +
                               " bytes (shorten the run or raise log_every)",
                           bytes);
  }
  const std::int64_t samples = steps / log_every + 1;
  std::vector<SimLog> logs(N);
  for (std::size_t r = 0; r < N; ++r) {
    Simulator& s = *runs_[r];
    s.reset();
    s.open_log(logs[r], steps);
  }
  std::vector<std::size_t> active = all_;
  k_ = 0;
  build_lanes(active);
  std::vector<std::int64_t> rows(N, 0);
  std::int64_t next_log = 0;
  for (std::int64_t k = 0; k < steps && !active.empty(); ++k) {
    const bool log_now = k == next_log;
    if (log_now) next_log += log_every;
    bool stopped = false;
    if (!vectorised_) {
      for (std::size_t r : active) run_controllers(r);
      if (log_now)
        for (std::size_t r : active) runs_[r]->record(logs[r], rows[r]++);
      step_plants(active);
      for (std::size_t r : active) {
        advance(r);
        if (!runs_[r]->state_ok()) {
          runs_[r]->report_divergence(logs[r]);
          stopped = true;
        }
      }
    } else {
      for (std::size_t g = 0; g < lanes_.size(); g += kGroupsTogether) {
        BatchLanes* Ls[kGroupsTogether];
        const int count = together(g, Ls);
        for (int c = 0; c < count; ++c) {
          BatchLanes& L = *Ls[c];
          if (L.fresh) {
            full_inputs(L, log_now ? &logs : nullptr, &rows);
          } else {
            fast_inputs(L);
            if (log_now) log_lanes(L, logs, rows);
          }
        }
        lanes_step(lanes_code_, Ls, count, n_, h_, exact_, true);
        for (int c = 0; c < count; ++c) {
          BatchLanes& L = *Ls[c];
          // Simulator::state_ok of each run: the lane code's test on the new state
          if (!(L.bad & ((1 << L.used) - 1))) continue;
          for (int l = 0; l < L.used; ++l) {
            if (L.bad >> l & 1) {
              clock(*runs_[L.run[l]], k_ + 1);  // (after this step)
              scatter(L, l);
              runs_[L.run[l]]->report_divergence(logs[L.run[l]]);
              stopped = true;
            }
          }
        }
      }
      ++k_;
    }
    if (stopped) {  // a diverged run stops alone; the others go on in new lane groups
      sync();
      std::vector<std::size_t> still;
      for (std::size_t r : active)
        if (!logs[r].diverged) still.push_back(r);
      active.swap(still);
      build_lanes(active);
    }
  }
  sync();
  for (std::size_t r = 0; r < N; ++r) {
    if (!logs[r].diverged && rows[r] < samples) {
      run_controllers(r);
      runs_[r]->record(logs[r], rows[r]++);
    }
    logs[r].samples = rows[r];
    logs[r].steps_done = runs_[r]->k_;
    runs_[r]->close_log(logs[r]);
  }
  return logs;
}

}  // namespace flexjoint
