// SPDX-License-Identifier: Apache-2.0
#include "kiln/finish/finish_span.h"

#include <algorithm>
#include <chrono>
#include <charconv>
#include <memory>
#include <set>
#include <tuple>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "kiln/core/error.h"
#include "kiln/finish/composite.h"
#include "kiln/finish/sphere.h"
#include "kiln/finish/tiles.h"
#include "kiln/formats/image_io.h"

namespace kiln::finish {
namespace fs = std::filesystem;

// ---- Spans -------------------------------------------------------------------

bool DumpSpan::contains(std::uint64_t dump) const {
  if ((first && dump < *first) || (last && dump > *last)) return false;
  return step <= 1 || (dump - first.value_or(0)) % step == 0;
}

DumpSpan parseDumpSpan(std::string_view text) {
  const auto bad = [&](std::string_view why) {
    return InvalidArgument(fmt::format("dump span '{}': {}; expected A:B[:STEP], A:, :B or A", text, why));
  };
  const auto number = [&](std::string_view part) -> std::optional<std::uint64_t> {
    if (part.empty()) return std::nullopt;
    std::uint64_t value = 0;
    const auto [end, ec] = std::from_chars(part.data(), part.data() + part.size(), value);
    if (ec != std::errc() || end != part.data() + part.size()) throw bad(fmt::format("'{}' is not a dump number", part));
    return value;
  };
  DumpSpan span;
  std::vector<std::string_view> parts;
  for (std::size_t start = 0;;) {
    const std::size_t colon = text.find(':', start);
    parts.push_back(text.substr(start, colon == std::string_view::npos ? std::string_view::npos : colon - start));
    if (colon == std::string_view::npos) break;
    start = colon + 1;
  }
  if (parts.size() > 3) throw bad("too many ':'");
  span.first = number(parts[0]);
  span.last = parts.size() == 1 ? span.first : number(parts[1]);
  if (parts.size() == 3) {
    const std::optional<std::uint64_t> step = number(parts[2]);
    if (!step || *step == 0) throw bad("the step must be a positive number");
    span.step = *step;
  }
  if (span.first && span.last && *span.last < *span.first) throw bad("the span ends before it starts");
  return span;
}

// ---- Checking a step ---------------------------------------------------------

namespace {

// What the checks need of one file, whether decoded or only opened.
struct StepFileFacts {
  const fs::path* path;
  const formats::DumpHeader* header;
  const std::vector<View>* views;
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

}  // namespace

AssembledStep assembleStep(std::uint64_t dumpNumber, std::vector<DumpFile> files) {
  std::vector<StepFileFacts> facts;
  for (const DumpFile& f : files) facts.push_back({&f.path, &f.contents.header, &f.contents.views});
  checkWriters(dumpNumber, facts);
  AssembledStep assembled;
  assembled.dumpNumber = dumpNumber;
  assembled.views = mergeViews(facts);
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

void FinishSummary::add(const FinishSummary& o) {
  items += o.items, itemsFinished += o.itemsFinished, itemsSkipped += o.itemsSkipped, itemsFailed += o.itemsFailed;
  stepsFinished += o.stepsFinished, imagesWritten += o.imagesWritten, imagesKept += o.imagesKept;
  nonFinitePixels += o.nonFinitePixels, partials += o.partials, pixelBytes += o.pixelBytes;
  storedBytes += o.storedBytes;
  seconds = std::max(seconds, o.seconds);
  failures.insert(failures.end(), o.failures.begin(), o.failures.end());
}

// ---- Planning ----------------------------------------------------------------

namespace {

using Readers = std::vector<std::unique_ptr<formats::DumpReader>>;

// Opens every file of the step (header, index, views; no pixels) and
// reports every unreadable one at once.
Readers openStep(const std::vector<fs::path>& paths) {
  Readers readers;
  std::vector<std::string> errors;
  for (const fs::path& path : paths) {
    try {
      readers.push_back(std::make_unique<formats::DumpReader>(path));
    } catch (const Error& e) {
      errors.push_back(e.what());
    }
  }
  if (!errors.empty()) throw Error(fmt::format("{}", fmt::join(errors, "\n")));
  return readers;
}

std::map<std::uint32_t, View> checkStep(std::uint64_t dump, const std::vector<fs::path>& paths, const Readers& readers) {
  std::vector<StepFileFacts> facts;
  for (std::size_t i = 0; i < readers.size(); ++i)
    facts.push_back({&paths[i], &readers[i]->header(), &readers[i]->views()});
  checkWriters(dump, facts);
  std::map<std::uint32_t, View> views = mergeViews(facts);
  std::set<PartialKey> seen;
  for (std::size_t i = 0; i < readers.size(); ++i)
    for (const formats::IndexEntry& e : readers[i]->index()) {
      if (e.type != formats::RecordType::Partial) continue;
      if (!views.count(e.viewId))
        throw Error(fmt::format("{}: a partial names view {}, which no file of dump {} describes", paths[i].string(),
                                e.viewId, dump));
      checkUnique(seen, {e.viewId, e.layer, e.brickId}, paths[i]);
    }
  return views;
}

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

}  // namespace

std::vector<WorkItem> planSpan(const FinishOptions& options) {
  std::vector<std::uint64_t> steps = formats::listDumpSteps(options.dumpRoot);
  std::erase_if(steps, [&](std::uint64_t d) {
    return !options.dumps.contains(d);
  });
  std::vector<WorkItem> items;
  for (std::uint64_t dump : steps) {
    WorkItem failed;
    failed.dump = dump;
    try {
      failed.files = formats::listDumpFiles(options.dumpRoot, dump);
      if (failed.files.empty())
        throw Error(fmt::format("dump {}: no *.kiln files in {}", dump,
                                formats::dumpStepFolder(options.dumpRoot, dump).string()));
      const Readers readers = openStep(failed.files);
      const std::map<std::uint32_t, View> all = checkStep(dump, failed.files, readers);
      std::map<std::uint32_t, View> views;
      for (const auto& [id, v] : all)
        if (selected(v, options.views)) views.emplace(id, v);
      for (const std::string& w : options.views)
        if (std::none_of(all.begin(), all.end(), [&](const auto& kv) { return selected(kv.second, {w}); })) {
          std::vector<std::string> names;
          for (const auto& [id, v] : all) names.push_back(v.name);
          throw Error(fmt::format("dump {}: no view '{}'; it has {}", dump, w, fmt::join(names, ", ")));
        }
      // Per view: the layers its partials carry and their bytes on disk.
      std::map<std::uint32_t, std::set<std::uint32_t>> layers;
      std::map<std::uint32_t, std::uint64_t> bytes;
      for (const auto& reader : readers)
        for (const formats::IndexEntry& e : reader->index())
          if (e.type == formats::RecordType::Partial) layers[e.viewId].insert(e.layer), bytes[e.viewId] += e.length;
      std::vector<std::vector<std::uint32_t>> groups;
      std::set<std::uint32_t> grouped;
      if (options.assembleSpheres)
        for (const SphereGroup& g : findSphereGroups(views))
          if (layers[g.band] == layers[g.north] && layers[g.band] == layers[g.south]) {
            groups.push_back({g.band, g.north, g.south});
            grouped.insert({g.band, g.north, g.south});
          }
      for (const auto& [id, v] : views)
        if (!grouped.count(id)) groups.push_back({id});
      for (const std::vector<std::uint32_t>& group : groups) {
        WorkItem item;
        item.dump = dump;
        item.files = failed.files;
        std::uint64_t pixels = 0;
        for (std::uint32_t id : group) {
          item.views.push_back(views.at(id));
          item.storedBytes += bytes[id];
          pixels += static_cast<std::uint64_t>(views.at(id).width) * views.at(id).height;
        }
        item.layers.assign(layers[group.front()].begin(), layers[group.front()].end());
        if (item.layers.empty()) item.layers.push_back(0);
        item.cost = estimatedCost(item.storedBytes, pixels * item.layers.size());
        items.push_back(std::move(item));
      }
    } catch (const Error& e) {
      failed.problem = e.what();
      failed.cost = 1e-3;
      items.push_back(std::move(failed));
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
  std::vector<double> load(share.count, 0.0);
  std::vector<std::size_t> mine;
  for (std::size_t i : byCost) {
    const auto bin = static_cast<unsigned>(std::min_element(load.begin(), load.end()) - load.begin());
    load[bin] += items[i].cost;
    if (bin == share.index) mine.push_back(i);
  }
  std::sort(mine.begin(), mine.end());  // back to dump order
  return mine;
}

// ---- Doing the work ------------------------------------------------------------

namespace {

bool layeredItem(const WorkItem& item) { return item.layers.size() > 1 || item.layers.front() != 0; }

// Every file one finished image becomes: formats x (whole, tiles, windows).
struct Piece {
  std::string suffix;
  std::optional<PixelRect> rect;
};

std::vector<Piece> piecesOf(const FinishOptions& o, const View& view) {
  std::vector<Piece> pieces{{"", std::nullopt}};
  if (o.tilesRight * o.tilesDown > 1)
    for (const ImagePiece& t : gridTiles(view.width, view.height, o.tilesRight, o.tilesDown))
      pieces.push_back({t.suffix, t.rect});
  const Projection p = view.camera.projection;
  if (o.windowDegrees > 0 && (p == Projection::LonLat || p == Projection::Sphere))
    for (const ImagePiece& w : lonLatWindows(view, o.windowDegrees)) pieces.push_back({w.suffix, w.rect});
  return pieces;
}

// Where one piece of a finished image goes.
fs::path piecePath(const FinishOptions& o, const std::string& stem, const Piece& piece, const std::string& ext) {
  return o.outputFolder / (stem + piece.suffix + "." + ext);
}

std::vector<fs::path> outputsOfImage(const FinishOptions& o, const View& view, std::string_view dump,
                                     std::optional<std::uint32_t> layer) {
  std::vector<fs::path> paths;
  const std::string stem = outputStem(view, dump, layer);
  for (const Piece& piece : piecesOf(o, view))
    for (const std::string& ext : o.extensions) paths.push_back(piecePath(o, stem, piece, ext));
  return paths;
}

// The views an item writes: its own, and the sphere it assembles.
std::vector<View> outputViews(const FinishOptions& o, const WorkItem& item) {
  std::vector<View> views = item.views;
  if (item.views.size() == 3 && o.assembleSpheres) {
    std::map<std::uint32_t, View> byId;
    for (const View& v : item.views) byId.emplace(v.id, v);
    for (const SphereGroup& g : findSphereGroups(byId)) views.push_back(g.sphere);
  }
  return views;
}

std::vector<fs::path> outputsOf(const FinishOptions& o, const WorkItem& item, std::string_view dump) {
  std::vector<fs::path> paths;
  const bool layered = layeredItem(item);
  for (const View& v : outputViews(o, item))
    for (std::uint32_t layer : item.layers) {
      const std::vector<fs::path> p = outputsOfImage(o, v, dump, layered ? std::optional(layer) : std::nullopt);
      paths.insert(paths.end(), p.begin(), p.end());
    }
  return paths;
}

// Complete (atomic writes: present means whole) and newer than every dump file.
bool upToDate(const std::vector<fs::path>& outputs, const std::vector<fs::path>& dumps) {
  std::error_code ec;
  fs::file_time_type newestDump = fs::file_time_type::min();
  for (const fs::path& d : dumps) newestDump = std::max(newestDump, fs::last_write_time(d, ec));
  for (const fs::path& out : outputs) {
    const fs::file_time_type t = fs::last_write_time(out, ec);
    if (ec || t < newestDump) return false;
  }
  return !outputs.empty();
}

class ItemFinisher {
 public:
  ItemFinisher(const FinishOptions& o, FinishSummary& s) : o_(o), s_(s) {}

  // Composites and writes one item; `keep` collects finished images for onStep.
  void run(const WorkItem& item, const Readers& readers, std::vector<std::pair<View, RgbaImage>>* keep,
           std::vector<std::optional<std::uint32_t>>* keepLayers) {
    const bool layered = layeredItem(item);
    const std::vector<View> outViews = outputViews(o_, item);
    if (o_.bandRows > 0 && outViews.size() == 1 && !keep && !o_.outputFolder.empty()) return runInBands(item, readers);
    for (std::uint32_t layer : item.layers) {
      std::vector<RgbaImage> raw;
      for (const View& view : item.views) raw.push_back(composite(item, view, layer, readers));
      std::vector<std::pair<const View*, RgbaImage>> finished;
      for (std::size_t i = 0; i < item.views.size(); ++i) finished.push_back({&item.views[i], std::move(raw[i])});
      if (outViews.size() == 4) {
        const View& sphere = outViews[3];
        finished.push_back({&sphere, assembleSphere(item.views[0], finished[0].second, item.views[1],
                                                    finished[1].second, item.views[2], finished[2].second,
                                                    sphere.width)});
      }
      const std::optional<std::uint32_t> layerTag = layered ? std::optional(layer) : std::nullopt;
      for (auto& [view, image] : finished) {
        if (layered && o_.layersKeepAlpha) s_.nonFinitePixels += scrubForAlpha(image);
        else s_.nonFinitePixels += finishOverBackground(*view, image);
        write(*view, image, fmt::format("{:06}", item.dump), layerTag);
        if (o_.writeLatest) write(*view, image, "latest", layerTag);
        if (keep) keep->push_back({*view, std::move(image)}), keepLayers->push_back(layerTag);
      }
    }
  }

 private:
  std::vector<PartialSource> sourcesOf(const View& view, std::uint32_t layer, const Readers& readers) {
    std::vector<PartialSource> sources;
    for (const auto& reader : readers)
      for (const formats::IndexEntry& e : reader->index())
        if (e.type == formats::RecordType::Partial && e.viewId == view.id && e.layer == layer) {
          sources.push_back({reader.get(), e, reader->footprintOf(e)});
          s_.storedBytes += e.length;
        }
    return sources;
  }

  RgbaImage composite(const WorkItem& item, const View& view, std::uint32_t layer, const DumpFeed& feed,
                      PixelRect region = {}) {
    CompositeOptions options;
    options.fanIn = o_.fanIn;
    options.region = region;
    CompositeStats stats;
    RgbaImage image;
    try {
      image = compositeView(view, feed, options, &stats);
    } catch (const Error& e) {
      throw Error(fmt::format("dump {} view {} '{}'{}: {}", item.dump, view.id, view.name,
                              layeredItem(item) ? fmt::format(" layer {}", layer) : "", e.what()));
    }
    if (region.empty()) s_.partials += stats.partials;  // bands count their partials once, below
    s_.pixelBytes += stats.pixelBytes;
    return image;
  }

  RgbaImage composite(const WorkItem& item, const View& view, std::uint32_t layer, const Readers& readers) {
    return composite(item, view, layer, DumpFeed(sourcesOf(view, layer, readers), view.precision));
  }

  // A single view finished o_.bandRows rows at a time: memory is one band and
  // one partial; a partial spanning several bands is decoded for each.
  void runInBands(const WorkItem& item, const Readers& readers) {
    const View& view = item.views.front();
    const bool layered = layeredItem(item);
    const bool keepAlpha = layered && o_.layersKeepAlpha;
    formats::ImageWriteOptions writeOptions;
    writeOptions.pngBits = o_.pngBits;
    for (std::uint32_t layer : item.layers) {
      const std::optional<std::uint32_t> tag = layered ? std::optional(layer) : std::nullopt;
      std::vector<std::unique_ptr<formats::ImageRowWriter>> writers;
      std::vector<std::string> dumps{fmt::format("{:06}", item.dump)};
      if (o_.writeLatest) dumps.push_back("latest");
      for (const std::string& dump : dumps)
        for (const std::string& ext : o_.extensions)
          writers.push_back(std::make_unique<formats::ImageRowWriter>(
              piecePath(o_, outputStem(view, dump, tag), Piece{}, ext), view.width, view.height,
              keepAlpha || view.background.a < 1, writeOptions));
      const DumpFeed feed(sourcesOf(view, layer, readers), view.precision);
      s_.partials += feed.size();
      for (int y0 = 0; y0 < view.height; y0 += o_.bandRows) {
        const PixelRect band{0, y0, view.width, std::min(view.height, y0 + o_.bandRows)};
        RgbaImage rows = composite(item, view, layer, feed, band);
        if (keepAlpha) s_.nonFinitePixels += scrubForAlpha(rows);
        else s_.nonFinitePixels += finishOverBackground(view, rows);
        for (auto& w : writers) w->write(rows);
      }
      for (auto& w : writers) w->close();
      s_.imagesWritten += static_cast<int>(o_.extensions.size());
    }
  }

  void write(const View& view, const RgbaImage& image, std::string_view dump, std::optional<std::uint32_t> layer) {
    if (o_.outputFolder.empty()) return;
    formats::ImageWriteOptions writeOptions;
    writeOptions.pngBits = o_.pngBits;
    const std::string stem = outputStem(view, dump, layer);
    for (const Piece& piece : piecesOf(o_, view)) {
      const RgbaImage cropped = piece.rect ? crop(image, *piece.rect) : RgbaImage{};
      for (const std::string& ext : o_.extensions) {
        formats::writeImage(piecePath(o_, stem, piece, ext), piece.rect ? cropped : image, writeOptions);
        if (dump != "latest") ++s_.imagesWritten;
      }
    }
  }

  const FinishOptions& o_;
  FinishSummary& s_;
};

void checkOptions(const FinishOptions& o) {
  if (o.extensions.empty()) throw InvalidArgument("finish: no image format; expected png, ppm or exr");
  for (const std::string& ext : o.extensions)
    if (std::find(formats::imageExtensions().begin(), formats::imageExtensions().end(), ext) ==
        formats::imageExtensions().end())
      throw InvalidArgument(fmt::format("image format '{}' is unknown; expected one of {}", ext,
                                        fmt::join(formats::imageExtensions(), ", ")));
  if (o.pngBits != 8 && o.pngBits != 16)
    throw InvalidArgument(fmt::format("PNG depth {} bits; expected 8 or 16", o.pngBits));
  if (o.tilesRight < 1 || o.tilesDown < 1)
    throw InvalidArgument(fmt::format("tiles {}x{}; expected at least 1x1", o.tilesRight, o.tilesDown));
  if (o.windowDegrees < 0 || o.windowDegrees > 360)
    throw InvalidArgument(fmt::format("window size {} degrees; expected 0 (none) or up to 360", o.windowDegrees));
  if (o.fanIn == 1 || o.fanIn < 0)
    throw InvalidArgument(fmt::format("compositing fan-in {}; expected 0 (flat) or at least 2", o.fanIn));
  if (o.bandRows < 0) throw InvalidArgument(fmt::format("band rows {}; expected 0 (whole images) or more", o.bandRows));
  if (o.bandRows > 0 && (o.tilesRight * o.tilesDown > 1 || o.windowDegrees > 0))
    throw InvalidArgument("finish: bands write whole images only; expected no --tiles or --windows with --band-rows");
  if (o.onStep && o.share.count != 1)
    throw InvalidArgument("finish: a movie needs the whole span in one job; expected one share, not several");
}

}  // namespace

FinishSummary finishSpan(const FinishOptions& options) {
  checkOptions(options);
  const auto started = std::chrono::steady_clock::now();
  const std::vector<WorkItem> items = planSpan(options);
  FinishSummary summary;
  if (items.empty()) {
    summary.failures.push_back(fmt::format("{}: no dump steps in the span", options.dumpRoot.string()));
    return summary;
  }
  const std::vector<std::size_t> mine = itemsOfShare(items, options.share);
  summary.items = static_cast<int>(mine.size());
  const auto say = [&](const std::string& line) {
    if (options.log) options.log(line);
  };
  ItemFinisher finisher(options, summary);
  std::size_t done = 0;
  for (std::size_t k = 0; k < mine.size();) {
    // The items of one dump share its opened files.
    const std::uint64_t dump = items[mine[k]].dump;
    std::size_t end = k;
    while (end < mine.size() && items[mine[end]].dump == dump) ++end;
    Readers readers;
    bool stepFailed = false;
    std::vector<std::pair<View, RgbaImage>> kept;
    std::vector<std::optional<std::uint32_t>> keptLayers;
    for (; k < end; ++k) {
      const WorkItem& item = items[mine[k]];
      try {
        if (!item.problem.empty()) throw Error(item.problem);
        const std::vector<fs::path> outputs = outputsOf(options, item, fmt::format("{:06}", dump));
        if (!options.overwrite && !options.onStep && !options.outputFolder.empty() && upToDate(outputs, item.files)) {
          summary.itemsSkipped++;
          summary.imagesKept += static_cast<int>(outputs.size());
        } else {
          if (readers.empty()) readers = openStep(item.files);
          finisher.run(item, readers, options.onStep ? &kept : nullptr, &keptLayers);
          summary.itemsFinished++;
        }
      } catch (const Error& e) {
        stepFailed = true;
        summary.itemsFailed++;
        summary.failures.push_back(e.what());
        say(fmt::format("dump {:06}: FAILED: {}", dump, e.what()));
      }
      ++done;
      if (options.progress) options.progress(done, mine.size(), summary);
    }
    if (!stepFailed) summary.stepsFinished++;
    if (options.onStep) {
      std::vector<FinishedImage> images;
      if (!stepFailed)
        for (std::size_t i = 0; i < kept.size(); ++i) images.push_back({&kept[i].first, &kept[i].second, keptLayers[i]});
      options.onStep(dump, images);
    }
  }
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  return summary;
}

}  // namespace kiln::finish
