// SPDX-License-Identifier: Apache-2.0
#include "kiln/jobs/mpi_session.h"

#include <cstdlib>
#include <numeric>
#include <string>

#if KILN_HAVE_MPI
#include <mpi.h>
#endif

namespace kiln::jobs {

MpiSession::MpiSession() {
#if KILN_HAVE_MPI
  // Launchers set these; without one, stay a single process.
  int initialized = 0;
  MPI_Initialized(&initialized);
  if (!initialized && (std::getenv("OMPI_COMM_WORLD_SIZE") || std::getenv("PMI_SIZE") || std::getenv("PMIX_RANK"))) {
    MPI_Init(nullptr, nullptr);
    initialized = 1;
    owns_ = true;
  }
  if (initialized) {
    active_ = true;
    MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
    MPI_Comm_size(MPI_COMM_WORLD, &size_);
  }
#endif
}

MpiSession::~MpiSession() {
#if KILN_HAVE_MPI
  if (owns_) MPI_Finalize();
#endif
}

void MpiSession::sumToRoot(std::vector<long long>& values) const {
#if KILN_HAVE_MPI
  if (!active_) return;
  std::vector<long long> sums(values.size());
  MPI_Reduce(values.data(), sums.data(), static_cast<int>(values.size()), MPI_LONG_LONG, MPI_SUM, 0, MPI_COMM_WORLD);
  if (rank_ == 0) values = sums;
#else
  (void)values;
#endif
}

std::vector<std::string> MpiSession::gatherLinesToRoot(const std::vector<std::string>& lines) const {
#if KILN_HAVE_MPI
  if (!active_) return lines;
  // Each line as its length, ':' and its bytes: a message may hold newlines
  // (a file's own text), which a separator would cut into several lines.
  std::string packed;
  for (const std::string& l : lines) packed += std::to_string(l.size()) + ':' + l;
  int length = static_cast<int>(packed.size());
  std::vector<int> lengths(static_cast<std::size_t>(size_)), offsets(static_cast<std::size_t>(size_));
  MPI_Gather(&length, 1, MPI_INT, lengths.data(), 1, MPI_INT, 0, MPI_COMM_WORLD);
  std::string all;
  if (rank_ == 0) {
    std::exclusive_scan(lengths.begin(), lengths.end(), offsets.begin(), 0);
    all.resize(static_cast<std::size_t>(offsets.back() + lengths.back()));
  }
  MPI_Gatherv(packed.data(), length, MPI_CHAR, all.data(), lengths.data(), offsets.data(), MPI_CHAR, 0, MPI_COMM_WORLD);
  std::vector<std::string> out;
  for (std::size_t start = 0; start < all.size();) {
    const std::size_t colon = all.find(':', start);
    const std::size_t bytes = std::stoull(all.substr(start, colon - start));
    out.push_back(all.substr(colon + 1, bytes));
    start = colon + 1 + bytes;
  }
  return out;
#else
  return lines;
#endif
}

std::vector<float> MpiSession::allGather(const std::vector<float>& values) const {
#if KILN_HAVE_MPI
  if (!active_ || size_ == 1) return values;
  int mine = static_cast<int>(values.size());
  std::vector<int> counts(static_cast<std::size_t>(size_)), offsets(static_cast<std::size_t>(size_));
  MPI_Allgather(&mine, 1, MPI_INT, counts.data(), 1, MPI_INT, MPI_COMM_WORLD);
  std::exclusive_scan(counts.begin(), counts.end(), offsets.begin(), 0);
  std::vector<float> all(static_cast<std::size_t>(offsets.back() + counts.back()));
  MPI_Allgatherv(values.data(), mine, MPI_FLOAT, all.data(), counts.data(), offsets.data(), MPI_FLOAT, MPI_COMM_WORLD);
  return all;
#else
  return values;
#endif
}

void MpiSession::barrier() const {
#if KILN_HAVE_MPI
  if (active_) MPI_Barrier(MPI_COMM_WORLD);
#endif
}

void MpiSession::abort(int status) const {
#if KILN_HAVE_MPI
  if (active_) MPI_Abort(MPI_COMM_WORLD, status);
#endif
  std::exit(status);
}

}  // namespace kiln::jobs
