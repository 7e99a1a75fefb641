// SPDX-License-Identifier: Apache-2.0
// MPI teams: the partials of a team of ranks are gathered to the team's
// writer rank (its lowest), which writes one dump file per team per step, so
// 110,592 ranks need not create 110,592 files per step. Every member encodes
// (and compresses) its own records before the gather, so the work stays
// spread over the ranks; only the file write is the writer's, and it runs on
// the writer's background thread.
//
// Nothing is lost silently: a member whose step failed (its encode, its
// render, a view that disagrees with the team's) still takes part in the
// gather; the team file's team record names it and why, so the finish job
// reports it, and every member's submit returns the step's status.
#pragma once

#include <mpi.h>

#include <memory>

#include "kiln/formats/dump_writer.h"

namespace kiln::formats {

class TeamDumpWriter final : public DumpSink {
 public:
  // Collective over `world`. Consecutive groups of teamSize ranks form teams
  // (teamSize <= 1: every rank writes its own file). `base.writerIndex` and
  // `writerCount` are set here.
  TeamDumpWriter(MPI_Comm world, int teamSize, DumpWriterOptions base);
  // Collective over `world`: `team` is a communicator of the caller's team
  // (any grouping the solver already has, e.g. a node or a region).
  TeamDumpWriter(MPI_Comm world, MPI_Comm team, DumpWriterOptions base);
  ~TeamDumpWriter() override;
  TeamDumpWriter(const TeamDumpWriter&) = delete;
  TeamDumpWriter& operator=(const TeamDumpWriter&) = delete;

  // Collective over the team: every member hands its step (same views, its
  // own partials). Every member gets the step's status: failed members,
  // and the writer's first unreported write failure.
  WriteStatus submit(DumpContents step) override;
  // Collective over the team: this member takes part with nothing, and the
  // file records it as missing with `reason`.
  WriteStatus submitFailure(std::uint64_t dumpNumber, std::string reason) override;
  // Collective over the team: waits for the writer's queue; every member
  // gets the writer's first unreported failure.
  WriteStatus flush() override;
  WriteStatus close() override;

  bool isWriter() const { return teamRank_ == 0; }
  int teamIndex() const { return teamIndex_; }
  int teamCount() const { return teamCount_; }
  int teamSize() const { return teamSize_; }

 private:
  void setUp(MPI_Comm world, MPI_Comm team, DumpWriterOptions base);
  // The collective part of a step: this member's packed records (or its failure).
  WriteStatus exchange(std::uint64_t dumpNumber, const std::vector<std::byte>& packed);
  WriteStatus shareStatus(WriteStatus local);

  MPI_Comm team_ = MPI_COMM_NULL;
  int worldRank_ = 0, teamRank_ = 0, teamSize_ = 1, teamIndex_ = 0, teamCount_ = 1;
  EncodeOptions encode_;
  std::unique_ptr<DumpWriter> writer_;  // on the team's writer rank only
  bool closed_ = false;
};

}  // namespace kiln::formats
