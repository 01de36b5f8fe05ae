// Counts heap allocations: the C allocation functions (which Eigen's dynamic matrices
// use) are interposed in this test executable and forwarded to glibc's implementation,
// and the global operator new is replaced on top.  After warm-up, stepping the plant
// with its controllers must not allocate.
#include <doctest/doctest.h>

#include <atomic>
#include <cstddef>
#include <cstdlib>
#include <new>

#include "flexjoint/motor_controllers.hpp"
#include "flexjoint/simulator.hpp"

static std::atomic<long> g_allocs{0};

#if defined(__SANITIZE_ADDRESS__)
// Under AddressSanitizer (scripts/test-sanitizers.sh) the sanitizer owns malloc and
// operator new: its allocator hooks count instead (every malloc, new and realloc).
// (declared here: GCC ships no sanitizer/allocator_interface.h)
extern "C" int __sanitizer_install_malloc_and_free_hooks(void (*malloc_hook)(const volatile void*,
                                                                             std::size_t),
                                                         void (*free_hook)(const volatile void*));

namespace {
void count_malloc(const volatile void*, std::size_t) {
  g_allocs.fetch_add(1, std::memory_order_relaxed);
}
void count_free(const volatile void*) {}
const int g_hooks_installed = __sanitizer_install_malloc_and_free_hooks(count_malloc, count_free);
}  // namespace
#else
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);
void __libc_free(void*);

void* malloc(std::size_t n) {
  g_allocs.fetch_add(1, std::memory_order_relaxed);
  return __libc_malloc(n);
}
void* calloc(std::size_t n, std::size_t m) {
  g_allocs.fetch_add(1, std::memory_order_relaxed);
  return __libc_calloc(n, m);
}
void* realloc(void* p, std::size_t n) {
  g_allocs.fetch_add(1, std::memory_order_relaxed);
  return __libc_realloc(p, n);
}
void* aligned_alloc(std::size_t a, std::size_t n) {
  g_allocs.fetch_add(1, std::memory_order_relaxed);
  return __libc_memalign(a, n);
}
int posix_memalign(void** out, std::size_t a, std::size_t n) {
  g_allocs.fetch_add(1, std::memory_order_relaxed);
  *out = __libc_memalign(a, n);
  return *out ? 0 : 12;  // ENOMEM
}
void free(void* p) { __libc_free(p); }
}

void* operator new(std::size_t size) {
  if (void* p = std::malloc(size ? size : 1)) return p;  // counted by malloc
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
#endif

long flexjoint_test_alloc_count() { return g_allocs.load(); }

TEST_CASE("the allocation counter sees Eigen's heap allocations") {
  const long before = flexjoint_test_alloc_count();
  Eigen::VectorXd v(1000);  // a dynamic Eigen vector allocates with malloc
  v.setZero();
  const long after = flexjoint_test_alloc_count();
  CHECK(after - before >= 1);
  CHECK(v.sum() == 0.0);
}

using namespace flexjoint;

TEST_CASE("no heap allocation per physics step (RK4 and semi-implicit, LuGre, PD)") {
  for (auto method : {Integrator::RK4, Integrator::SemiImplicit}) {
    FrictionParams f;
    f.kind = FrictionKind::LuGre;
    f.f_c = 2.0;
    f.f_s = 3.0;
    f.sigma0 = 1000.0;
    f.sigma1 = 10.0;
    std::vector<DriveParams> d(2);
    std::vector<SensorParams> sp(2);
    sp[0].tau_noise = 0.1;
    sp[1].exact_velocity = false;
    auto plant = std::make_unique<Plant>(make_planar2(1, 1, 0.5, 0.5, 0.25, 0.25, 0.02, 0.02, 9.81),
                                         d, std::vector<FrictionParams>{f, f});
    SimOptions o;
    o.integrator = method;
    o.sensor_delay = 2;
    Simulator sim(std::move(plant), sp, o);
    Vec Kc = Vec::Constant(2, 50.0), Kd = Vec::Constant(2, 5.0);
    sim.add_block(std::make_shared<MotorPD>(Kc, Kd), 10);
    SignalTerm s;
    s.kind = TermKind::Sine;
    s.a = 0.1;
    s.f = 0.5;
    sim.set_reference(0, Signal({s}));
    sim.reset();
    for (int k = 0; k < 100; ++k) sim.step();  // warm-up
    const long before = flexjoint_test_alloc_count();
    for (int k = 0; k < 10000; ++k) sim.step();
    CHECK(flexjoint_test_alloc_count() - before == 0);
  }
}
