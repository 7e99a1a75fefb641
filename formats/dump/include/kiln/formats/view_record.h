// SPDX-License-Identifier: Apache-2.0
// The view record: every parameter of a View, as dumps (and exploration
// files) store it. Tail-extensible: each minor format version appends
// fields, and a reader keeps the defaults for fields an older record lacks.
#pragma once

#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include "kiln/core/view.h"

namespace kiln::formats {

// A whole record (header, payload, checksum). Validates the view first.
std::vector<std::byte> encodeViewRecord(const View& view);

// Decodes a whole record: framing, checksum, fields, then validate(view).
// Throws FormatError naming `source` and the offset (`offset` is where the
// record starts in its file, for messages).
View decodeViewRecord(std::span<const std::byte> record, const std::string& source, std::uint64_t offset = 0);

}  // namespace kiln::formats
