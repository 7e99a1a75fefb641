// SPDX-License-Identifier: Apache-2.0
// Shell-sequence exploration files: for a span of dumps and one shell view,
// every shell's finished RGBA layer (premultiplied), with the radii, the
// variable, the dump numbers and the view record, in one self-describing,
// chunked and compressed HDF5 file that h5py or h5dump read without kiln.
// Layout in formats/exploration/EXPLORATION_FORMAT.md.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "kiln/core/partial_plane.h"
#include "kiln/core/view.h"

namespace kiln {
class AtomicFile;
}

namespace kiln::formats {

// Which way the layers lie along the rays. Inside-out (the eye inside the
// innermost shell) crosses every shell once, in index order: range
// composites are exact. Outside-in crosses outer shells twice (in front of
// and behind the centre); layers are composited outermost first, as Srend's
// sequences are, which is exact only where a ray meets each shell once.
enum class LayerOrder : std::uint8_t { InsideOut = 0, OutsideIn = 1 };

struct ExplorationInfo {
  View view;              // the shell view (its record, decoded)
  std::string variable;   // what the shells show
  PixelPrecision precision = PixelPrecision::F16;  // of the stored layers
  LayerOrder order = LayerOrder::InsideOut;
  std::vector<std::uint64_t> dumps;  // ascending
  int width() const { return view.width; }
  int height() const { return view.height; }
  int layers() const { return layerCount(view); }
};

// The order the view's eye implies.
LayerOrder layerOrderOf(const View& view);

// One dump's layers (shell 0 innermost first), premultiplied, view-sized.
struct ExplorationStep {
  std::uint64_t dump = 0;
  std::vector<RgbaImage> layers;
};

// Writes a new file, or appends dumps to an existing one, atomically: the
// new content goes to a temporary copy (of the existing file, when
// appending) that replaces the file only at commit(), so an interrupted
// write or append leaves the earlier file intact. Throws InvalidArgument
// when the view, variable or precision differ from the file's, or a dump is
// already present or out of order; IoError naming the path.
class ExplorationWriter {
 public:
  ExplorationWriter(const std::filesystem::path& path, const ExplorationInfo& info, bool append);
  ~ExplorationWriter();  // without commit(): the temporary file is removed
  ExplorationWriter(const ExplorationWriter&) = delete;
  ExplorationWriter& operator=(const ExplorationWriter&) = delete;
  // A whole step (every layer), or one layer at a time: beginStep, the
  // layers as they are finished (one image held, not all), endStep; a layer
  // never added stays transparent. abandonStep drops an unfinished step.
  void add(const ExplorationStep& step);
  void beginStep(std::uint64_t dump);
  void addLayer(std::uint32_t layer, const RgbaImage& image);
  void endStep();
  void abandonStep();
  void commit();
  std::size_t dumpsAdded() const { return added_; }
  const ExplorationInfo& info() const { return info_; }

 private:
  std::filesystem::path path_;
  std::unique_ptr<AtomicFile> output_;  // written in its temporary, published by commit()
  std::filesystem::path temporary_;
  ExplorationInfo info_;
  std::vector<std::uint64_t> present_;
  std::int64_t file_ = -1;
  std::size_t added_ = 0;
  struct OpenStep {
    std::uint64_t dump;
    unsigned long long index;  // its slot in /dumps and /layers
  };
  std::optional<OpenStep> step_;
};

void writeExploration(const std::filesystem::path& path, const ExplorationInfo& info,
                      const std::vector<ExplorationStep>& steps, bool append);

class ExplorationReader {
 public:
  // Throws FormatError naming the file when it is not an exploration file
  // (not HDF5, truncated, or missing a dataset).
  explicit ExplorationReader(const std::filesystem::path& path);
  ~ExplorationReader();
  ExplorationReader(const ExplorationReader&) = delete;
  ExplorationReader& operator=(const ExplorationReader&) = delete;

  const ExplorationInfo& info() const { return info_; }
  const std::filesystem::path& path() const { return path_; }
  // Index of a dump number in info().dumps; throws InvalidArgument listing them.
  std::size_t dumpIndex(std::uint64_t dump) const;
  RgbaImage readLayer(std::size_t dumpIndex, int layer) const;
  std::vector<RgbaImage> readLayers(std::size_t dumpIndex) const;

 private:
  std::filesystem::path path_;
  ExplorationInfo info_;
  std::int64_t file_ = -1;
};

}  // namespace kiln::formats
