// SPDX-License-Identifier: Apache-2.0
#include "item_outputs.h"

#include "kiln/core/output_names.h"
#include "kiln/finish/tiles.h"

namespace kiln::finish::detail {
namespace fs = std::filesystem;

std::vector<Piece> piecesOf(const FinishOptions& o, const View& view) {
  std::vector<Piece> pieces{{"", std::nullopt}};
  if (o.tilesRight * o.tilesDown > 1)
    for (const ImagePiece& t : gridTiles(view.width, view.height, o.tilesRight, o.tilesDown))
      pieces.push_back({t.suffix, t.rect});
  const Projection p = view.camera.projection;
  if (o.windowDegrees > 0 && (p == Projection::LonLat || p == Projection::Sphere))
    for (const ImagePiece& w : lonLatWindows(view, o.windowDegrees)) pieces.push_back({w.suffix, w.rect});
  return pieces;
}

fs::path piecePath(const FinishOptions& o, const std::string& stem, const Piece& piece, const std::string& ext) {
  return o.outputFolder / (stem + piece.suffix + "." + ext);
}

std::vector<View> outputViews(const WorkItem& item) {
  std::vector<View> views = item.views;
  if (item.sphere) views.push_back(item.sphere->sphere);
  return views;
}

std::vector<fs::path> outputsOf(const FinishOptions& o, const WorkItem& item, std::string_view dump) {
  std::vector<fs::path> paths;
  const bool layered = item.layered();
  for (const View& v : outputViews(item))
    for (std::uint32_t layer : item.layers) {
      const std::string stem = outputStem(v, dump, layered ? std::optional(layer) : std::nullopt);
      for (const Piece& piece : piecesOf(o, v))
        for (const std::string& ext : o.extensions) paths.push_back(piecePath(o, stem, piece, ext));
    }
  return paths;
}

bool upToDate(const std::vector<fs::path>& outputs, const std::vector<fs::path>& dumps) {
  std::error_code ec;
  fs::file_time_type newestDump = fs::file_time_type::min();
  for (const fs::path& d : dumps) newestDump = std::max(newestDump, fs::last_write_time(d, ec));
  for (const fs::path& out : outputs) {
    const fs::file_time_type t = fs::last_write_time(out, ec);
    if (ec || t < newestDump) return false;
  }
  return !outputs.empty();
}

}  // namespace kiln::finish::detail
