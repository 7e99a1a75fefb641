// SPDX-License-Identifier: Apache-2.0
#include "kiln/render/colormap.h"

#include <array>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "kiln/core/error.h"

namespace kiln::render {
namespace {

struct Named {
  const char* name;
  std::array<std::array<float, 3>, 17> rgb;
};

// 17 evenly spaced samples of matplotlib's maps (CC0: viridis, magma,
// inferno, plasma, cividis; coolwarm after Moreland).
const Named kMaps[] = {
    {"viridis", {{{0.2670f,0.0049f,0.3294f},{0.2823f,0.0950f,0.4173f},{0.2788f,0.1755f,0.4834f},{0.2590f,0.2515f,0.5247f},{0.2297f,0.3224f,0.5457f},{0.1994f,0.3876f,0.5546f},{0.1727f,0.4488f,0.5579f},{0.1490f,0.5081f,0.5573f},{0.1276f,0.5669f,0.5506f},{0.1206f,0.6258f,0.5335f},{0.1579f,0.6838f,0.5017f},{0.2461f,0.7389f,0.4520f},{0.3692f,0.7889f,0.3829f},{0.5160f,0.8312f,0.2943f},{0.6785f,0.8637f,0.1895f},{0.8456f,0.8873f,0.0997f},{0.9932f,0.9062f,0.1439f}}}},
    {"magma", {{{0.0015f,0.0005f,0.0139f},{0.0396f,0.0311f,0.1335f},{0.1131f,0.0655f,0.2768f},{0.2117f,0.0620f,0.4186f},{0.3167f,0.0717f,0.4854f},{0.4147f,0.1104f,0.5047f},{0.5128f,0.1482f,0.5076f},{0.6136f,0.1818f,0.4985f},{0.7164f,0.2150f,0.4753f},{0.8169f,0.2559f,0.4365f},{0.9043f,0.3196f,0.3881f},{0.9609f,0.4183f,0.3596f},{0.9867f,0.5356f,0.3822f},{0.9961f,0.6537f,0.4462f},{0.9969f,0.7696f,0.5349f},{0.9924f,0.8843f,0.6401f},{0.9871f,0.9914f,0.7495f}}}},
    {"inferno", {{{0.0015f,0.0005f,0.0139f},{0.0423f,0.0281f,0.1411f},{0.1293f,0.0473f,0.2908f},{0.2383f,0.0366f,0.3964f},{0.3415f,0.0623f,0.4294f},{0.4412f,0.0993f,0.4316f},{0.5409f,0.1347f,0.4151f},{0.6401f,0.1714f,0.3811f},{0.7357f,0.2159f,0.3302f},{0.8224f,0.2752f,0.2661f},{0.8943f,0.3534f,0.1936f},{0.9470f,0.4492f,0.1153f},{0.9784f,0.5579f,0.0349f},{0.9879f,0.6753f,0.0653f},{0.9746f,0.7977f,0.2063f},{0.9476f,0.9174f,0.4107f},{0.9884f,0.9984f,0.6449f}}}},
    {"plasma", {{{0.0504f,0.0298f,0.5280f},{0.1934f,0.0184f,0.5903f},{0.2999f,0.0096f,0.6316f},{0.3994f,0.0009f,0.6561f},{0.4949f,0.0120f,0.6579f},{0.5844f,0.0686f,0.6328f},{0.6651f,0.1386f,0.5856f},{0.7360f,0.2094f,0.5279f},{0.7982f,0.2802f,0.4695f},{0.8533f,0.3516f,0.4137f},{0.9018f,0.4251f,0.3597f},{0.9426f,0.5026f,0.3058f},{0.9734f,0.5858f,0.2515f},{0.9914f,0.6754f,0.1985f},{0.9930f,0.7717f,0.1548f},{0.9744f,0.8746f,0.1441f},{0.9400f,0.9752f,0.1313f}}}},
    {"cividis", {{{0.0000f,0.1351f,0.3048f},{0.0000f,0.1788f,0.4148f},{0.1034f,0.2204f,0.4358f},{0.1951f,0.2644f,0.4259f},{0.2637f,0.3078f,0.4228f},{0.3242f,0.3513f,0.4263f},{0.3808f,0.3952f,0.4357f},{0.4352f,0.4398f,0.4511f},{0.4887f,0.4853f,0.4710f},{0.5478f,0.5319f,0.4717f},{0.6091f,0.5798f,0.4636f},{0.6720f,0.6293f,0.4480f},{0.7365f,0.6806f,0.4240f},{0.8027f,0.7340f,0.3902f},{0.8707f,0.7896f,0.3433f},{0.9411f,0.8475f,0.2758f},{0.9957f,0.9093f,0.2178f}}}},
    {"coolwarm", {{{0.2298f,0.2987f,0.7537f},{0.3042f,0.4069f,0.8453f},{0.3837f,0.5102f,0.9178f},{0.4677f,0.6056f,0.9685f},{0.5543f,0.6901f,0.9955f},{0.6408f,0.7608f,0.9978f},{0.7240f,0.8149f,0.9757f},{0.8006f,0.8504f,0.9300f},{0.8674f,0.8644f,0.8626f},{0.9256f,0.8255f,0.7711f},{0.9595f,0.7670f,0.6741f},{0.9697f,0.6905f,0.5751f},{0.9567f,0.5980f,0.4773f},{0.9214f,0.4914f,0.3834f},{0.8654f,0.3711f,0.2958f},{0.7906f,0.2314f,0.2162f},{0.7057f,0.0156f,0.1502f}}}},
};

}  // namespace

std::vector<std::string> colormapNames() {
  std::vector<std::string> names{"grey", "white"};
  for (const Named& m : kMaps) names.push_back(m.name);
  return names;
}

std::vector<TransferFunction::ColorPoint> namedColormap(const std::string& name) {
  if (name == "grey" || name == "gray") return {{0, 0, 0, 0}, {1, 1, 1, 1}};
  if (name == "white") return {{0, 1, 1, 1}};  // opacity alone carries the value: clouds
  for (const Named& m : kMaps) {
    if (name != m.name) continue;
    std::vector<TransferFunction::ColorPoint> points;
    for (std::size_t i = 0; i < m.rgb.size(); ++i)
      points.push_back({static_cast<float>(i) / 16.0f, m.rgb[i][0], m.rgb[i][1], m.rgb[i][2]});
    return points;
  }
  throw InvalidArgument(fmt::format("colormap '{}' is unknown; known: {} (or --colormap-file FILE)", name,
                                    fmt::join(colormapNames(), ", ")));
}

}  // namespace kiln::render
