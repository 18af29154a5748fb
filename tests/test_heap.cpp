// Unit tests of src/heap.hpp: a populated arena serves later allocations without faults.
#define BOOST_TEST_MODULE heap
#include <sys/resource.h>

#include <boost/test/unit_test.hpp>
#include <cstring>
#include <thread>
#include <vector>

#include "heap.hpp"

using namespace platalign;

// Under AddressSanitizer malloc is the sanitizer's, not glibc's: mallopt() and the arenas
// these tests observe do not exist there, so they only check that nothing breaks.
#if defined(__SANITIZE_ADDRESS__)
constexpr bool kGlibcMalloc = false;
#else
constexpr bool kGlibcMalloc = true;
#endif

namespace {

long thread_minor_faults() {
  rusage u{};
  getrusage(RUSAGE_THREAD, &u);
  return u.ru_minflt;
}

/// Minor faults of a fresh thread that first populates `populate` bytes of its arena (none
/// for 0), then allocates `touch` bytes and writes every page.
long faults_of_fresh_thread(std::size_t populate, std::size_t touch, bool& populated) {
  long faults = -1;
  std::thread t([&] {
    populated = populate > 0 && heap::populate_arena(populate);
    const long before = thread_minor_faults();
    std::vector<char> v(touch);  // value-initialised: every page written
    faults = thread_minor_faults() - before;
    BOOST_TEST(v[touch / 2] == 0);
  });
  t.join();
  return faults;
}

}  // namespace

// 8 MiB touched in a thread that populated 16 MiB first: at most a handful of faults,
// where 8 MiB of fresh 4 KiB pages are 2048 (the test's thread is the process's first
// besides the main one, so its arena is new). Fails when the block is not populated, or
// when its free returns it to the kernel (keep_freed_memory() not in effect).
BOOST_AUTO_TEST_CASE(a_populated_arena_serves_allocations_without_faults) {
  constexpr std::size_t MiB = std::size_t{1} << 20;
  bool populated = false;
  const long warm = faults_of_fresh_thread(16 * MiB, 8 * MiB, populated);
  BOOST_TEST_MESSAGE("faults after populating: " << warm << " (populated " << populated << ")");
  if (!kGlibcMalloc) return;
  if (!populated) {
    // A kernel before Linux 5.14 has no MADV_POPULATE_WRITE: nothing to measure then.
    BOOST_TEST_MESSAGE("MADV_POPULATE_WRITE unavailable: populate_arena returned false");
    return;
  }
  BOOST_TEST(warm <= 16);
}

// Memory freed is kept: a block freed and allocated again in the same thread is served
// from resident pages (malloc's trim and mmap thresholds, keep_freed_memory()).
BOOST_AUTO_TEST_CASE(freed_memory_stays_resident) {
  const bool kept = heap::keep_freed_memory();
  if (kGlibcMalloc) BOOST_TEST(kept);
  long faults = -1;
  std::thread t([&] {
    // Larger than anything the arena held before (so first touched here), and far above
    // glibc's default mmap and trim thresholds (128 KiB), which would unmap or trim it.
    constexpr std::size_t n = std::size_t{24} << 20;
    { std::vector<char> first(n, 1); }
    const long before = thread_minor_faults();
    std::vector<char> again(n, 2);
    faults = thread_minor_faults() - before;
  });
  t.join();
  BOOST_TEST_MESSAGE("faults on allocating again: " << faults);
  if (kGlibcMalloc) BOOST_TEST(faults <= 16);
}

// A request beyond the mmap threshold is populated up to kMaxPopulatedBytes, not served by
// a mapping of its own that its free would unmap (which would leave the arena with
// nothing): 28 MiB touched after asking for 1 GiB, more than any earlier test's thread
// held, fault nothing.
BOOST_AUTO_TEST_CASE(a_request_beyond_the_cap_populates_the_cap) {
  constexpr std::size_t MiB = std::size_t{1} << 20;
  static_assert(heap::kMaxPopulatedBytes >= 28 * MiB);
  bool populated = false;
  const long faults = faults_of_fresh_thread(1024 * MiB, 28 * MiB, populated);
  BOOST_TEST_MESSAGE("faults after asking for 1 GiB: " << faults << " (populated " << populated
                                                       << ")");
  if (!kGlibcMalloc || !populated) return;
  BOOST_TEST(faults <= 16);
}

// Degenerate sizes do nothing and say so.
BOOST_AUTO_TEST_CASE(tiny_sizes_populate_nothing) {
  BOOST_TEST(!heap::populate_arena(0));
  BOOST_TEST(!heap::populate_arena(4096));
}
