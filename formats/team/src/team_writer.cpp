// SPDX-License-Identifier: Apache-2.0
#include "kiln/formats/team_writer.h"

#include <cstring>
#include <limits>
#include <map>

#include <fmt/format.h>

#include "kiln/core/error.h"

namespace kiln::formats {
namespace {

// Records packed for the gather: u64 length, then the record, repeated.
void pack(std::vector<std::byte>& out, const std::vector<std::byte>& record) {
  const std::uint64_t n = record.size();
  const auto* p = reinterpret_cast<const std::byte*>(&n);
  out.insert(out.end(), p, p + sizeof n);
  out.insert(out.end(), record.begin(), record.end());
}

std::vector<std::vector<std::byte>> unpack(const std::byte* data, std::size_t size) {
  std::vector<std::vector<std::byte>> records;
  std::size_t at = 0;
  while (at + 8 <= size) {
    std::uint64_t n;
    std::memcpy(&n, data + at, 8);
    at += 8;
    if (n > size - at) break;
    records.emplace_back(data + at, data + at + n);
    at += n;
  }
  return records;
}

std::uint32_t recordType(const std::vector<std::byte>& record) {
  std::uint32_t t = 0;
  if (record.size() >= 4) std::memcpy(&t, record.data(), 4);
  return t;
}

std::uint32_t viewIdOf(const std::vector<std::byte>& viewRecord) {
  std::uint32_t id = 0;
  if (viewRecord.size() >= 20) std::memcpy(&id, viewRecord.data() + 16, 4);
  return id;
}

}  // namespace

TeamDumpWriter::TeamDumpWriter(MPI_Comm world, int teamSize, DumpWriterOptions base) {
  int rank = 0;
  MPI_Comm_rank(world, &rank);
  const int size = std::max(teamSize, 1);
  MPI_Comm team;
  MPI_Comm_split(world, rank / size, rank, &team);
  setUp(world, team, std::move(base));
  MPI_Comm_free(&team);
}

TeamDumpWriter::TeamDumpWriter(MPI_Comm world, MPI_Comm team, DumpWriterOptions base) {
  setUp(world, team, std::move(base));
}

void TeamDumpWriter::setUp(MPI_Comm world, MPI_Comm team, DumpWriterOptions base) {
  MPI_Comm_dup(team, &team_);
  MPI_Comm_rank(team_, &teamRank_);
  MPI_Comm_size(team_, &teamSize_);
  // Writers are numbered in world-rank order of the team writers.
  int leader = teamRank_ == 0 ? 1 : 0, before = 0, count = 0;
  MPI_Exscan(&leader, &before, 1, MPI_INT, MPI_SUM, world);
  int worldRank = 0;
  MPI_Comm_rank(world, &worldRank);
  if (worldRank == 0) before = 0;  // MPI_Exscan leaves rank 0's result undefined
  MPI_Allreduce(&leader, &count, 1, MPI_INT, MPI_SUM, world);
  MPI_Bcast(&before, 1, MPI_INT, 0, team_);
  teamIndex_ = before;
  teamCount_ = count;
  encode_ = base.encode;
  if (isWriter()) {
    base.writerIndex = static_cast<std::uint32_t>(teamIndex_);
    base.writerCount = static_cast<std::uint32_t>(teamCount_);
    writer_ = std::make_unique<DumpWriter>(std::move(base));
  }
}

TeamDumpWriter::~TeamDumpWriter() {
  if (!closed_) close();
  if (team_ != MPI_COMM_NULL) MPI_Comm_free(&team_);
}

WriteStatus TeamDumpWriter::submit(const DumpContents& contents) {
  // Each member encodes its own records: views, then its partials.
  std::vector<std::byte> packed;
  std::string problem;
  try {
    std::map<std::uint32_t, const View*> views;
    for (const View& v : contents.views) {
      pack(packed, encodeViewRecord(v));
      views[v.id] = &v;
    }
    for (const PartialPlane& p : contents.partials) {
      auto it = views.find(p.viewId);
      if (it == views.end())
        throw InvalidArgument(fmt::format("partial of brick {} names view {}, which the step lacks", p.brickId, p.viewId));
      pack(packed, encodePartialRecord(p, *it->second, encode_));
    }
  } catch (const std::exception& e) {
    problem = fmt::format("dump {} team {} member {}: {}", contents.header.dumpNumber, teamIndex_, teamRank_, e.what());
    packed.clear();  // the member still takes part in the gather, with nothing
  }
  if (packed.size() > static_cast<std::size_t>(std::numeric_limits<int>::max())) {
    problem = fmt::format("dump {} team {} member {}: {} bytes of partials exceed one MPI message", contents.header.dumpNumber,
                          teamIndex_, teamRank_, packed.size());
    packed.clear();
  }

  const int mine = static_cast<int>(packed.size());
  std::vector<int> sizes(isWriter() ? teamSize_ : 0), offsets(isWriter() ? teamSize_ : 0);
  MPI_Gather(&mine, 1, MPI_INT, sizes.data(), 1, MPI_INT, 0, team_);
  std::vector<std::byte> all;
  int fits = 1;
  if (isWriter()) {
    long long total = 0;
    for (int i = 0; i < teamSize_; ++i) {
      offsets[i] = static_cast<int>(std::min<long long>(total, std::numeric_limits<int>::max()));
      total += sizes[i];
    }
    // Gatherv displacements are ints: one team's step must stay under 2 GiB.
    fits = total <= std::numeric_limits<int>::max() ? 1 : 0;
    if (fits) all.resize(static_cast<std::size_t>(total));
  }
  MPI_Bcast(&fits, 1, MPI_INT, 0, team_);
  if (!fits) {
    const std::string tooBig = fmt::format("dump {} team {}: the team's partials exceed 2 GiB; use smaller teams",
                                           contents.header.dumpNumber, teamIndex_);
    if (isWriter()) writer_->options().log(tooBig);
    return {tooBig};
  }
  MPI_Gatherv(packed.data(), mine, MPI_BYTE, all.data(), sizes.data(), offsets.data(), MPI_BYTE, 0, team_);
  if (!isWriter()) return {problem};

  // The writer keeps one copy of each view (members must agree) and every partial.
  std::vector<std::vector<std::byte>> viewRecords, partialRecords;
  std::map<std::uint32_t, std::size_t> viewIndex;
  for (int member = 0; member < teamSize_; ++member) {
    for (std::vector<std::byte>& record : unpack(all.data() + offsets[member], static_cast<std::size_t>(sizes[member]))) {
      if (recordType(record) == static_cast<std::uint32_t>(RecordType::View)) {
        const std::uint32_t id = viewIdOf(record);
        auto [it, fresh] = viewIndex.emplace(id, viewRecords.size());
        if (fresh) {
          viewRecords.push_back(std::move(record));
        } else if (viewRecords[it->second] != record && problem.empty()) {
          problem = fmt::format("dump {} team {}: member {} has a view {} that differs from member 0's",
                                contents.header.dumpNumber, teamIndex_, member, id);
        }
      } else {
        partialRecords.push_back(std::move(record));
      }
    }
  }
  if (!problem.empty()) {
    writer_->options().log(problem);
    return {problem};
  }
  for (auto& r : partialRecords) viewRecords.push_back(std::move(r));
  return writer_->submitEncoded(contents.header.dumpNumber, std::move(viewRecords));
}

WriteStatus TeamDumpWriter::shareStatus(WriteStatus local) {
  int length = static_cast<int>(local.error.size());
  MPI_Bcast(&length, 1, MPI_INT, 0, team_);
  local.error.resize(static_cast<std::size_t>(length));
  MPI_Bcast(local.error.data(), length, MPI_CHAR, 0, team_);
  return local;
}

WriteStatus TeamDumpWriter::flush() { return shareStatus(isWriter() ? writer_->flush() : WriteStatus{}); }

WriteStatus TeamDumpWriter::close() {
  if (closed_) return {};
  closed_ = true;
  return shareStatus(isWriter() ? writer_->close() : WriteStatus{});
}

}  // namespace kiln::formats
