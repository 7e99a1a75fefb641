// SPDX-License-Identifier: Apache-2.0
// What the MPI test programs share: the world's rank and size, a temporary
// folder every rank sees, and a main that runs the tests on every rank with
// one rank printing (a failure on any rank fails the run's exit status).
#pragma once

#include <mpi.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>

namespace kiln::testing {

inline int worldRank() {
  int r = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &r);
  return r;
}

inline int worldSize() {
  int n = 1;
  MPI_Comm_size(MPI_COMM_WORLD, &n);
  return n;
}

// A folder made by rank 0 and shared by every rank, removed (by rank 0,
// after every rank is done with it) at the end of its scope.
class SharedTempFolder {
 public:
  SharedTempFolder() {
    char path[4096] = {};
    if (worldRank() == 0) {
      std::error_code ec;  // $TMPDIR, as every other test's folder
      std::string pattern = (std::filesystem::temp_directory_path(ec) / "kiln-mpi-XXXXXX").string();
      if (!ec && mkdtemp(pattern.data())) std::snprintf(path, sizeof path, "%s", pattern.c_str());
    }
    MPI_Bcast(path, sizeof path, MPI_CHAR, 0, MPI_COMM_WORLD);
    path_ = path;
    if (path_.empty()) {  // never write into the working folder instead
      if (worldRank() == 0) std::fprintf(stderr, "SharedTempFolder: cannot make a folder in the temporary folder\n");
      MPI_Abort(MPI_COMM_WORLD, 1);
    }
  }
  ~SharedTempFolder() {
    MPI_Barrier(MPI_COMM_WORLD);
    std::error_code ec;
    if (worldRank() == 0) std::filesystem::remove_all(path_, ec);
  }
  SharedTempFolder(const SharedTempFolder&) = delete;
  SharedTempFolder& operator=(const SharedTempFolder&) = delete;
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

inline int runMpiTests(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  ::testing::InitGoogleTest(&argc, argv);
  if (worldRank() != 0) {
    auto& listeners = ::testing::UnitTest::GetInstance()->listeners();
    delete listeners.Release(listeners.default_result_printer());
  }
  const int failed = RUN_ALL_TESTS();
  int anyFailed = 0;
  MPI_Allreduce(&failed, &anyFailed, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
  MPI_Finalize();
  return anyFailed;
}

}  // namespace kiln::testing
