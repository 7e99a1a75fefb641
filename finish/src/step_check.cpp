// SPDX-License-Identifier: Apache-2.0
#include "kiln/finish/step_check.h"

#include <set>
#include <tuple>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "kiln/core/error.h"
#include "kiln/finish/composite.h"

namespace kiln::finish {
namespace fs = std::filesystem;
namespace {

// What the checks need of one file, whether decoded or only opened.
struct StepFileFacts {
  const fs::path* path;
  const formats::DumpHeader* header;
  const std::vector<View>* views;
  const std::optional<formats::TeamStatus>* team;
};

// Every writer of the step, exactly once.
void checkWriters(std::uint64_t dumpNumber, const std::vector<StepFileFacts>& files) {
  if (files.empty()) throw Error(fmt::format("dump {}: no dump files", dumpNumber));
  const std::uint32_t writers = files.front().header->writerCount;
  std::map<std::uint32_t, const fs::path*> byWriter;
  for (const StepFileFacts& f : files) {
    const formats::DumpHeader& h = *f.header;
    if (h.dumpNumber != dumpNumber)
      throw Error(fmt::format("{}: holds dump {}; expected dump {}", f.path->string(), h.dumpNumber, dumpNumber));
    if (h.writerCount != writers)
      throw Error(fmt::format("{}: says the step has {} writers; {} says {}", f.path->string(), h.writerCount,
                              files.front().path->string(), writers));
    auto [it, fresh] = byWriter.emplace(h.writerIndex, f.path);
    if (!fresh)
      throw Error(fmt::format("{}: writer {} also wrote {}", f.path->string(), h.writerIndex, it->second->string()));
  }
  if (byWriter.size() != writers) {
    std::vector<std::uint32_t> missing;
    for (std::uint32_t w = 0; w < writers && missing.size() < 20; ++w)
      if (!byWriter.count(w)) missing.push_back(w);
    throw Error(fmt::format("dump {}: {} of {} writers' files are missing (writers {}{})", dumpNumber,
                            writers - byWriter.size(), writers, fmt::join(missing, ", "),
                            missing.size() == 20 ? ", ..." : ""));
  }
}

std::string describeLoss(const StepFileFacts& f, std::uint64_t dumpNumber, const formats::TeamStatus::Missing& m,
                         std::uint32_t members) {
  return fmt::format("{}: dump {} writer {}: {}{}'s partials are missing: {}", f.path->string(), dumpNumber,
                     f.header->writerIndex, members > 1 ? fmt::format("team member {} of {}", m.member, members) : "the writer",
                     m.view ? fmt::format(" (view {})", *m.view) : "", m.reason);
}

// Every writer's (and team member's) losses, by view; those of every view
// make the whole step fail.
void collectLosses(std::uint64_t dumpNumber, const std::vector<StepFileFacts>& files,
                   std::map<std::uint32_t, std::string>& byView) {
  for (const StepFileFacts& f : files) {
    if (!*f.team) continue;
    const formats::TeamStatus& t = **f.team;
    for (const formats::TeamStatus::Missing& m : t.missing) {
      if (!m.view) throw Error(describeLoss(f, dumpNumber, m, t.members));
      byView.emplace(*m.view, describeLoss(f, dumpNumber, m, t.members));
    }
  }
}

// The step's views; every file that carries a view carries the same record.
std::map<std::uint32_t, View> mergeViews(const std::vector<StepFileFacts>& files) {
  std::map<std::uint32_t, View> views;
  std::map<std::uint32_t, const fs::path*> source;
  for (const StepFileFacts& f : files)
    for (const View& v : *f.views) {
      auto [it, fresh] = views.emplace(v.id, v);
      if (fresh) source[v.id] = f.path;
      else if (!(it->second == v))
        throw Error(fmt::format("{}: view {} differs from the view {} in {}", f.path->string(), v.id, v.id,
                                source[v.id]->string()));
    }
  return views;
}

using PartialKey = std::tuple<std::uint32_t, std::uint32_t, std::uint32_t>;  // view, layer, brick

void checkUnique(std::set<PartialKey>& seen, const PartialKey& key, const fs::path& path) {
  if (!seen.insert(key).second)
    throw Error(fmt::format("{}: brick {} has a second partial for view {} layer {}", path.string(), std::get<2>(key),
                            std::get<0>(key), std::get<1>(key)));
}

std::map<std::uint32_t, View> checkFacts(std::uint64_t dump, const std::vector<StepFileFacts>& facts,
                                         std::map<std::uint32_t, std::string>& losses) {
  checkWriters(dump, facts);
  collectLosses(dump, facts, losses);
  return mergeViews(facts);
}

}  // namespace

OpenStep::OpenStep(std::uint64_t dump, std::vector<fs::path> files) : dump_(dump), files_(std::move(files)) {
  std::vector<std::string> errors;
  for (const fs::path& path : files_) {
    try {
      readers_.push_back(std::make_unique<formats::DumpReader>(path));
    } catch (const Error& e) {
      errors.push_back(e.what());
    }
  }
  if (!errors.empty()) throw Error(fmt::format("{}", fmt::join(errors, "\n")));
  std::vector<StepFileFacts> facts;
  for (std::size_t i = 0; i < readers_.size(); ++i)
    facts.push_back({&files_[i], &readers_[i]->header(), &readers_[i]->views(), &readers_[i]->team()});
  views_ = checkFacts(dump, facts, losses_);
  std::set<PartialKey> seen;
  for (std::size_t i = 0; i < readers_.size(); ++i)
    for (const formats::IndexEntry& e : readers_[i]->index()) {
      if (e.type != formats::RecordType::Partial) continue;
      if (!views_.count(e.viewId))
        throw Error(fmt::format("{}: a partial names view {}, which no file of dump {} describes", files_[i].string(),
                                e.viewId, dump));
      checkUnique(seen, {e.viewId, e.layer, e.brickId}, files_[i]);
    }
}

AssembledStep assembleStep(std::uint64_t dumpNumber, std::vector<DumpFile> files) {
  std::vector<StepFileFacts> facts;
  for (const DumpFile& f : files) facts.push_back({&f.path, &f.contents.header, &f.contents.views, &f.contents.team});
  AssembledStep assembled;
  assembled.dumpNumber = dumpNumber;
  std::map<std::uint32_t, std::string> losses;
  assembled.views = checkFacts(dumpNumber, facts, losses);
  if (!losses.empty()) throw Error(losses.begin()->second);
  std::set<PartialKey> seen;
  for (DumpFile& f : files)
    for (PartialPlane& p : f.contents.partials) {
      checkUnique(seen, {p.viewId, p.layer, p.brickId}, f.path);
      assembled.partials[p.viewId].push_back(std::move(p));
    }
  return assembled;
}

RgbaImage finishView(const View& view, const std::vector<PartialPlane>& partials, long long* nonFinite) {
  RgbaImage image = compositeView(view, MemoryFeed(partials));
  const long long replaced = finishOverBackground(view, image);
  if (nonFinite) *nonFinite += replaced;
  return image;
}

}  // namespace kiln::finish
