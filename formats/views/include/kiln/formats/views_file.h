// SPDX-License-Identifier: Apache-2.0
// Views from a file at run time: the views TOML (one [[view]] table per
// view; positions are fractions of the domain box, radii fractions of its
// largest side; README "Views file"), so a run changes cameras without a
// rebuild. Unknown keys are reported, wrong ones name the file, view and key.
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "kiln/core/geometry.h"
#include "kiln/core/view.h"

namespace kiln::formats {

// Throws InvalidArgument naming the file, view and key; unknown keys go to `warn`.
std::vector<View> loadViews(const std::filesystem::path& path, const Box3& domain, double cell, int defaultWidth,
                            int defaultHeight, const std::function<void(const std::string&)>& warn);

// The view used without a views file (and the defaults of every file view):
// an oblique perspective that shows the whole box, half-cell steps.
View obliqueView(const Box3& domain, double cell, int width, int height);

}  // namespace kiln::formats
