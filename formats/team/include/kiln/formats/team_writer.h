// SPDX-License-Identifier: Apache-2.0
// MPI teams: the partials of a team of ranks are gathered to the team's
// writer rank (its lowest), which writes one dump file per team per step, so
// 110,592 ranks need not create 110,592 files per step. Every member encodes
// (and compresses) its own records before the gather, so the work stays
// spread over the ranks; only the file write is the writer's, and it runs on
// the writer's background thread.
#pragma once

#include <mpi.h>

#include <memory>

#include "kiln/formats/dump_writer.h"

namespace kiln::formats {

class TeamDumpWriter {
 public:
  // Collective over `world`. Consecutive groups of teamSize ranks form teams
  // (teamSize <= 1: every rank writes its own file). `base.writerIndex` and
  // `writerCount` are set here.
  TeamDumpWriter(MPI_Comm world, int teamSize, DumpWriterOptions base);
  // Collective over `world`: `team` is a communicator of the caller's team
  // (any grouping the solver already has, e.g. a node or a region).
  TeamDumpWriter(MPI_Comm world, MPI_Comm team, DumpWriterOptions base);
  ~TeamDumpWriter();
  TeamDumpWriter(const TeamDumpWriter&) = delete;
  TeamDumpWriter& operator=(const TeamDumpWriter&) = delete;

  // Collective over the team: every member hands its step (same views, its
  // own partials). Returns at once on members; the writer queues the file.
  WriteStatus submit(const DumpContents& contents);
  // Collective over the team: waits for the writer's queue; every member
  // gets the writer's first unreported failure.
  WriteStatus flush();
  WriteStatus close();

  bool isWriter() const { return teamRank_ == 0; }
  int teamIndex() const { return teamIndex_; }
  int teamCount() const { return teamCount_; }
  int teamSize() const { return teamSize_; }

 private:
  void setUp(MPI_Comm world, MPI_Comm team, DumpWriterOptions base);
  WriteStatus shareStatus(WriteStatus local);

  MPI_Comm team_ = MPI_COMM_NULL;
  int teamRank_ = 0, teamSize_ = 1, teamIndex_ = 0, teamCount_ = 1;
  EncodeOptions encode_;
  std::unique_ptr<DumpWriter> writer_;  // on the team's writer rank only
  bool closed_ = false;
};

}  // namespace kiln::formats
