// SPDX-License-Identifier: Apache-2.0
// The grids a solver hands over beyond uniform cell-centred floats: values
// at nodes, stretched (rectilinear) axes, double cells. Each is checked
// against an analytic equivalent (trilinear reconstruction is exact for a
// field linear along an axis, so two grids of one such field give one
// image) and for partition invariance against one brick.
#include "kiln_test.h"

#include <functional>

#include <fmt/format.h>

#include "kiln/core/error.h"
#include "kiln/finish/composite.h"
#include "kiln/render/renderer.h"

namespace kiln::render {
namespace {

using Field = std::function<double(Vec3)>;
using kiln::testing::maxDifference;

// A global grid: per axis the positions of the cell faces (cell-centred:
// cells + 1 values) or of the nodes (node-centred), and which axes are
// handed over as stretched (the others must be uniform).
struct Grid {
  Centering centering = Centering::Cell;
  std::array<std::vector<double>, 3> positions;
  std::array<bool, 3> stretched{false, false, false};

  std::int64_t count(int a) const {  // values along axis a
    return static_cast<std::int64_t>(positions[static_cast<std::size_t>(a)].size()) - (centering == Centering::Cell ? 1 : 0);
  }
  // Position of face or node i, extrapolated with the edge spacing beyond the ends.
  double at(int a, std::int64_t i) const {
    const auto& p = positions[static_cast<std::size_t>(a)];
    const auto n = static_cast<std::int64_t>(p.size());
    if (i < 0) return p[0] + static_cast<double>(i) * (p[1] - p[0]);
    if (i >= n) return p[static_cast<std::size_t>(n - 1)] + static_cast<double>(i - n + 1) * (p[static_cast<std::size_t>(n - 1)] - p[static_cast<std::size_t>(n - 2)]);
    return p[static_cast<std::size_t>(i)];
  }
  // Where value i sits (index clamped into the grid, as a solver's edge ghosts are).
  double valueAt(int a, std::int64_t i) const {
    i = std::clamp<std::int64_t>(i, 0, count(a) - 1);
    return centering == Centering::Node ? at(a, i) : 0.5 * (at(a, i) + at(a, i + 1));
  }
};

std::vector<double> uniform(double lo, double hi, int intervals) {
  std::vector<double> p;
  for (int i = 0; i <= intervals; ++i) p.push_back(lo + (hi - lo) * i / intervals);
  return p;
}

// Geometric spacing from lo to hi, each interval `ratio` times the last.
std::vector<double> stretchedAxis(double lo, double hi, int intervals, double ratio) {
  std::vector<double> widths;
  double total = 0;
  for (int i = 0; i < intervals; ++i) widths.push_back(std::pow(ratio, i)), total += widths.back();
  std::vector<double> p{lo};
  for (double w : widths) p.push_back(p.back() + (hi - lo) * w / total);
  p.back() = hi;
  return p;
}

// One brick of a grid: owned values [origin, origin + size), `ghosts` layers.
struct GridBrick {
  std::vector<float> floats;
  std::vector<double> doubles;
  std::array<std::vector<double>, 3> coordinates;
  Brick brick;
};

GridBrick makeBrick(const Grid& g, const Field& field, std::array<std::int64_t, 3> origin, std::array<int, 3> size,
                    int ghosts, std::uint32_t id, const TransferFunction* transfer, double lo = 0, double hi = 1,
                    bool asDoubles = false) {
  GridBrick b;
  Brick& brick = b.brick;
  brick.id = id;
  brick.size = size;
  brick.ghostWidth = ghosts;
  brick.cellOrigin = origin;
  brick.centering = g.centering;
  for (int a = 0; a < 3; ++a) {
    brick.domainCells[a] = g.count(a);
    // Uniform axes: the frame puts value i at at(a, i) (nodes) or faces at at(a, i).
    brick.grid.origin[a] = g.at(a, 0);
    brick.grid.cellSize[a] = g.at(a, 1) - g.at(a, 0);
    if (!g.stretched[static_cast<std::size_t>(a)]) continue;
    auto& c = b.coordinates[static_cast<std::size_t>(a)];
    const std::int64_t n = size[a] + 2 * ghosts + (g.centering == Centering::Cell ? 1 : 0);
    for (std::int64_t j = 0; j < n; ++j) c.push_back(g.at(a, origin[a] - ghosts + j));
    brick.coordinates[a] = c.data();
  }
  const auto alloc = brick.allocatedSize();
  for (std::int64_t z = 0; z < alloc[2]; ++z)
    for (std::int64_t y = 0; y < alloc[1]; ++y)
      for (std::int64_t x = 0; x < alloc[0]; ++x) {
        const std::int64_t i[3] = {origin[0] - ghosts + x, origin[1] - ghosts + y, origin[2] - ghosts + z};
        const double v = field({g.valueAt(0, i[0]), g.valueAt(1, i[1]), g.valueAt(2, i[2])});
        b.doubles.push_back(v);
        b.floats.push_back(static_cast<float>(v));
      }
  if (asDoubles)
    brick.cells = Float64Cells{b.doubles.data(), lo, hi, transfer};
  else
    brick.cells = Float32Cells{b.floats.data(), static_cast<float>(lo), static_cast<float>(hi), transfer};
  return b;
}

const TransferFunction& transfer() {
  static const TransferFunction t({{0, 0.1f, 0.2f, 0.9f}, {0.5f, 0.9f, 0.8f, 0.2f}, {1, 1, 0.3f, 0.1f}},
                                  {{0, 0.02f}, {0.5f, 0.35f}, {1, 0.8f}});
  return t;
}

View obliqueView(Box3 clip = Box3::everything()) {
  View v;
  v.camera.eye = {1.9, -1.3, 1.6};
  v.camera.lookAt = {0.5, 0.5, 0.5};
  v.camera.verticalFovDegrees = 40;
  v.width = 40;
  v.height = 36;
  v.step = 0.02;
  v.opacityUnitLength = 0.04;
  v.clipBox = clip;
  v.background = {0, 0, 0, 0};
  return v;
}

// Every brick of the cuts (per axis, value indices), composited.
RgbaImage renderCuts(const Grid& g, const Field& field, const View& view,
                     const std::array<std::vector<std::int64_t>, 3>& cuts, int ghosts, std::string* kernel = nullptr) {
  const auto renderer = createRenderer("raycast");
  std::vector<PartialPlane> partials;
  std::uint32_t id = 0;
  for (std::size_t k = 0; k + 1 < cuts[2].size(); ++k)
    for (std::size_t j = 0; j + 1 < cuts[1].size(); ++j)
      for (std::size_t i = 0; i + 1 < cuts[0].size(); ++i) {
        const std::array<std::int64_t, 3> o{cuts[0][i], cuts[1][j], cuts[2][k]};
        const std::array<int, 3> s{static_cast<int>(cuts[0][i + 1] - o[0]), static_cast<int>(cuts[1][j + 1] - o[1]),
                                   static_cast<int>(cuts[2][k + 1] - o[2])};
        const GridBrick b = makeBrick(g, field, o, s, ghosts, id++, &transfer());
        RenderStats stats;
        partials.push_back(renderer->render(*renderer->prepare(b.brick, view), 0, {1, &stats}));
        if (kernel) *kernel = stats.kernel;
      }
  return finish::compositeView(view, finish::MemoryFeed(partials));
}

std::array<std::vector<std::int64_t>, 3> wholeGrid(const Grid& g) {
  return {std::vector<std::int64_t>{0, g.count(0)}, {0, g.count(1)}, {0, g.count(2)}};
}

float maxAlpha(const RgbaImage& image) {
  float a = 0;
  for (const PremultipliedRgba& p : image.pixels) a = std::max(a, p.a);
  return a;
}

const Field kLinear = [](Vec3 p) { return 0.15 + 0.7 * (p.x + p.y + p.z) / 3; };
const Field kSmooth = [](Vec3 p) {
  const Vec3 d = p - Vec3{0.45, 0.55, 0.5};
  return std::exp(-6 * dot(d, d)) + 0.2 * std::sin(5 * p.x) * std::cos(4 * p.z);
};

TEST(NodeCentredGrid, MatchesACellCentredGridOfTheSameLinearField) {
  // 13 nodes at i/12 and 12 cells with centres at (i + 1/2)/12 reconstruct
  // the same linear field inside the cells' centres; a node brick read as
  // cells (half a cell off) would not.
  Grid nodes{Centering::Node, {uniform(0, 1, 12), uniform(0, 1, 12), uniform(0, 1, 12)}};
  Grid cells{Centering::Cell, {uniform(0, 1, 12), uniform(0, 1, 12), uniform(0, 1, 12)}};
  const View view = obliqueView({{0.1, 0.1, 0.1}, {0.9, 0.9, 0.9}});
  const RgbaImage fromNodes = renderCuts(nodes, kLinear, view, wholeGrid(nodes), 1);
  const RgbaImage fromCells = renderCuts(cells, kLinear, view, wholeGrid(cells), 1);
  EXPECT_GT(maxAlpha(fromNodes), 0.3f);
  EXPECT_LE(maxDifference(fromNodes, fromCells), 2e-3f);
}

TEST(NodeCentredGrid, UnevenSplitsMatchOneBrick) {
  Grid g{Centering::Node, {uniform(0, 1, 20), uniform(0, 1, 16), uniform(0, 1, 18)}};
  const View view = obliqueView();
  const RgbaImage one = renderCuts(g, kSmooth, view, wholeGrid(g), 1);
  const RgbaImage split = renderCuts(g, kSmooth, view, {std::vector<std::int64_t>{0, 7, 8, 21}, {0, 9, 17}, {0, 5, 12, 19}}, 1);
  EXPECT_GT(maxAlpha(one), 0.3f);
  EXPECT_LE(maxDifference(one, split), 1.0f / 255);
}

TEST(NodeCentredGrid, TheBoxStopsAtTheDomainsLastNode) {
  Grid g{Centering::Node, {uniform(0, 1, 4), uniform(0, 1, 4), uniform(0, 1, 4)}};
  const GridBrick last = makeBrick(g, kLinear, {3, 0, 0}, {2, 5, 5}, 0, 0, &transfer());
  EXPECT_EQ(last.brick.worldBox().lo.x, 0.75);
  EXPECT_EQ(last.brick.worldBox().hi.x, 1.0);  // node 4, not node 5
  EXPECT_EQ(last.brick.worldBox().hi.y, 1.0);
}

TEST(StretchedGrid, MatchesAUniformGridOnAFieldLinearAlongTheStretchedAxis) {
  // z stretched 1.25x per cell (a vertical level set); the field is
  // smooth in x, y and linear in z, so a uniform z gives the same image
  // between the first and last cell centres.
  const Field field = [](Vec3 p) { return 0.1 + 0.4 * std::exp(-8 * ((p.x - 0.5) * (p.x - 0.5) + (p.y - 0.4) * (p.y - 0.4))) + 0.45 * p.z; };
  Grid stretched{Centering::Cell, {uniform(0, 1, 12), uniform(0, 1, 12), stretchedAxis(0, 1, 10, 1.25)}};
  stretched.stretched = {false, false, true};
  Grid even{Centering::Cell, {uniform(0, 1, 12), uniform(0, 1, 12), uniform(0, 1, 23)}};
  const double zLo = std::max(stretched.valueAt(2, 0), even.valueAt(2, 0));
  const double zHi = std::min(stretched.valueAt(2, 9), even.valueAt(2, 22));
  const View view = obliqueView({{-1, -1, zLo}, {2, 2, zHi}});
  std::string kernel;
  const RgbaImage a = renderCuts(stretched, field, view, wholeGrid(stretched), 1, &kernel);
  const RgbaImage b = renderCuts(even, field, view, wholeGrid(even), 1);
  EXPECT_EQ(kernel, "scalar stretched");
  EXPECT_GT(maxAlpha(a), 0.3f);
  EXPECT_LE(maxDifference(a, b), 2e-3f);
}

class StretchedSplits : public ::testing::TestWithParam<Centering> {};

TEST_P(StretchedSplits, UnevenSplitsMatchOneBrick) {
  // Stretched in x and z, bricks of very different spacing; every brick
  // samples the same world-space lattice, so the split does not show.
  Grid g{GetParam(), {stretchedAxis(0, 1, 18, 1.12), uniform(0, 1, 14), stretchedAxis(0, 1, 16, 0.88)}};
  g.stretched = {true, false, true};
  const View view = obliqueView();
  const RgbaImage one = renderCuts(g, kSmooth, view, wholeGrid(g), 1);
  const std::int64_t nx = g.count(0), ny = g.count(1), nz = g.count(2);
  const RgbaImage split = renderCuts(g, kSmooth, view, {std::vector<std::int64_t>{0, 5, 6, nx}, {0, 8, ny}, {0, 3, 11, nz}}, 1);
  EXPECT_GT(maxAlpha(one), 0.3f);
  EXPECT_LE(maxDifference(one, split), 1.0f / 255);
}

std::string centeringName(const ::testing::TestParamInfo<Centering>& param) {
  return param.param == Centering::Cell ? "Cells" : "Nodes";
}

INSTANTIATE_TEST_SUITE_P(Centerings, StretchedSplits, ::testing::Values(Centering::Cell, Centering::Node), centeringName);

TEST(DoubleCells, RenderAsTheirFloatValuesOverTheirRange) {
  // Pressures around 101325 Pa varying by 100: float32 alone holds them to
  // ~0.008 Pa, the normalized conversion to the range's precision.
  Grid g{Centering::Cell, {uniform(0, 1, 12), uniform(0, 1, 12), uniform(0, 1, 12)}};
  const Field pressure = [](Vec3 p) { return 101325.0 + 100.0 * kSmooth(p); };
  const Field normalized = [&](Vec3 p) { return (pressure(p) - 101325.0) / 100.0; };
  const View view = obliqueView();
  const auto renderer = createRenderer("raycast");
  const GridBrick d = makeBrick(g, pressure, {0, 0, 0}, {12, 12, 12}, 1, 0, &transfer(), 101325.0, 101425.0, true);
  const GridBrick f = makeBrick(g, normalized, {0, 0, 0}, {12, 12, 12}, 1, 0, &transfer());
  RenderStats stats;
  const PartialPlane fromDoubles = renderer->render(*renderer->prepare(d.brick, view), 0, {1, &stats});
  const PartialPlane fromFloats = renderer->render(f.brick, view);
  EXPECT_NE(stats.kernel.find("packets"), std::string::npos) << stats.kernel;
  ASSERT_EQ(fromDoubles.pixels.size(), fromFloats.pixels.size());
  float worst = 0, alpha = 0;
  for (std::size_t i = 0; i < fromFloats.pixels.size(); ++i) {
    const PremultipliedRgba &p = fromDoubles.pixels[i], &q = fromFloats.pixels[i];
    worst = std::max({worst, std::abs(p.r - q.r), std::abs(p.g - q.g), std::abs(p.b - q.b), std::abs(p.a - q.a)});
    alpha = std::max(alpha, q.a);
  }
  EXPECT_GT(alpha, 0.3f);
  EXPECT_LE(worst, 1e-5f);
}

TEST(GridValidation, NamesWhatIsWrong) {
  Grid g{Centering::Node, {uniform(0, 1, 8), uniform(0, 1, 8), uniform(0, 1, 8)}};
  const auto renderer = createRenderer("raycast");
  const View view = obliqueView();
  GridBrick b = makeBrick(g, kLinear, {0, 0, 0}, {4, 9, 9}, 0, 3, &transfer());
  KILN_EXPECT_THROW_WITH(renderer->prepare(b.brick, view), InvalidArgument, ::testing::HasSubstr("brick 3"),
                         ::testing::HasSubstr("node-centred without ghosts"), ::testing::HasSubstr("axis 0"));
  b.brick.domainCells = {0, 0, 0};
  KILN_EXPECT_THROW_WITH(renderer->prepare(b.brick, view), InvalidArgument,
                         ::testing::HasSubstr("expected the grid's node count"));
  Grid s{Centering::Cell, {uniform(0, 1, 8), uniform(0, 1, 8), uniform(0, 1, 8)}};
  s.stretched = {false, false, true};
  GridBrick c = makeBrick(s, kLinear, {0, 0, 0}, {8, 8, 8}, 1, 4, &transfer());
  c.coordinates[2][5] = c.coordinates[2][4];
  KILN_EXPECT_THROW_WITH(renderer->prepare(c.brick, view), InvalidArgument, ::testing::HasSubstr("axis 2 coordinate 5"),
                         ::testing::HasSubstr("ascending"));
}

}  // namespace
}  // namespace kiln::render
