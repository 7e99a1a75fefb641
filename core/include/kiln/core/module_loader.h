// SPDX-License-Identifier: Apache-2.0
// kiln's own modules: shared objects kiln builds beside its programs and
// installs in libexec/kiln, loaded on first use so that the programs that
// never need a heavy library (OpenImageIO, FFmpeg) never load it. One place
// says where a module is looked for and checks its interface number.
#pragma once

#include <string>

namespace kiln {

struct ModuleSearch {
  const char* fileName;            // e.g. "kiln-image-oiio.so"
  const char* environmentVariable; // a path to try first (tests, relocated installs)
  const char* buildPath;           // where the build tree made it
  const char* abiSymbol;           // an extern "C" int(void) returning the module's interface number
  int expectedAbi;
};

// The handle of the loaded module (kept for the process's life), looked for
// in $environmentVariable, beside the running program, in
// ../libexec/kiln from it, and at buildPath. nullptr when none loads, with
// `failure` listing each place tried and why.
void* loadKilnModule(const ModuleSearch& search, std::string& failure);

// A symbol of a loaded module, or nullptr.
void* moduleSymbol(void* module, const char* name);

}  // namespace kiln
