// SPDX-License-Identifier: Apache-2.0
// Private to kiln_solver_io.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "kiln/formats/solver_file.h"

namespace kiln::formats::detail {

struct Expression {
  enum Kind { Sum, Speed } kind = Sum;
  std::vector<std::string> variables;
};
Expression parseExpression(const std::string& text);

std::unique_ptr<SolverFile> openNetcdf(const std::string& path);
std::unique_ptr<SolverFile> openHdf5(const std::string& path, const std::string& dataset, ArrayOrder order);

}  // namespace kiln::formats::detail
