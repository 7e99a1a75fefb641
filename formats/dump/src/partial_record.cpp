// SPDX-License-Identifier: Apache-2.0
#include "kiln/formats/partial_record.h"

#include "kiln/core/error.h"
#include "pixel_codec.h"
#include "record_codecs.h"
#include "record_framing.h"

namespace kiln::formats {
namespace detail {

PartialPrefix decodePartialPrefix(ByteReader& r) {
  PartialPrefix p{};
  p.viewId = r.get<std::uint32_t>("partial view id");
  p.brickId = r.get<std::uint32_t>("partial brick id");
  p.layer = r.get<std::uint32_t>("partial layer");
  r.get<std::uint32_t>("reserved");
  p.brickBox = getBox(r, "partial brick box");
  p.rect.x0 = r.get<std::int32_t>("partial rect");
  p.rect.y0 = r.get<std::int32_t>("partial rect");
  p.rect.x1 = r.get<std::int32_t>("partial rect");
  p.rect.y1 = r.get<std::int32_t>("partial rect");
  if (p.rect.empty()) p.rect = {};
  const auto precision = r.get<std::uint8_t>("pixel precision");
  const auto compression = r.get<std::uint8_t>("compression");
  p.tileSize = r.get<std::uint16_t>("tile size");
  if (precision > 3) r.fail(fmt::format("pixel precision {}; expected 0..3 (u8, u16, f16, f32)", precision));
  if (compression > static_cast<std::uint8_t>(PixelCompression::Lz4))
    r.fail(fmt::format("compression {}; this build reads 0 (none), 1 (zstd) and 2 (LZ4)", compression));
  if (p.tileSize < 1) r.fail("tile size 0; expected at least 1");
  p.precision = static_cast<PixelPrecision>(precision);
  p.compression = static_cast<PixelCompression>(compression);
  p.tilesStored = r.get<std::uint32_t>("stored tile count");
  p.maskBytes = r.get<std::uint64_t>("tile mask length");
  p.rawBytes = r.get<std::uint64_t>("raw pixel length");
  p.dataBytes = r.get<std::uint64_t>("stored pixel length");
  return p;
}

}  // namespace detail

std::vector<std::byte> encodePartialRecord(const PartialPlane& p, const View& view, const EncodeOptions& options) {
  using namespace detail;
  const std::string where = fmt::format("view {} '{}': partial of brick {}", view.id, view.name, p.brickId);
  if (p.viewId != view.id) throw InvalidArgument(fmt::format("{}: its view id is {}", where, p.viewId));
  if (options.tileSize < 1 || options.tileSize > 4096)
    throw InvalidArgument(fmt::format("dump tile size {}; expected 1..4096", options.tileSize));
  const PixelRect& r = p.rect;
  if (!r.empty() && (r.x0 < 0 || r.y0 < 0 || r.x1 > view.width || r.y1 > view.height))
    throw InvalidArgument(
        fmt::format("{}: rect {} lies outside the {}x{} image", where, toString(r), view.width, view.height));
  if (p.pixels.size() != static_cast<std::size_t>(r.area()))
    throw InvalidArgument(
        fmt::format("{}: {} pixels for rect {}; expected {}", where, p.pixels.size(), toString(r), r.area()));
  if (p.layer >= layerCount(view))
    throw InvalidArgument(fmt::format("{}: layer {}; the view has {} layers", where, p.layer, layerCount(view)));
  const EncodedPixels pixels = encodePixels(p, view.precision, options);
  return makeRecord(RecordType::Partial, [&](ByteWriter& w) {
    w.put(p.viewId);
    w.put(p.brickId);
    w.put(p.layer);
    w.put(std::uint32_t{0});
    putBox(w, p.brickBox);
    const PixelRect stored = r.empty() ? PixelRect{} : r;
    w.put(static_cast<std::int32_t>(stored.x0));
    w.put(static_cast<std::int32_t>(stored.y0));
    w.put(static_cast<std::int32_t>(stored.x1));
    w.put(static_cast<std::int32_t>(stored.y1));
    w.put(static_cast<std::uint8_t>(view.precision));
    w.put(static_cast<std::uint8_t>(pixels.compression));
    w.put(static_cast<std::uint16_t>(options.tileSize));
    w.put(pixels.tilesStored);
    w.put(static_cast<std::uint64_t>(pixels.tileMask.size()));
    w.put(pixels.rawBytes);
    w.put(static_cast<std::uint64_t>(pixels.data.size()));
    w.putBytes(pixels.tileMask.data(), pixels.tileMask.size());
    w.putBytes(pixels.data.data(), pixels.data.size());
  }, 128 + pixels.tileMask.size() + pixels.data.size());
}

}  // namespace kiln::formats
