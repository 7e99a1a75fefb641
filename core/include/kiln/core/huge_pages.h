// SPDX-License-Identifier: Apache-2.0
// Large pixel buffers (16 full-frame shell layers are 134 MB at 1024x512)
// spend a visible share of a render in page faults, one per 4 KiB touched,
// and in TLB misses when many are written side by side. Where Linux's
// transparent huge pages are on ("always" or "madvise"), asking for them
// gives 2 MiB pages instead. A hint, never a requirement: elsewhere nothing.
#pragma once

#include <cstddef>
#include <vector>

namespace kiln {

// Asks for huge pages on the whole 4 KiB pages inside [data, data + bytes)
// (memory the caller owns); ignored for buffers under 2 MiB.
void adviseHugePages(void* data, std::size_t bytes);

// Reserves room for n values and advises it, before anything touches it.
template <class T>
void reserveOnHugePages(std::vector<T>& v, std::size_t n) {
  v.reserve(n);
  adviseHugePages(v.data(), v.capacity() * sizeof(T));
}

}  // namespace kiln
