// SPDX-License-Identifier: Apache-2.0
#include "kiln/insitu/mpi_ghost_exchange.h"

#include <climits>

#include <fmt/format.h>

#include "kiln/core/error.h"

namespace kiln::insitu {
namespace {

void check(int rc, const char* call) {
  if (rc != MPI_SUCCESS) throw IoError(fmt::format("ghost exchange: {} failed (MPI error {})", call, rc));
}

class MpiGhostExchange final : public GhostExchange {
 public:
  explicit MpiGhostExchange(MPI_Comm comm) {
    check(MPI_Comm_dup(comm, &comm_), "MPI_Comm_dup");
    MPI_Comm_rank(comm_, &rank_);
    MPI_Comm_size(comm_, &size_);
  }
  ~MpiGhostExchange() override {
    int finalized = 0;
    MPI_Finalized(&finalized);
    if (!finalized) MPI_Comm_free(&comm_);
  }

 protected:
  int members() const override { return size_; }
  int member() const override { return rank_; }

  std::vector<std::int64_t> allGather(const std::vector<std::int64_t>& mine) override {
    std::vector<std::int64_t> all(mine.size() * static_cast<std::size_t>(size_));
    check(MPI_Allgather(mine.data(), static_cast<int>(mine.size()), MPI_INT64_T, all.data(),
                        static_cast<int>(mine.size()), MPI_INT64_T, comm_),
          "MPI_Allgather");
    return all;
  }

  std::vector<double> allGatherV(const std::vector<double>& mine, const std::vector<int>& counts) override {
    std::vector<int> displacements(counts.size(), 0);
    for (std::size_t m = 1; m < counts.size(); ++m) displacements[m] = displacements[m - 1] + counts[m - 1];
    std::vector<double> all(static_cast<std::size_t>(displacements.back() + counts.back()));
    check(MPI_Allgatherv(mine.data(), static_cast<int>(mine.size()), MPI_DOUBLE, all.data(), counts.data(),
                         displacements.data(), MPI_DOUBLE, comm_),
          "MPI_Allgatherv");
    return all;
  }

  void swap(const std::vector<std::vector<std::byte>>& send, std::vector<std::vector<std::byte>>& receive) override {
    std::vector<MPI_Request> requests;
    // The sizes are agreed (both sides compute them from the announcements); nothing is sent for 0.
    const auto count = [](std::size_t bytes, int peer) {
      if (bytes > static_cast<std::size_t>(INT_MAX))
        throw InvalidArgument(fmt::format("ghost exchange: {} bytes for rank {}; expected < 2 GiB per neighbour", bytes, peer));
      return static_cast<int>(bytes);
    };
    for (int m = 0; m < size_; ++m) {
      const auto i = static_cast<std::size_t>(m);
      MPI_Request r;
      if (!receive[i].empty()) {
        check(MPI_Irecv(receive[i].data(), count(receive[i].size(), m), MPI_BYTE, m, 0, comm_, &r), "MPI_Irecv");
        requests.push_back(r);
      }
      if (!send[i].empty()) {
        check(MPI_Isend(send[i].data(), count(send[i].size(), m), MPI_BYTE, m, 0, comm_, &r), "MPI_Isend");
        requests.push_back(r);
      }
    }
    check(MPI_Waitall(static_cast<int>(requests.size()), requests.data(), MPI_STATUSES_IGNORE), "MPI_Waitall");
  }

 private:
  MPI_Comm comm_ = MPI_COMM_NULL;
  int rank_ = 0, size_ = 1;
};

}  // namespace

std::unique_ptr<GhostExchange> mpiGhostExchange(MPI_Comm comm) { return std::make_unique<MpiGhostExchange>(comm); }

}  // namespace kiln::insitu
