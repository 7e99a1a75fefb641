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
  MpiSession();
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
  // Ends every rank: for a failure after which the others would wait forever.
  [[noreturn]] void abort(int status) const;

 private:
  bool active_ = false;
  int rank_ = 0;
  int size_ = 1;
};

}  // namespace kiln::jobs
