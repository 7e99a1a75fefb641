// SPDX-License-Identifier: Apache-2.0
// Writes a seed corpus for the reader fuzzer: valid dumps of every pixel
// precision, compressed and not, with empty partials, several views and a
// team record (kind byte 0 and the file), and the payload of each of their
// records (kind byte 1 view, 2 partial, 3 team, then the payload).
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "kiln/formats/dump.h"

namespace {

void writeSeed(const std::string& path, char kind, const std::byte* data, std::size_t size) {
  std::ofstream out(path, std::ios::binary);
  out.put(kind);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: dump_fuzz_seeds FOLDER\n");
    return 2;
  }
  using namespace kiln;
  const std::string folder = argv[1];
  int seed = 0;
  for (int precision = 0; precision < 4; ++precision)
    for (formats::PixelCompression compression :
         {formats::PixelCompression::None, formats::PixelCompression::Zstd, formats::PixelCompression::Lz4}) {
      formats::DumpContents c;
      c.header = {static_cast<std::uint64_t>(seed), 0, 2};
      View v;
      v.width = 20;
      v.height = 12;
      v.precision = static_cast<PixelPrecision>(precision);
      View w = v;
      w.id = 1;
      w.shellRadii = {0.1, 0.5, 0.9};
      w.outputPattern = "{view}/{dump}.{layer}";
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
      c.team = formats::TeamStatus{3, {{2, std::nullopt, "its render failed"}, {1, 1u, "view 1 refused"}}};
      const std::vector<std::byte> file = formats::encodeDump(c, {compression, 3, 4});
      writeSeed(folder + "/seed" + std::to_string(seed++), 0, file.data(), file.size());
      const formats::DumpReader reader(file, "seed");
      for (const formats::IndexEntry& e : reader.index()) {
        const char kind = e.type == formats::RecordType::View ? 1 : e.type == formats::RecordType::Partial ? 2 : 3;
        // The payload: the record less its 16-byte header and 8-byte checksum.
        writeSeed(folder + "/seed" + std::to_string(seed++), kind, file.data() + e.offset + 16, e.length - 24);
      }
    }
  return 0;
}
