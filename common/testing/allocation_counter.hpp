#pragma once
// Counts the heap allocations of a test or benchmark program (issue 13: no allocation in the
// recovery period). Linking the target dtmr::allocation_counter replaces the global operator new
// and delete of the whole program with counting ones over malloc/free, so link it only into
// programs that check allocations, never into a library.

namespace dtmr::test_support {

// Allocations through the global operator new since the program started (every thread).
long HeapAllocations();

}  // namespace dtmr::test_support
