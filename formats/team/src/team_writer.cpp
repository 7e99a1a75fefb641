// SPDX-License-Identifier: Apache-2.0
#include "kiln/formats/team_writer.h"

#include <cstring>
#include <limits>
#include <map>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "kiln/core/error.h"
#include "kiln/core/fault_injection.h"
#include "kiln/formats/partial_record.h"
#include "kiln/formats/view_record.h"

namespace kiln::formats {
namespace {

// A member's contribution, packed for the gather: u32 ok (1) or failed (0),
// u64 length + text of the failure, u32 count of views it could not render
// and per view u32 id + u64 length + text, then u64 length + record, repeated.
void packBytes(std::vector<std::byte>& out, const void* data, std::uint64_t n) {
  const std::size_t at = out.size();
  out.resize(at + sizeof n + n);
  std::memcpy(out.data() + at, &n, sizeof n);
  if (n > 0) std::memcpy(out.data() + at + sizeof n, data, n);
}

void packU32(std::vector<std::byte>& out, std::uint32_t v) {
  const std::size_t at = out.size();
  out.resize(at + 4);
  std::memcpy(out.data() + at, &v, 4);
}

std::vector<std::byte> packStatus(bool ok, const std::string& reason, const std::vector<TeamStatus::Missing>& views = {}) {
  std::vector<std::byte> out;
  out.reserve(4096);  // room for the status and the first records; also spares GCC 12 a false -Wstringop-overflow
  packU32(out, ok ? 1 : 0);
  packBytes(out, reason.data(), reason.size());
  packU32(out, static_cast<std::uint32_t>(views.size()));
  for (const TeamStatus::Missing& m : views) {
    packU32(out, m.view.value_or(0));
    packBytes(out, m.reason.data(), m.reason.size());
  }
  return out;
}

std::vector<std::byte> packFailure(const std::string& reason) { return packStatus(false, reason); }

struct Contribution {
  bool ok = false;
  std::string reason;
  std::vector<std::pair<std::uint32_t, std::string>> failedViews;
  std::vector<std::vector<std::byte>> records;
};

Contribution unpack(const std::byte* data, std::size_t size) {
  Contribution c;
  std::size_t at = 0;
  const auto take = [&](std::vector<std::byte>& out) {
    std::uint64_t n = 0;
    if (size - at < 8) return false;
    std::memcpy(&n, data + at, 8);
    at += 8;
    if (n > size - at) return false;
    out.resize(n);
    if (n > 0) std::memcpy(out.data(), data + at, n);
    at += n;
    return true;
  };
  const auto takeU32 = [&](std::uint32_t& v) {
    if (size - at < 4) return false;
    std::memcpy(&v, data + at, 4);
    at += 4;
    return true;
  };
  const Contribution damaged{false, "sent a damaged buffer", {}, {}};
  std::uint32_t ok = 0, views = 0;
  std::vector<std::byte> text;
  if (size < 4) return {false, "sent nothing", {}, {}};
  if (!takeU32(ok) || !take(text) || !takeU32(views)) return damaged;
  c.ok = ok == 1;
  c.reason.assign(reinterpret_cast<const char*>(text.data()), text.size());
  for (std::uint32_t i = 0; i < views; ++i) {
    std::uint32_t id = 0;
    if (!takeU32(id) || !take(text)) return damaged;
    c.failedViews.emplace_back(id, std::string(reinterpret_cast<const char*>(text.data()), text.size()));
  }
  std::vector<std::byte> record;
  while (at < size) {
    if (!take(record)) return damaged;
    c.records.push_back(std::move(record));
  }
  return c;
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
  MPI_Comm_rank(world, &worldRank_);
  // Writers are numbered in world-rank order of the team writers.
  int leader = teamRank_ == 0 ? 1 : 0, before = 0, count = 0;
  MPI_Exscan(&leader, &before, 1, MPI_INT, MPI_SUM, world);
  if (worldRank_ == 0) before = 0;  // MPI_Exscan leaves rank 0's result undefined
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

WriteStatus TeamDumpWriter::submit(DumpContents step) {
  const std::uint64_t dump = step.header.dumpNumber;
  std::vector<std::byte> packed = packStatus(true, {}, step.team ? step.team->missing : std::vector<TeamStatus::Missing>{});
  try {
    if (faultRequested("team-encode", worldRank_))
      throw Error(fmt::format("injected fault (KILN_FAULT=team-encode@{})", worldRank_));
    // Each member encodes its own records: views, then its partials.
    std::map<std::uint32_t, const View*> views;
    for (const View& v : step.views) {
      const std::vector<std::byte> record = encodeViewRecord(v);
      packBytes(packed, record.data(), record.size());
      views[v.id] = &v;
    }
    for (const PartialPlane& p : step.partials) {
      auto it = views.find(p.viewId);
      if (it == views.end())
        throw InvalidArgument(fmt::format("partial of brick {} names view {}, which the step lacks", p.brickId, p.viewId));
      const std::vector<std::byte> record = encodePartialRecord(p, *it->second, encode_);
      packBytes(packed, record.data(), record.size());
    }
  } catch (const std::bad_alloc&) {
    packed = packFailure("out of memory while encoding its partials");
  } catch (const std::exception& e) {
    packed = packFailure(e.what());
  }
  if (packed.size() > static_cast<std::size_t>(std::numeric_limits<int>::max()))
    packed = packFailure(fmt::format("{} bytes of partials exceed one MPI message; use smaller bricks", packed.size()));
  return exchange(dump, packed);
}

WriteStatus TeamDumpWriter::submitFailure(std::uint64_t dumpNumber, std::string reason) {
  return exchange(dumpNumber, packFailure(reason));
}

WriteStatus TeamDumpWriter::exchange(std::uint64_t dump, const std::vector<std::byte>& packed) {
  const std::string where = fmt::format("dump {} team {}", dump, teamIndex_);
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
    const std::string tooBig = fmt::format("{}: the team's partials exceed 2 GiB; nothing was written; use smaller teams", where);
    if (isWriter()) writer_->options().log(tooBig);
    return {tooBig};
  }
  MPI_Gatherv(packed.data(), mine, MPI_BYTE, all.data(), sizes.data(), offsets.data(), MPI_BYTE, 0, team_);

  WriteStatus status;
  if (isWriter()) {
    // One copy of each view (members must agree), every partial of the
    // members that made theirs, and the team record naming the others.
    std::vector<std::vector<std::byte>> viewRecords, partialRecords;
    std::map<std::uint32_t, std::size_t> viewIndex;
    TeamStatus team;
    team.members = static_cast<std::uint32_t>(teamSize_);
    for (int member = 0; member < teamSize_; ++member) {
      Contribution c = unpack(all.data() + offsets[member], static_cast<std::size_t>(sizes[member]));
      std::string disagreement;
      if (c.ok)
        for (const std::vector<std::byte>& record : c.records)
          if (recordType(record) == static_cast<std::uint32_t>(RecordType::View)) {
            const auto it = viewIndex.find(viewIdOf(record));
            if (it != viewIndex.end() && viewRecords[it->second] != record)
              disagreement = fmt::format("its view {} differs from the team's (member 0 or an earlier member)",
                                         viewIdOf(record));
          }
      const auto who = static_cast<std::uint32_t>(member);
      if (!c.ok || !disagreement.empty()) {
        team.missing.push_back({who, std::nullopt, c.ok ? disagreement : c.reason});
        continue;
      }
      for (const auto& [view, reason] : c.failedViews) team.missing.push_back({who, view, reason});
      for (std::vector<std::byte>& record : c.records) {
        if (recordType(record) == static_cast<std::uint32_t>(RecordType::View)) {
          if (viewIndex.emplace(viewIdOf(record), viewRecords.size()).second) viewRecords.push_back(std::move(record));
        } else {
          partialRecords.push_back(std::move(record));
        }
      }
    }
    for (auto& r : partialRecords) viewRecords.push_back(std::move(r));
    viewRecords.push_back(encodeTeamRecord(team));
    if (!team.complete()) {
      std::vector<std::string> named;
      for (const TeamStatus::Missing& m : team.missing)
        named.push_back(m.view ? fmt::format("member {} view {}: {}", m.member, *m.view, m.reason)
                               : fmt::format("member {}: {}", m.member, m.reason));
      status.error = fmt::format("{}: {} of {} members' partials are missing from the file ({})", where,
                                 team.missing.size(), team.members, fmt::join(named, "; "));
      writer_->options().log(status.error);
    }
    const WriteStatus written = writer_->submitEncoded(dump, std::move(viewRecords));
    if (!written.ok()) status.error = status.ok() ? written.error : status.error + "; " + written.error;
  }
  return shareStatus(status);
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
