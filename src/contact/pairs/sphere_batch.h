// The sphere-sphere batch kernel's two forms: one pair at a time, and 8 at once where the CPU has
// AVX-512 (core/lanes.h), with the same bits. The pair table takes the second where it can; both
// are here for the test that compares them.
#pragma once

#include "contact/pair_table.h"
#include "core/lanes.h"

namespace ss::pairs {

void batch_sphere_sphere_one(const NarrowInput& in, ContactSet& s, std::size_t begin, std::size_t end);
#if SS_LANES
void batch_sphere_sphere_lanes(const NarrowInput& in, ContactSet& s, std::size_t begin, std::size_t end);
#endif

}  // namespace ss::pairs
