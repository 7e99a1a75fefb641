// SPDX-License-Identifier: Apache-2.0
// `kiln`: the front end. Every sub-command is an executable of its own
// (kiln-finish, kiln-dump, ...; git's model), linked with only the libraries
// it needs, so `kiln dump info` or a Slurm task's `kiln finish` does not
// load FFmpeg, HDF5 or netCDF. This file only prints the command list and
// replaces itself (execv) with the sub-command's program.
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace {

namespace fs = std::filesystem;

struct Command {
  const char* name;
  const char* summary;
};

constexpr Command kCommands[] = {
    {"demo", "the whole pipeline on an analytic star, no data files needed"},
    {"finish", "composite the dumps of a span of steps into images (also MPI, Slurm arrays, --follow, --movie)"},
    {"render", "render solver output (netCDF WRF/CM1, HDF5) or the reference scene into dumps or an image"},
    {"movie", "encode a view's images into webm/mp4/mkv; join segments (movie concat)"},
    {"explore", "shell exploration files: build, info, range composites, the browser explorer, export"},
    {"jobs", "plan finish jobs from rates measured here; write Slurm job-array scripts"},
    {"dump", "inspect (info) and check (verify) dump files"},
    {"compare", "the largest per-channel difference of two images"},
    {"bench", "measurements: the accuracy sweep"},
    {"example", "write a small synthetic WRF or CM1 file to try kiln render on"},
    {"renderers", "list the registered renderer plugins"},
    {"features", "what this build has in it, with library versions"},
};

fs::path selfFolder() {
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::path(".") : self.parent_path();
}

// The program of a sub-command: beside this one (the build tree and bin/),
// or in the install's libexec/kiln.
fs::path programOf(std::string_view command) {
  const fs::path folder = selfFolder();
  const std::string name = "kiln-" + std::string(command);
  for (const fs::path& candidate : {folder / name, folder.parent_path() / "libexec" / "kiln" / name}) {
    std::error_code ec;
    if (fs::is_regular_file(candidate, ec)) return candidate;
  }
  return {};
}

int usage(FILE* out) {
  std::fprintf(out,
               "kiln: in-situ volume rendering of Cartesian-grid simulations, from bricks to images\n\n"
               "usage: kiln COMMAND [ARGS...]     kiln COMMAND --help     kiln --version\n\ncommands:\n");
  for (const Command& c : kCommands) {
    const bool built = !programOf(c.name).empty();
    std::fprintf(out, "  %-10s %s%s\n", c.name, c.summary, built ? "" : " (not in this build)");
  }
  return out == stdout ? 0 : 2;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) return usage(stderr);
  const std::string_view command = argv[1];
  if (command == "--help" || command == "-h" || command == "help") return usage(stdout);
  if (command == "--version") {
    std::printf("kiln %s\n", KILN_VERSION);
    return 0;
  }
  bool known = false;
  for (const Command& c : kCommands) known = known || command == c.name;
  if (!known) {
    std::fprintf(stderr, "kiln: '%.*s' is not a kiln command; expected one of:", static_cast<int>(command.size()),
                 command.data());
    for (const Command& c : kCommands) std::fprintf(stderr, " %s", c.name);
    std::fprintf(stderr, " (kiln --help)\n");
    return 2;
  }
  const fs::path program = programOf(command);
  if (program.empty()) {
    std::fprintf(stderr, "kiln %.*s: not in this build (its libraries were turned off at configure time; see kiln features)\n",
                 static_cast<int>(command.size()), command.data());
    return 2;
  }
  std::vector<char*> args(argv + 1, argv + argc);
  const std::string name = program.string();
  args[0] = const_cast<char*>(name.c_str());
  args.push_back(nullptr);
  ::execv(name.c_str(), args.data());
  std::fprintf(stderr, "kiln %.*s: cannot run %s: %s\n", static_cast<int>(command.size()), command.data(), name.c_str(),
               std::strerror(errno));
  return 2;
}
