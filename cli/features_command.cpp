// SPDX-License-Identifier: Apache-2.0
// kiln features: reports the libraries this build links, with the versions they report at
// run time, so a user on a cluster can see what a kiln binary can do.
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include <fmt/format.h>
#include <omp.h>
#include <xxhash.h>
#include <lz4.h>
#include <zstd.h>

#include "cli_support.h"
#include "kiln/formats/dump_file.h"
#include "kiln/formats/image_io.h"
#include "kiln/render/raycast.h"
#include "kiln/render/renderer.h"

#if KILN_HAVE_MPI
#include <mpi.h>
#endif
#if KILN_HAVE_HDF5
#include <hdf5.h>
#endif
#if KILN_HAVE_NETCDF
#include <netcdf.h>
#endif
#if KILN_HAVE_FFMPEG
#include "kiln/formats/movie.h"
#endif

namespace {

using namespace kiln;

struct Feature {
  std::string name;
  bool built = false;
  std::string detail;  // library version, or why it is missing
};


std::vector<Feature> builtFeatures() {
  std::vector<Feature> f;
  std::string renderers;
  for (const std::string& name : render::rendererNames()) renderers += (renderers.empty() ? "" : ", ") + name;
  f.push_back({"renderers", true, renderers});
  std::string targets;
  for (const std::string& t : render::raycastPacketTargets()) targets += (targets.empty() ? "" : ", ") + t;
  f.push_back({"ray packets", true, fmt::format("Highway targets on this CPU: {}", targets.empty() ? "none (scalar)" : targets)});
  f.push_back({"threads", true, fmt::format("OpenMP {}, {} threads available", _OPENMP, omp_get_max_threads())});
  f.push_back({"dumps", true, fmt::format("format {}.{}, LZ4 {} (the default), zstd {}, xxHash {}.{}.{}",
                                          formats::kDumpFormatMajor, formats::kDumpFormatMinor, LZ4_versionString(),
                                          ZSTD_versionString(), XXH_VERSION_MAJOR,
                                          XXH_VERSION_MINOR, XXH_VERSION_RELEASE)});
  f.push_back({"images", true, formats::imageLibraryVersion()});
#if KILN_HAVE_MPI
  char mpi[MPI_MAX_LIBRARY_VERSION_STRING];
  int length = 0;
  MPI_Get_library_version(mpi, &length);
  std::string mpiText(mpi, static_cast<std::size_t>(length));
  f.push_back({"MPI", true, mpiText.substr(0, mpiText.find(',')) + fmt::format(" (MPI {}.{})", MPI_VERSION, MPI_SUBVERSION)});
#else
  f.push_back({"MPI", false, "built with KILN_WITH_MPI=OFF"});
#endif
#if KILN_HAVE_HDF5
  unsigned major = 0, minor = 0, release = 0;
  H5get_libversion(&major, &minor, &release);
  f.push_back({"HDF5", true, fmt::format("HDF5 {}.{}.{}", major, minor, release)});
#else
  f.push_back({"HDF5", false, "built with KILN_WITH_HDF5=OFF"});
#endif
#if KILN_HAVE_NETCDF
  const std::string nc = nc_inq_libvers();
  f.push_back({"netCDF", true, "netCDF " + nc.substr(0, nc.find(' '))});
#else
  f.push_back({"netCDF", false, "built with KILN_WITH_NETCDF=OFF"});
#endif
#if KILN_HAVE_FFMPEG
  f.push_back({"movies", true, formats::movieLibraryVersion() + " (loaded on demand)"});
#else
  f.push_back({"movies", false, "built with KILN_WITH_FFMPEG=OFF"});
#endif
  return f;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Print what this build has in it, with library versions", "kiln features"};
  if (const std::optional<int> status = cli::parseCommandLine(app, argc, argv)) return *status;
  return cli::runCommand("features", [] {
    for (const Feature& f : builtFeatures()) fmt::print("{:<15} {:<4} {}\n", f.name, f.built ? "yes" : "no", f.detail);
    return 0;
  });
}
