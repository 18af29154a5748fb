#pragma once
/// \file heap.hpp
/// A Monte Carlo worker's heap, resident before its first run.
///
/// A worker's workspace (for the baseline about 10 MB: two runs' trajectories and filter
/// histories side by side, a block's statistics) is first touched in the worker's first
/// runs. Touched page by page, each 4 KiB page costs a fault; on the 2-core virtual
/// machines this project is measured on, one fault costs about 8 us, so a fresh process
/// spent about 16 ms a thread faulting its workspace in (2000 faults), and more when two
/// threads fault at once. The same memory populated in one call costs about 1 us a 4 KiB
/// page, or a fraction of a millisecond a 2 MiB huge page (README, "Performance"). So
/// each worker populates its malloc arena once, and malloc is told to
/// keep freed memory, so that those pages stay the arena's between runs.
///
/// Nothing here changes a number: only where and when the pages are faulted in.
#include <cstddef>

namespace platalign::heap {

/// Keep freed memory in the process: malloc's trim threshold raised (freed memory at the
/// top of an arena is not returned to the kernel) and its mmap threshold fixed at 32 MiB
/// (blocks below it come from the arenas, not from mappings of their own that a free
/// unmaps). Process-wide (it applies to the whole program, not only to the Monte Carlo),
/// idempotent, thread-safe. Returns whether malloc took both settings (false with another
/// allocator, e.g. under AddressSanitizer: then nothing is changed). Peak RSS grows by at
/// most what is kept: measured, a 1000-run baseline process at 2 threads 42 -> 43 MB, and
/// `bench`'s in-process peak 44 -> 53 MB.
bool keep_freed_memory();

/// The most populate_arena() populates: below the mmap threshold, with room for malloc's
/// own header.
inline constexpr std::size_t kMaxPopulatedBytes = std::size_t{30} << 20;

/// Populate min(`bytes`, kMaxPopulatedBytes) of the calling thread's malloc arena: one
/// block allocated, advised as transparent huge pages where the kernel offers them,
/// populated for writing (MADV_POPULATE_WRITE) and freed again, so that the thread's next
/// allocations reuse resident pages. Calls keep_freed_memory() first, and does nothing when
/// it did not take. Returns whether the kernel populated the block (false on a kernel
/// without MADV_POPULATE_WRITE, when the allocation failed or malloc keeps nothing: nothing
/// else differs then, the pages are faulted in on first touch as before).
bool populate_arena(std::size_t bytes);

}  // namespace platalign::heap
