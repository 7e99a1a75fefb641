// SPDX-License-Identifier: Apache-2.0
// MPI for the kiln tool: initialized only when the process was started by
// mpirun/srun (so a plain `kiln finish` never needs an MPI launcher), and
// finalized on scope exit. A build without MPI is always one process.
#pragma once

#include <string>
#include <vector>

namespace kiln::jobs {

class MpiSession {
 public:
  // Initializes MPI when a launcher started the process (and MPI is not
  // initialized already, e.g. by a test harness, which then finalizes it).
  MpiSession();
  // One process, MPI untouched.
  struct SingleProcess {};
  explicit MpiSession(SingleProcess) {}
  ~MpiSession();
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;

  bool active() const { return active_; }
  int rank() const { return rank_; }
  int size() const { return size_; }

  // Sums `values` over the ranks onto rank 0 (in place there).
  void sumToRoot(std::vector<long long>& values) const;
  // Every rank's lines, in rank order, on rank 0.
  std::vector<std::string> gatherLinesToRoot(const std::vector<std::string>& lines) const;
  // Every rank's values, in rank order, on every rank.
  std::vector<float> allGather(const std::vector<float>& values) const;
  void barrier() const;
  // Ends every rank: for a failure after which the others would wait forever.
  [[noreturn]] void abort(int status) const;

 private:
  bool active_ = false;
  bool owns_ = false;  // this session initialized MPI, and finalizes it
  int rank_ = 0;
  int size_ = 1;
};

}  // namespace kiln::jobs
