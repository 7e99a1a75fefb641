// SPDX-License-Identifier: Apache-2.0
// What this build of kiln has in it: `kiln features`.
#pragma once

#include <string>
#include <vector>

namespace kiln::jobs {

struct Feature {
  std::string name;
  bool built = false;
  std::string detail;  // library version, or why it is missing
};

std::vector<Feature> builtFeatures();

}  // namespace kiln::jobs
