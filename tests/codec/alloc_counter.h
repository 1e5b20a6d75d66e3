// Counts calls of the global operator new (alloc_counter.cpp replaces it; a separate
// translation unit so that the compiler does not see the replacement inlined).
#pragma once

namespace m4face::codec::test {
void start_counting_allocations();
long stop_counting_allocations();  // allocations since start_counting_allocations()
}  // namespace m4face::codec::test
