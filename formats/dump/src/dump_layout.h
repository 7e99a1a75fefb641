// SPDX-License-Identifier: Apache-2.0
// Fixed sizes and magics of the file around the records (DUMP_FORMAT.md). Private to kiln_dump.
#pragma once

#include <cstddef>

namespace kiln::formats::detail {

inline constexpr char kMagic[8] = {'K', 'I', 'L', 'N', 'D', 'U', 'M', 'P'};
inline constexpr char kTrailerMagic[8] = {'K', 'I', 'L', 'N', 'E', 'N', 'D', '1'};
inline constexpr std::size_t kFileHeaderBytes = 48;
inline constexpr std::size_t kTrailerBytes = 40;
inline constexpr std::size_t kIndexEntryBytes = 32;

}  // namespace kiln::formats::detail
