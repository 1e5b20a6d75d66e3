// Counts the process's C++ heap allocations, to prove that a frame loop allocates nothing:
//   const long before = alloc_counter::allocations();  ...  EXPECT_EQ(alloc_counter::allocations(),
//   before);
// Linking the m4face_alloc_counter object library (tests/CMakeLists.txt) replaces every
// form of the global operator new and delete (plain, array, nothrow, aligned, sized), so
// that each new is paired with this library's delete: AddressSanitizer checks the pairing,
// and a form left to the sanitizer runtime (std::stable_sort's temporary buffer takes the
// nothrow new) came back through our free() as an alloc-dealloc mismatch. C code's malloc
// (Mesa's) is not seen: the check is about the project's own code.
#pragma once

namespace m4face::alloc_counter {

long allocations();  // operator new calls of any form, in any thread, since the start

}  // namespace m4face::alloc_counter
