#include "heap.hpp"

#include <malloc.h>
#include <sys/mman.h>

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
constexpr int kMmapThreshold = 64 << 20;  // glibc's largest (HEAP_MAX_SIZE / 2 on 64-bit)
constexpr int kTrimThreshold = 1 << 30;
}  // namespace

void keep_freed_memory() {
  static std::once_flag once;
  std::call_once(once, [] {
    ::mallopt(M_MMAP_THRESHOLD, kMmapThreshold);
    ::mallopt(M_TRIM_THRESHOLD, kTrimThreshold);
  });
}

bool populate_arena(std::size_t bytes) {
  keep_freed_memory();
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
