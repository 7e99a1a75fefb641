// SPDX-License-Identifier: Apache-2.0
// Every file one work item becomes (formats x whole image, tiles, windows;
// its views, its layers and the sphere it assembles), and whether they are
// all there and newer than the item's dumps. Private to kiln_finish.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "kiln/core/partial_plane.h"
#include "kiln/finish/finish_options.h"
#include "kiln/finish/work_plan.h"

namespace kiln::finish::detail {

// One piece of a finished image: the whole, a tile or a window.
struct Piece {
  std::string suffix;
  std::optional<PixelRect> rect;
};

std::vector<Piece> piecesOf(const FinishOptions& options, const View& view);

std::filesystem::path piecePath(const FinishOptions& options, const std::string& stem, const Piece& piece,
                                const std::string& extension);

// The views an item writes: its own, and the sphere it assembles.
std::vector<View> outputViews(const WorkItem& item);

std::vector<std::filesystem::path> outputsOf(const FinishOptions& options, const WorkItem& item, std::string_view dump);

// Complete (atomic writes: present means whole) and newer than every dump file.
bool upToDate(const std::vector<std::filesystem::path>& outputs, const std::vector<std::filesystem::path>& dumps);

}  // namespace kiln::finish::detail
