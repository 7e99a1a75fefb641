// SPDX-License-Identifier: Apache-2.0
// Classifiers: a reconstructed sample becomes premultiplied, step-corrected
// colour and opacity. Each owns its sampler, table and (scalar cells) empty-space blocks.
#pragma once

#include <atomic>
#include <memory>
#include <optional>
#include <utility>

#include "kiln/core/error.h"
#include "plugins/raycast/macrocells.h"
#include "plugins/raycast/opacity_table.h"
#include "plugins/raycast/preintegration.h"
#include "plugins/raycast/sampler.h"
#include "plugins/raycast/step_levels.h"

namespace kiln::render::raycast {


// Scalar cells: interpolate the value, then classify through a table
// (post-classification). 1-byte cells index their 256-entry color table;
// float cells map [valueMin, valueMax] onto 4096 samples of the transfer function.
template <class T>
class ScalarClassifier {
 public:
  // `segments` (may be null): the view is pre-integrated; blocks are then
  // empty only where the segment table is exactly zero around their range.
  // `levelTables`: the table corrected for steps of 1, 2, 4, ... lattice
  // samples, as many as `budget` allows (one without a budget).
  ScalarClassifier(const T* values, const Brick& brick, float valueMin, float valueMax,
                   std::vector<CorrectedTable> levelTables, Reconstruction mode,
                   std::shared_ptr<const PreIntegrationTable> segments = nullptr, const StepBudget& budget = {})
      : sample_(values, brick, valueMin, valueMax), table_(std::move(levelTables.front())), mode_(mode),
        valueMin_(valueMin), valueRange_(valueMax - valueMin), segments_(std::move(segments)) {
    scale_ = static_cast<float>(table_.size() - 1) / (valueMax - valueMin);
    offset_ = -valueMin * scale_;
    segmentScale_ = static_cast<float>(PreIntegrationTable::kEntries - 1) / (valueMax - valueMin);
    segmentOffset_ = -valueMin * segmentScale_;
    // Nonzero-alpha entries counted up to each index: any in [i, j] in O(1).
    const bool pre = segments_ != nullptr;
    const std::size_t entries = pre ? PreIntegrationTable::kEntries : table_.size();
    std::vector<std::uint32_t> opaque(entries + 1, 0);
    for (std::size_t i = 0; i < entries; ++i)
      opaque[i + 1] = opaque[i] + (pre ? segments_->samples()[i].a > 0 : table_.at(static_cast<float>(i)).a > 0);
    const float last = static_cast<float>(entries - 1), scale = pre ? segmentScale_ : scale_,
                offset = pre ? segmentOffset_ : offset_;
    // A step's ends are interpolated between positions: one more on each side.
    const int margin = pre ? 1 : 0;
    // Pre-integrated: each transparent position's run (MacrocellGrid::kLevelShift).
    std::vector<std::uint8_t> runOf(pre ? entries : 0, 0);
    for (std::size_t i = 0, run = 0; i < runOf.size(); ++i)
      if (opaque[i + 1] == opaque[i]) {
        if (i == 0 || opaque[i] != opaque[i - 1]) ++run;
        runOf[i] = static_cast<std::uint8_t>(run <= MacrocellGrid::kMaxRun ? run : 0);
      }
    const bool budgeted = budget.active() && levelTables.size() > 1;
    // Both would share the flags' bits above kEmpty (the renderer refuses the pair first).
    if (pre && budgeted) throw InvalidArgument("an error budget with pre-integration; expected one of them");
    std::optional<IntegrandVariation> variation;
    if (budgeted) {
      variation.emplace(table_.data(), table_.size(), budget.step);
      levels_ = static_cast<int>(levelTables.size()) - 1;
      stepTables_.assign(table_.data(), table_.data() + 4 * table_.size());
      for (std::size_t m = 1; m < levelTables.size(); ++m)
        stepTables_.insert(stepTables_.end(), levelTables[m].data(), levelTables[m].data() + 4 * levelTables[m].size());
    }
    std::atomic<std::uint64_t> overBudget{0};
    // Blocks on a face of the domain (every face of the brick where the brick
    // does not know the domain): the lattice's first sample inside lies up
    // to a step from the face, and what comes before it is never taken, at
    // any level; over the budget when that sliver alone may be.
    const auto alloc = brick.allocatedSize();
    const auto onDomainFace = [&](const std::int64_t (&block)[3]) {
      for (int a = 0; a < 3; ++a) {
        const std::int64_t lastBlock = (alloc[static_cast<std::size_t>(a)] - 2) / MacrocellGrid::kSize;
        const bool known = brick.domainCells[static_cast<std::size_t>(a)] > 0 && brick.amrFactor == 1;
        const bool low = !known || brick.cellOrigin[static_cast<std::size_t>(a)] == 0;
        const bool high = !known || brick.cellOrigin[static_cast<std::size_t>(a)] + brick.size[static_cast<std::size_t>(a)] >=
                                        brick.domainCells[static_cast<std::size_t>(a)];
        if ((low && block[a] == 0) || (high && block[a] >= lastBlock)) return true;
      }
      return false;
    };
    macrocells_.emplace(values, alloc, [&](float lo, float hi, const std::int64_t (&block)[3]) {
      const float a = std::clamp(lo * scale + offset, 0.0f, last), b = std::clamp(hi * scale + offset, 0.0f, last);
      const auto i = static_cast<std::size_t>(std::max(0.0f, std::floor(a) - static_cast<float>(margin)));
      const auto j = static_cast<std::size_t>(std::min(last, std::ceil(b) + static_cast<float>(margin)));
      const bool empty = opaque[j + 1] == opaque[i];
      int level = 0;
      if (budgeted) {
        bool over = false;
        const float pa = position(lo), pb = position(hi);
        level = empty ? levels_ : std::min(levels_, budgetLevel(budget, variation->over(pa, pb), over));
        if (!empty && onDomainFace(block) && budget.step * variation->largest(pa, pb) > budget.maxError) over = true;
        if (over) overBudget.fetch_add(1, std::memory_order_relaxed);
      }
      if (pre && empty) return static_cast<std::uint8_t>(MacrocellGrid::kEmpty | runOf[i] << MacrocellGrid::kLevelShift);
      return static_cast<std::uint8_t>((empty ? MacrocellGrid::kEmpty : 0) | (level << MacrocellGrid::kLevelShift));
    });
    if (budgeted) macrocells_->lowerLevelsToNeighbours();
    macrocells_->findLeaps(pre ? MacrocellGrid::Leaping::SameNumberedRun : MacrocellGrid::Leaping::AnyEmpty);
    blocksOverBudget_ = overBudget.load();
  }
  // Budgeted views: the tables of every step level back to back (level m's
  // entry i at (m * table().size() + i) * 4), and how many levels above 0.
  const float* stepTables() const { return stepTables_.empty() ? nullptr : stepTables_.data(); }
  int stepLevels() const { return levels_; }
  std::uint64_t blocksOverBudget() const { return blocksOverBudget_; }
  PremultipliedRgba classifyAtLevel(float v, int level) const {
    const float* e = stepTables_.data() +
                     4 * (static_cast<std::size_t>(level) * table_.size() + static_cast<std::size_t>(position(v) + 0.5f));
    return {e[0], e[1], e[2], e[3]};
  }
  // A cubic B-spline reads a cell beyond the blocks' value ranges: no skipping.
  const MacrocellGrid* macrocells() const { return mode_ == Reconstruction::CubicBSpline ? nullptr : &*macrocells_; }
  const CorrectedTable& table() const { return table_; }
  Reconstruction mode() const { return mode_; }
  // The reconstructed value (NaN where data is missing), and its place in the range.
  float value(const float (&u)[3]) const {
    float v[1];
    if (mode_ == Reconstruction::Trilinear) sample_(u, v);
    else sample_.reconstruct(mode_, u, v);
    return v[0];
  }
  float normalized(float v) const { return std::clamp((v - valueMin_) / valueRange_, 0.0f, 1.0f); }
  // A value's place in the point-sampled table, and its entry there.
  float position(float v) const { return std::clamp(v * scale_ + offset_, 0.0f, static_cast<float>(table_.size() - 1)); }
  PremultipliedRgba classify(float v) const { return table_.at(position(v)); }
  float scale() const { return scale_; }
  float offset() const { return offset_; }
  // Pre-integration (null: point sampling): a value's position in the
  // segment table, and the step from one position to another.
  const PreIntegrationTable* segments() const { return segments_.get(); }
  float segmentScale() const { return segmentScale_; }
  float segmentOffset() const { return segmentOffset_; }
  float segmentPosition(float v) const {
    return std::clamp(v * segmentScale_ + segmentOffset_, 0.0f, static_cast<float>(PreIntegrationTable::kEntries - 1));
  }
  PremultipliedRgba segment(float front, float back) const { return segments_->at(front, back); }
  const TrilinearSampler<T, 1>& sampler() const { return sample_; }
  // False when the sample is missing data (NaN): it is skipped.
  bool operator()(const float (&u)[3], PremultipliedRgba& out) const {
    const float v = value(u);
    if (std::isnan(v)) return false;
    out = classify(v);
    return true;
  }

 private:
  TrilinearSampler<T, 1> sample_;
  CorrectedTable table_;
  Reconstruction mode_;
  float valueMin_, valueRange_;
  float scale_, offset_;
  std::shared_ptr<const PreIntegrationTable> segments_;
  float segmentScale_ = 1, segmentOffset_ = 0;
  std::vector<float> stepTables_;
  int levels_ = 0;
  std::uint64_t blocksOverBudget_ = 0;
  std::optional<MacrocellGrid> macrocells_;
};

// RGB and RGBA byte cells: interpolate the straight colour, correct alpha
// through a 256-entry table refined 8x (the interpolated alpha falls between
// byte levels).
template <int Channels>
class ColorClassifier {
 public:
  ColorClassifier(const std::uint8_t* values, const Brick& brick, float opacity, double exponent, Reconstruction mode)
      : sample_(values, brick, 0.0f, 255.0f), mode_(mode) {
    CorrectedTable levels;
    for (int i = 0; i < 256; ++i)
      levels.add({1, 1, 1, Channels == 4 ? static_cast<float>(i) / 255.0f : opacity}, exponent);
    alpha_ = levels.refined(kRefine);
  }
  const TrilinearSampler<std::uint8_t, Channels>& sampler() const { return sample_; }
  const MacrocellGrid* macrocells() const { return nullptr; }
  bool operator()(const float (&u)[3], PremultipliedRgba& out) const {
    float v[Channels];
    sample_.reconstruct(mode_, u, v);
    const float a = alpha_.at(Channels == 4 ? v[3] * kRefine : 0.0f).a;
    const float k = a / 255.0f;
    out = {k * v[0], k * v[1], k * v[2], a};
    return true;
  }

 private:
  static constexpr int kRefine = 8;
  TrilinearSampler<std::uint8_t, Channels> sample_;
  Reconstruction mode_;
  CorrectedTable alpha_;
};

// Front-to-back "over" of one sample into a ray, in two regimes so neither

}  // namespace kiln::render::raycast
