// SPDX-License-Identifier: Apache-2.0
// kiln's exceptions. Messages start with their subject (a file, a view, a
// parameter) and say what was expected. No exception crosses the C API.
#pragma once

#include <stdexcept>
#include <string>

namespace kiln {

class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A file or buffer that does not follow its format: names the file and offset.
class FormatError : public Error {
 public:
  using Error::Error;
};

// A parameter with a value kiln cannot use: names the parameter.
class InvalidArgument : public Error {
 public:
  using Error::Error;
};

// The operating system refused a read or write: names the path and errno text.
class IoError : public Error {
 public:
  using Error::Error;
};

}  // namespace kiln
