// SPDX-License-Identifier: Apache-2.0
// A dump step is finished only when it is whole: every writer's file once,
// the same view records in every file, one partial per brick, view and
// layer, and (team files) every member's partials. These checks, over the
// files of one step opened without decoding pixels.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <vector>

#include "kiln/core/partial_plane.h"
#include "kiln/core/view.h"
#include "kiln/formats/dump_file.h"
#include "kiln/formats/dump_reader.h"

namespace kiln::finish {

// The files of one step, opened (headers, indexes, views and team records)
// and checked together. Throws Error naming every unreadable file at once,
// or the file and problem that makes the step incomplete.
class OpenStep {
 public:
  OpenStep(std::uint64_t dump, std::vector<std::filesystem::path> files);

  std::uint64_t dump() const { return dump_; }
  const std::vector<std::filesystem::path>& files() const { return files_; }
  const std::vector<std::unique_ptr<formats::DumpReader>>& readers() const { return readers_; }
  const std::map<std::uint32_t, View>& views() const { return views_; }
  // Views some writer's partials are missing from (team or file records),
  // with the message naming the file, member and reason. Losses of every
  // view make the constructor throw.
  const std::map<std::uint32_t, std::string>& losses() const { return losses_; }

 private:
  std::uint64_t dump_;
  std::vector<std::filesystem::path> files_;
  std::vector<std::unique_ptr<formats::DumpReader>> readers_;
  std::map<std::uint32_t, View> views_;
  std::map<std::uint32_t, std::string> losses_;
};

// In memory (tests and small tools): the same checks over decoded files, and
// the partials grouped by view.
struct DumpFile {
  std::filesystem::path path;
  formats::DumpContents contents;
};

struct AssembledStep {
  std::uint64_t dumpNumber = 0;
  std::map<std::uint32_t, View> views;
  std::map<std::uint32_t, std::vector<PartialPlane>> partials;  // by view id
};

AssembledStep assembleStep(std::uint64_t dumpNumber, std::vector<DumpFile> files);

// The finished image of one view from partials in memory: visibility order,
// "over", background.
RgbaImage finishView(const View& view, const std::vector<PartialPlane>& partials, long long* nonFinite = nullptr);

}  // namespace kiln::finish
