// SPDX-License-Identifier: Apache-2.0
// libFuzzer target for the dump reader: any bytes must give a DumpContents
// or a kiln::Error, never a crash, a hang or a sanitizer report.
// Built only with -DKILN_BUILD_FUZZERS=ON and clang (see kiln.sh fuzz).
#include <cstddef>
#include <cstdint>

#include "kiln/core/error.h"
#include "kiln/formats/dump.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    const kiln::formats::DumpReader reader({reinterpret_cast<const std::byte*>(data), size}, "fuzz input");
    (void)reader.readAll();
  } catch (const kiln::Error&) {
  }
  return 0;
}
