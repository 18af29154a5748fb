#include "heap.hpp"

#include <malloc.h>
#include <sys/mman.h>

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <mutex>

namespace platalign::heap {

namespace {
// Linux 5.14's advice; older C headers may not name it.
#ifdef MADV_POPULATE_WRITE
constexpr int kPopulateWrite = MADV_POPULATE_WRITE;
#else
constexpr int kPopulateWrite = 23;
#endif
constexpr std::size_t kPage = 4096;
// HEAP_MAX_SIZE / 2 on 64-bit: the largest mmap threshold every glibc accepts (2.31-2.34
// refuse more), and a block below it fits a thread's 64 MiB heap.
constexpr int kMmapThreshold = 32 << 20;
constexpr int kTrimThreshold = 1 << 30;
bool keeping = false;  // both settings took (set once, under the call_once)
}  // namespace

bool keep_freed_memory() {
  static std::once_flag once;
  std::call_once(once, [] {
    // The trim threshold only after the mmap threshold took: setting it alone fixes the
    // mmap threshold at its 128 KiB default, and every larger block would be unmapped on
    // its free, worse than glibc's dynamic threshold.
    keeping = ::mallopt(M_MMAP_THRESHOLD, kMmapThreshold) == 1 &&
              ::mallopt(M_TRIM_THRESHOLD, kTrimThreshold) == 1;
  });
  return keeping;
}

bool populate_arena(std::size_t bytes) {
  if (!keep_freed_memory()) return false;
  // A block at or above the mmap threshold would be a mapping of its own, unmapped by its
  // free: the arena would keep nothing. Larger workspaces are populated this far.
  bytes = std::min<std::size_t>(bytes, kMaxPopulatedBytes);
  if (bytes < 2 * kPage) return false;
  void* block = std::malloc(bytes);
  if (!block) return false;
  // The whole pages inside the block: advice applies to pages.
  const auto at = reinterpret_cast<std::uintptr_t>(block);
  const std::uintptr_t first = (at + kPage - 1) & ~(kPage - 1);
  const std::uintptr_t last = (at + bytes) & ~(kPage - 1);
  bool populated = false;
  if (last > first) {
    void* pages = reinterpret_cast<void*>(first);
    const std::size_t length = last - first;
    (void)::madvise(pages, length, MADV_HUGEPAGE);  // advice only: 4 KiB pages without THP
    populated = ::madvise(pages, length, kPopulateWrite) == 0;
  }
  std::free(block);
  return populated;
}

}  // namespace platalign::heap
