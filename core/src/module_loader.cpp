// SPDX-License-Identifier: Apache-2.0
#include "kiln/core/module_loader.h"

#include <dlfcn.h>

#include <cstdlib>
#include <filesystem>
#include <vector>

#include <fmt/format.h>

namespace kiln {

void* loadKilnModule(const ModuleSearch& search, std::string& failure) {
  namespace fs = std::filesystem;
  std::vector<fs::path> where;
  if (const char* env = std::getenv(search.environmentVariable); env && *env) where.emplace_back(env);
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    where.push_back(self.parent_path() / search.fileName);
    where.push_back(self.parent_path().parent_path() / "libexec" / "kiln" / search.fileName);
  }
  where.emplace_back(search.buildPath);
  std::string tried;
  for (const fs::path& p : where) {
    void* h = ::dlopen(p.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!h) {
      tried += fmt::format("\n  {}: {}", p.string(), ::dlerror());
      continue;
    }
    const auto abi = reinterpret_cast<int (*)()>(::dlsym(h, search.abiSymbol));
    if (!abi || abi() != search.expectedAbi) {
      tried += fmt::format("\n  {}: interface {} (expected {})", p.string(), abi ? abi() : -1, search.expectedAbi);
      ::dlclose(h);
      continue;
    }
    return h;
  }
  failure = fmt::format("the module {} was not found or not loaded:{}", search.fileName, tried);
  return nullptr;
}

void* moduleSymbol(void* module, const char* name) { return ::dlsym(module, name); }

}  // namespace kiln
