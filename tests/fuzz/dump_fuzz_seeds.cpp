// SPDX-License-Identifier: Apache-2.0
// Writes a seed corpus of valid dumps for the reader fuzzer: every pixel
// precision, compressed and not, empty partials, several views.
#include <cstdio>
#include <string>

#include "kiln/formats/dump.h"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: dump_fuzz_seeds FOLDER\n");
    return 2;
  }
  using namespace kiln;
  int seed = 0;
  for (int precision = 0; precision < 4; ++precision)
    for (int level : {0, 3}) {
      formats::DumpContents c;
      c.header = {static_cast<std::uint64_t>(seed), 0, 2};
      View v;
      v.width = 20;
      v.height = 12;
      v.precision = static_cast<PixelPrecision>(precision);
      View w = v;
      w.id = 1;
      c.views = {v, w};
      PartialPlane p;
      p.rect = {1, 2, 19, 11};
      for (int i = 0; i < p.rect.area(); ++i) {
        const float a = i % 7 == 0 ? 0.0f : static_cast<float>(i % 50) / 50.0f;
        p.pixels.push_back({a * 0.5f, a * 0.25f, a, a});
      }
      PartialPlane empty;
      empty.viewId = 1;
      empty.brickId = 1;
      c.partials = {p, empty};
      formats::writeDumpFile(std::string(argv[1]) + "/seed" + std::to_string(seed++) + ".kiln", c, {level, 4});
    }
  return 0;
}
