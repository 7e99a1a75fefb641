// SPDX-License-Identifier: Apache-2.0
// Compositing trees: every fan-in gives the flat composite, bit for bit on
// dyadic pixels and within the stated reassociation bound on arbitrary ones.
// Also: streaming from dumps equals compositing in memory; region compositing
// equals a crop of the whole.
#include "kiln_test.h"

#include <random>

#include "kiln/core/camera_rays.h"
#include "kiln/core/error.h"
#include "kiln/core/output_names.h"
#include "kiln/finish/composite.h"
#include "kiln/finish/tiles.h"
#include "kiln/formats/dump.h"

namespace kiln::finish {
namespace {

using kiln::testing::maxDifference;
using kiln::testing::TempFolder;

// A 4x4x2 grid of bricks (4x2x2 when dyadic) seen from outside, each with a
// random rectangle of random premultiplied pixels. Dyadic pixels have alpha
// 0, 1/2 or 1 and colour 0, a/2 or a: with at most 16 layers every
// intermediate value is exact in float, so any grouping is bit-identical.
std::vector<PartialPlane> randomPartials(std::mt19937& rng, const View& view, bool dyadic) {
  std::uniform_real_distribution<float> unit(0, 1);
  const CameraRays rays(view);
  std::vector<PartialPlane> partials;
  for (int k = 0; k < 2; ++k)
    for (int j = 0; j < (dyadic ? 2 : 4); ++j)
      for (int i = 0; i < 4; ++i) {
        PartialPlane p;
        p.brickId = static_cast<std::uint32_t>(partials.size());
        p.brickBox = {{i * 1.0, j * 1.0, k * 1.0}, {i + 1.0, j + 1.0, k + 1.0}};
        p.rect = rays.screenRect(p.brickBox);
        // Only pixels whose rays cross the brick get colour, as a renderer gives.
        for (int y = p.rect.y0; y < p.rect.y1; ++y)
          for (int x = p.rect.x0; x < p.rect.x1; ++x) {
            double t0, t1;
            const bool hit = intersect(rays.throughPixel(x, y), p.brickBox, t0, t1) && t1 - t0 > 1e-9;
            const float a = !hit ? 0.0f : dyadic ? std::floor(unit(rng) * 3) / 2 : unit(rng);
            const auto c = [&] { return dyadic ? a * std::floor(unit(rng) * 3) / 2 : unit(rng) * a; };
            p.pixels.push_back({c(), c(), c(), a});
          }
        partials.push_back(std::move(p));
      }
  return partials;
}

View gridView() {
  View v;
  v.camera.eye = {-3.1, -2.3, 5.7};
  v.camera.lookAt = {2, 2, 1};
  v.width = 64;
  v.height = 48;
  return v;
}

TEST(CompositeTree, EveryFanInGivesTheFlatResultBitForBitOnDyadicPixels) {
  std::mt19937 rng(7);
  const View view = gridView();
  const std::vector<PartialPlane> partials = randomPartials(rng, view, true);
  const RgbaImage flat = compositeView(view, MemoryFeed(partials));
  for (int fanIn : {2, 3, 4, 5, 8, 32}) {
    CompositeOptions o;
    o.fanIn = fanIn;
    CompositeStats stats;
    const RgbaImage tree = compositeView(view, MemoryFeed(partials), o, &stats);
    EXPECT_EQ(maxDifference(tree, flat), 0.0f) << "fan-in " << fanIn;
    EXPECT_EQ(stats.partials, partials.size());
    if (static_cast<std::size_t>(fanIn) < partials.size()) {
      EXPECT_GT(stats.peakBufferBytes, 0u);
    }
  }
}

TEST(CompositeTree, ArbitraryPixelsStayWithinTheReassociationBound) {
  // Each "over" rounds a few times; n partials reassociated differ by at most
  // about n * 4 float epsilons of the pixel's scale (docs/VISIBILITY_ORDER.md).
  std::mt19937 rng(11);
  const View view = gridView();
  const std::vector<PartialPlane> partials = randomPartials(rng, view, false);
  const RgbaImage flat = compositeView(view, MemoryFeed(partials));
  const float bound = static_cast<float>(partials.size()) * 4 * std::numeric_limits<float>::epsilon();
  for (int fanIn : {2, 3, 7, 16}) {
    CompositeOptions o;
    o.fanIn = fanIn;
    EXPECT_LE(maxDifference(compositeView(view, MemoryFeed(partials), o), flat), bound) << "fan-in " << fanIn;
  }
}

TEST(CompositeTree, RegionCompositingEqualsACropOfTheWhole) {
  std::mt19937 rng(3);
  const View view = gridView();
  const std::vector<PartialPlane> partials = randomPartials(rng, view, false);
  const RgbaImage whole = compositeView(view, MemoryFeed(partials));
  for (const ImagePiece& tile : gridTiles(view.width, view.height, 3, 2)) {
    CompositeOptions o;
    o.region = tile.rect;
    EXPECT_EQ(maxDifference(compositeView(view, MemoryFeed(partials), o), crop(whole, tile.rect)), 0.0f) << tile.suffix;
  }
}

TEST(CompositeTree, StreamingFromADumpEqualsCompositingInMemory) {
  std::mt19937 rng(5);
  View view = gridView();
  view.precision = PixelPrecision::F32;
  std::vector<PartialPlane> partials = randomPartials(rng, view, false);
  formats::DumpContents contents;
  contents.views = {view};
  contents.partials = partials;
  TempFolder tmp;
  const std::filesystem::path file = tmp.path() / "step.kiln";
  formats::writeDumpFile(file, contents);
  const formats::DumpReader reader(file);
  std::vector<PartialSource> sources;
  for (const formats::IndexEntry& e : reader.index())
    if (e.type == formats::RecordType::Partial) sources.push_back({&reader, e, reader.footprintOf(e)});
  ASSERT_EQ(sources.size(), partials.size());
  EXPECT_EQ(sources[3].footprint.rect, partials[3].rect);
  EXPECT_EQ(sources[3].footprint.brickBox, partials[3].brickBox);
  CompositeStats stats;
  const RgbaImage streamed = compositeView(view, DumpFeed(sources, view.precision), {}, &stats);
  EXPECT_EQ(maxDifference(streamed, compositeView(view, MemoryFeed(partials))), 0.0f);
  std::uint64_t expectedBytes = 0;
  for (const PartialPlane& p : partials) expectedBytes += static_cast<std::uint64_t>(p.rect.area()) * 16;
  EXPECT_EQ(stats.pixelBytes, expectedBytes);
}

// The feed composites each partial a decoded tile at a time straight into
// the target (or a composer of the tree, or a band of rows): the same
// pixels as the whole partials decoded first, for f16 as for f32.
TEST(CompositeTree, TileByTileFromADumpEqualsWholePartialsInEveryShape) {
  std::mt19937 rng(9);
  for (PixelPrecision precision : {PixelPrecision::F32, PixelPrecision::F16}) {
    View view = gridView();
    view.precision = precision;
    formats::DumpContents contents;
    contents.views = {view};
    contents.partials = randomPartials(rng, view, false);
    TempFolder tmp;
    const std::filesystem::path file = tmp.path() / "step.kiln";
    formats::writeDumpFile(file, contents);
    const formats::DumpReader reader(file);
    std::vector<PartialSource> sources;
    std::vector<PartialPlane> decoded;
    for (const formats::IndexEntry& e : reader.index())
      if (e.type == formats::RecordType::Partial)
        sources.push_back({&reader, e, reader.footprintOf(e)}), decoded.push_back(reader.readPartial(e));
    CompositeOptions band;
    band.region = {3, view.height / 3, view.width - 5, view.height / 2};
    CompositeOptions tree;
    tree.fanIn = 3;
    for (const CompositeOptions& o : {CompositeOptions{}, band, tree})
      EXPECT_EQ(maxDifference(compositeView(view, DumpFeed(sources, precision), o), compositeView(view, MemoryFeed(decoded), o)),
                0.0f) << toString(precision) << " region " << toString(o.region) << " fan-in " << o.fanIn;
  }
}

TEST(Tiles, GridTilesCoverTheImageExactlyOnce) {
  const std::vector<ImagePiece> tiles = gridTiles(101, 37, 4, 3);
  ASSERT_EQ(tiles.size(), 12u);
  std::vector<int> covered(101 * 37, 0);
  for (const ImagePiece& t : tiles)
    for (int y = t.rect.y0; y < t.rect.y1; ++y)
      for (int x = t.rect.x0; x < t.rect.x1; ++x) covered[static_cast<std::size_t>(y) * 101 + x]++;
  EXPECT_TRUE(std::all_of(covered.begin(), covered.end(), [](int c) { return c == 1; }));
  EXPECT_EQ(tiles[5].suffix, ".tile1x1");
  KILN_EXPECT_THROW_WITH(gridTiles(10, 10, 0, 1), InvalidArgument, ::testing::HasSubstr("tiles 0x1"));
}

TEST(Tiles, LonLatWindowsAreDegreeSquaresFromTheDateLine) {
  View band;
  band.camera.projection = Projection::LonLat;
  band.width = 720;  // 2 pixels per degree
  band.height = 180;
  const std::vector<ImagePiece> w = lonLatWindows(band, 35);
  ASSERT_EQ(w.size(), 11u * 3u);  // 360/35 -> 11 columns (the last 10 degrees), 90/35 -> 3 rows
  EXPECT_EQ(w[0].suffix, ".lon-180.lat+45");
  EXPECT_EQ(w[0].rect, (PixelRect{0, 0, 70, 70}));
  EXPECT_EQ(w[10].rect, (PixelRect{700, 0, 720, 70}));
  EXPECT_EQ(w[11].suffix, ".lon-180.lat+10");
  View perspective;
  KILN_EXPECT_THROW_WITH(lonLatWindows(perspective, 35), InvalidArgument, ::testing::HasSubstr("lonlat or sphere"));
}

TEST(OutputPattern, ExpandsPlaceholdersAndRejectsBadPatterns) {
  View v;
  v.name = "fv";
  EXPECT_EQ(outputStem(v, 12), "fv.000012");
  EXPECT_EQ(outputStem(v, 12, 3u), "fv.layer03.000012");
  v.outputPattern = "shells/{view}/{dump}.L{layer}";
  EXPECT_EQ(outputStem(v, 12, 3u), "shells/fv/000012.L03");
  EXPECT_EQ(outputStem(v, "latest", 3u), "shells/fv/latest.L03");
  for (const char* bad : {"/abs/{dump}", "{view}", "../{dump}", "{dump}/{nope}"}) {
    v.outputPattern = bad;
    KILN_EXPECT_THROW_WITH(validate(v), InvalidArgument, ::testing::HasSubstr("output pattern"));
  }
  v.outputPattern = "{view}.{dump}";
  v.shellRadii = {0.1, 0.2, 0.3};
  KILN_EXPECT_THROW_WITH(validate(v), InvalidArgument, ::testing::HasSubstr("expected {layer}"));
}

}  // namespace
}  // namespace kiln::finish
