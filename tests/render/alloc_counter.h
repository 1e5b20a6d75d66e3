// Counts C++ heap allocations (global operator new) between start and stop, to check that
// a frame loop allocates nothing. Mesa allocates with malloc, which this does not see: the
// check is about the project's own code. Linking alloc_counter.cpp replaces operator new.
#pragma once

namespace m4face::render::testing {

void start_counting_allocations();
int stop_counting_allocations();  // the number of operator new calls since start

}  // namespace m4face::render::testing
