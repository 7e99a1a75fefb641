// SPDX-License-Identifier: Apache-2.0
#include "kiln/finish/work_plan.h"

#include <algorithm>
#include <set>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "kiln/core/error.h"
#include "kiln/finish/step_check.h"
#include "kiln/formats/dump_folder.h"
#include "kiln/formats/dump_reader.h"

namespace kiln::finish {
namespace {

bool selected(const View& view, const std::vector<std::string>& wanted) {
  if (wanted.empty()) return true;
  const std::string id = std::to_string(view.id);
  return std::any_of(wanted.begin(), wanted.end(), [&](const std::string& w) { return w == view.name || w == id; });
}

// Estimated seconds: decoding partial records, then compositing and writing
// the target pixels. Rough per-core rates of this code; only ratios matter
// for splitting work.
double estimatedCost(std::uint64_t storedBytes, std::uint64_t targetPixels) {
  return static_cast<double>(storedBytes) / 300e6 + static_cast<double>(targetPixels) / 30e6;
}

// The items of one opened, checked step.
std::vector<WorkItem> itemsOfStep(const FinishOptions& options, const OpenStep& step) {
  checkViewsNamed(step, options.views);
  std::map<std::uint32_t, View> views;
  for (const auto& [id, v] : step.views())
    if (selected(v, options.views)) views.emplace(id, v);
  // Per view: the bricks each layer has partials of, and their bytes on disk.
  std::map<std::uint32_t, std::map<std::uint32_t, std::set<std::uint32_t>>> bricks;
  std::map<std::uint32_t, std::uint64_t> bytes;
  for (const auto& reader : step.readers())
    for (const formats::IndexEntry& e : reader->index())
      if (e.type == formats::RecordType::Partial) bricks[e.viewId][e.layer].insert(e.brickId), bytes[e.viewId] += e.length;
  // Every layer the view has is finished, and each must hold the bricks the
  // others hold: a partial missing from one layer would be a hole in its
  // image, not a loss anyone named (kiln's renderers write every layer of
  // every brick, an empty one included).
  const auto layerProblem = [&](const View& v) -> std::string {
    const auto& perLayer = bricks[v.id];
    std::set<std::uint32_t> all;
    for (const auto& [layer, ids] : perLayer) all.insert(ids.begin(), ids.end());
    for (std::uint32_t layer = 0; layer < layerCount(v); ++layer) {
      const auto found = perLayer.find(layer);
      const std::size_t held = found == perLayer.end() ? 0 : found->second.size();
      if (held == all.size()) continue;
      std::vector<std::uint32_t> missing;
      for (std::uint32_t id : all)
        if (found == perLayer.end() || !found->second.count(id)) missing.push_back(id);
      return fmt::format("dump {} view {} '{}': layer {} lacks the partials of bricks {} that other layers have",
                         step.dump(), v.id, v.name, layer, fmt::join(missing, ", "));
    }
    return {};
  };

  std::vector<WorkItem> items;
  const auto add = [&](std::vector<std::uint32_t> ids, std::optional<SphereGroup> sphere) {
    WorkItem item;
    item.dump = step.dump();
    item.files = step.files();
    item.sphere = std::move(sphere);
    std::uint64_t pixels = 0;
    for (std::uint32_t id : ids) {
      item.views.push_back(views.at(id));
      item.storedBytes += bytes[id];
      pixels += static_cast<std::uint64_t>(views.at(id).width) * views.at(id).height;
    }
    for (std::uint32_t id : ids)
      if (auto lost = step.losses().find(id); lost != step.losses().end() && item.problem.empty()) item.problem = lost->second;
    for (std::uint32_t id : ids)
      if (item.problem.empty()) item.problem = layerProblem(views.at(id));
    for (std::uint32_t layer = 0; layer < layerCount(views.at(ids.front())); ++layer) item.layers.push_back(layer);
    item.cost = estimatedCost(item.storedBytes, pixels * item.layers.size());
    items.push_back(std::move(item));
  };
  std::set<std::uint32_t> grouped;
  if (options.assembleSpheres)
    for (const SphereGroup& g : findSphereGroups(views))
      if (layerCount(views.at(g.band)) == layerCount(views.at(g.north)) &&
          layerCount(views.at(g.band)) == layerCount(views.at(g.south))) {
        add({g.band, g.north, g.south}, g);
        grouped.insert({g.band, g.north, g.south});
      }
  for (const auto& [id, v] : views)
    if (!grouped.count(id)) add({id}, std::nullopt);
  // Dump order, then view order, whatever the grouping found first.
  std::stable_sort(items.begin(), items.end(),
                   [](const WorkItem& a, const WorkItem& b) { return a.views.front().id < b.views.front().id; });
  return items;
}

}  // namespace

void checkViewsNamed(const OpenStep& step, const std::vector<std::string>& wanted) {
  const std::map<std::uint32_t, View>& all = step.views();
  for (const std::string& w : wanted)
    if (std::none_of(all.begin(), all.end(), [&](const auto& kv) { return selected(kv.second, {w}); })) {
      std::vector<std::string> names;
      for (const auto& [id, v] : all) names.push_back(v.name);
      throw Error(fmt::format("dump {}: no view '{}'; it has {}", step.dump(), w, fmt::join(names, ", ")));
    }
}

std::vector<WorkItem> planSpan(const FinishOptions& options) {
  std::vector<std::uint64_t> steps = formats::listDumpSteps(options.dumpRoot);
  std::erase_if(steps, [&](std::uint64_t d) { return !options.dumps.contains(d); });
  std::vector<WorkItem> items;
  for (std::uint64_t dump : steps) {
    WorkItem failed;
    failed.dump = dump;
    try {
      failed.files = formats::listDumpFiles(options.dumpRoot, dump);
      if (failed.files.empty())
        throw Error(fmt::format("dump {}: no *.kiln files in {}", dump,
                                formats::dumpStepFolder(options.dumpRoot, dump).string()));
      const std::vector<WorkItem> stepItems = itemsOfStep(options, OpenStep(dump, failed.files));
      items.insert(items.end(), stepItems.begin(), stepItems.end());
    } catch (const Error& e) {
      // The step cannot be finished: every view it was to give fails, named,
      // as far as the step's readable files tell its views.
      std::map<std::uint32_t, View> known;
      for (const std::filesystem::path& path : failed.files) {
        try {
          const formats::DumpReader reader(path);
          for (const View& v : reader.views())
            if (selected(v, options.views)) known.emplace(v.id, v);
        } catch (const Error&) {
        }
      }
      failed.cost = 1e-3;
      std::string why = e.what();
      if (const std::string prefix = fmt::format("dump {}: ", dump); why.starts_with(prefix)) why.erase(0, prefix.size());
      if (known.empty()) {
        failed.problem = fmt::format("dump {}: {}", dump, why);
        items.push_back(std::move(failed));
      }
      for (const auto& [id, view] : known) {
        WorkItem item = failed;
        item.views = {view};
        item.problem = fmt::format("dump {} view {} '{}': {}", dump, id, view.name, why);
        items.push_back(std::move(item));
      }
    }
  }
  return items;
}

std::vector<std::size_t> itemsOfShare(const std::vector<WorkItem>& items, WorkShare share) {
  if (share.count < 1 || share.index >= share.count)
    throw InvalidArgument(fmt::format("work share {} of {}; expected 0 <= index < count", share.index, share.count));
  std::vector<std::size_t> byCost(items.size());
  for (std::size_t i = 0; i < items.size(); ++i) byCost[i] = i;
  std::stable_sort(byCost.begin(), byCost.end(), [&](std::size_t a, std::size_t b) { return items[a].cost > items[b].cost; });
  // Each item lands in the least loaded share, the first of equals: with more
  // shares than items, the k-th costliest lands in share k, so bins past the items'
  // count stay empty and need no memory (a count of 4e9 would need 32 GB).
  std::vector<double> load(std::min<std::size_t>(share.count, items.size()), 0.0);
  std::vector<std::size_t> mine;
  for (std::size_t i : byCost) {
    const auto bin = static_cast<unsigned>(std::min_element(load.begin(), load.end()) - load.begin());
    load[bin] += items[i].cost;
    if (bin == share.index) mine.push_back(i);
  }
  std::sort(mine.begin(), mine.end());  // back to dump order
  return mine;
}

}  // namespace kiln::finish
