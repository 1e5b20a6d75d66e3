// Counts the process's heap allocations (operator new is replaced in alloc_counter.cpp),
// to prove that the per-frame path allocates nothing.
#pragma once

namespace m4face::deform::test {
long allocation_count();
}
