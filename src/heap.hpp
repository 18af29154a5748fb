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
/// top of an arena is not returned to the kernel) and its mmap threshold fixed high
/// (blocks up to 64 MiB come from the arenas, not from mappings of their own that a free
/// unmaps). Process-wide, idempotent, thread-safe. Peak RSS is unchanged by it: memory is
/// kept, not added (`bench --scaling` measures it).
void keep_freed_memory();

/// Populate `bytes` of the calling thread's malloc arena: one block allocated, advised as
/// transparent huge pages where the kernel offers them, populated for writing
/// (MADV_POPULATE_WRITE) and freed again, so that the thread's next allocations reuse
/// resident pages. Calls keep_freed_memory() first. Returns whether the kernel populated
/// the block (false on a kernel without MADV_POPULATE_WRITE, or when the allocation
/// failed: nothing else differs then, the pages are faulted in on first touch as before).
bool populate_arena(std::size_t bytes);

}  // namespace platalign::heap
