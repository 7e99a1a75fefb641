// SPDX-License-Identifier: Apache-2.0
#include "kiln/explore/server.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <chrono>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <iterator>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>

#include <fmt/format.h>
#include <httplib.h>
#include <nlohmann/json.hpp>

#include "kiln/core/error.h"
#include "kiln/explore/exploration.h"

namespace kiln::explore {
namespace fs = std::filesystem;
namespace {

// One open exploration file and the table of the dump last asked for.
struct Source {
  std::unique_ptr<formats::ExplorationReader> reader;
  int factor = 1;
  std::mutex mutex;
  std::optional<std::size_t> cachedDump;
  std::unique_ptr<RangeCompositor> table;
};

// A whole-number query parameter, all of it (no "-1" wrapping, no "12abc").
template <class T>
T numberParameter(const httplib::Request& request, const char* name) {
  if (!request.has_param(name)) throw InvalidArgument(fmt::format("missing parameter '{}'", name));
  const std::string text = request.get_param_value(name);
  T value{};
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (error != std::errc() || end != text.data() + text.size())
    throw InvalidArgument(fmt::format("parameter {}='{}'; expected a whole number in range", name, text));
  return value;
}

int intParameter(const httplib::Request& request, const char* name) { return numberParameter<int>(request, name); }

// The characters the gallery route serves: what it lists, so every listed image loads.
bool servableImageName(const std::string& name) {
  return !name.empty() && name.front() != '.' && name.ends_with(".png") &&
         std::all_of(name.begin(), name.end(), [](char c) {
           return std::isalnum(static_cast<unsigned char>(c)) || std::strchr("_+=,.-", c) != nullptr;
         });
}

// JSON text even where a name is not UTF-8 (it is shown with U+FFFD).
std::string jsonText(const nlohmann::json& j) { return j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace); }

nlohmann::json infoJson(const std::vector<std::unique_ptr<Source>>& sources, bool gallery) {
  nlohmann::json files = nlohmann::json::array();
  for (const auto& s : sources) {
    const formats::ExplorationInfo& i = s->reader->info();
    files.push_back({{"variable", i.variable},
                     {"view", i.view.name},
                     {"width", std::max(1, i.width() / s->factor)},
                     {"height", std::max(1, i.height() / s->factor)},
                     {"layers", i.layers()},
                     {"dumps", i.dumps},
                     {"radii", i.view.shellRadii},
                     {"order", i.order == formats::LayerOrder::InsideOut ? "inside-out" : "outside-in"}});
  }
  return {{"files", files}, {"gallery", gallery}};
}

// The newest PNG of every view in the folder: "view" is the name up to its first '.'.
nlohmann::json galleryJson(const fs::path& folder) {
  struct Newest {
    std::string name;
    fs::file_time_type time;
  };
  std::map<std::string, Newest> byView;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(folder, ec)) {
    if (!e.is_regular_file()) continue;
    const std::string name = e.path().filename().string();
    if (!servableImageName(name)) continue;  // a temporary file being written (.NAME), or a name the route refuses
    const std::string view = name.substr(0, name.find('.'));
    const fs::file_time_type t = e.last_write_time(ec);
    auto it = byView.find(view);
    // "latest" wins among equals, so a follow run's replacement is what shows.
    if (it == byView.end() || t > it->second.time || (t == it->second.time && name.find(".latest.") != std::string::npos))
      byView[view] = {name, t};
  }
  nlohmann::json images = nlohmann::json::array();
  for (const auto& [view, n] : byView)
    images.push_back({{"view", view},
                      {"name", n.name},
                      {"stamp", std::chrono::duration_cast<std::chrono::milliseconds>(
                                    std::chrono::file_clock::to_sys(n.time).time_since_epoch())
                                    .count()}});
  return {{"images", images}};
}

}  // namespace

void serve(const ServeOptions& o) {
  if (o.files.empty() && o.gallery.empty())
    throw InvalidArgument("explore serve: expected exploration files, --gallery DIR, or both");
  if (o.maxWidth < 1) throw InvalidArgument(fmt::format("explore serve: max width {}; expected >= 1 pixel", o.maxWidth));
  std::vector<std::unique_ptr<Source>> sources;
  for (const fs::path& f : o.files) {
    auto s = std::make_unique<Source>();
    s->reader = std::make_unique<formats::ExplorationReader>(f);
    const std::int64_t width = s->reader->info().width();
    s->factor = static_cast<int>(std::max<std::int64_t>(1, (width + o.maxWidth - 1) / o.maxWidth));
    sources.push_back(std::move(s));
  }
  if (!o.gallery.empty() && !fs::is_directory(o.gallery))
    throw InvalidArgument(fmt::format("{}: not a folder; expected a finish output folder", o.gallery.string()));

  httplib::Server server;
  const auto fail = [](httplib::Response& response, int status, const std::string& message) {
    response.status = status;
    response.set_content(message + "\n", "text/plain");
  };
  server.Get("/", [](const httplib::Request&, httplib::Response& r) { r.set_content(explorerPage(), "text/html"); });
  server.Get("/api/info", [&](const httplib::Request&, httplib::Response& r) {
    r.set_content(jsonText(infoJson(sources, !o.gallery.empty())), "application/json");
  });
  server.Get("/api/range", [&](const httplib::Request& request, httplib::Response& r) {
    try {
      const int file = intParameter(request, "file");
      if (file < 0 || file >= static_cast<int>(sources.size()))
        return fail(r, 404, fmt::format("no file {}", file));
      Source& s = *sources[static_cast<std::size_t>(file)];
      const std::size_t dump = s.reader->dumpIndex(numberParameter<std::uint64_t>(request, "dump"));
      const auto [first, last] = frontToBackRange(s.reader->info(), intParameter(request, "inner"),
                                                  intParameter(request, "outer"));
      std::lock_guard<std::mutex> lock(s.mutex);
      if (s.cachedDump != dump) {
        s.table = std::make_unique<RangeCompositor>(loadCompositor(*s.reader, dump, s.factor));
        s.cachedDump = dump;
      }
      const std::vector<std::uint8_t> rgba = s.table->compositeRgba8(first, last, s.reader->info().view.background);
      r.set_content(std::string(reinterpret_cast<const char*>(rgba.data()), rgba.size()), "application/octet-stream");
    } catch (const std::exception& e) {
      fail(r, 400, e.what());
    }
  });
  server.Get("/api/gallery", [&](const httplib::Request&, httplib::Response& r) {
    if (o.gallery.empty()) return fail(r, 404, "no gallery folder");
    r.set_header("Cache-Control", "no-store");
    r.set_content(jsonText(galleryJson(o.gallery)), "application/json");
  });
  server.Get(R"(/gallery/([A-Za-z0-9_+=,.-]+\.png))", [&](const httplib::Request& request, httplib::Response& r) {
    const std::string name = request.matches[1];
    if (o.gallery.empty() || name.front() == '.') return fail(r, 404, "no such image");
    std::ifstream in(o.gallery / name, std::ios::binary);
    if (!in) return fail(r, 404, "no such image");
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    r.set_header("Cache-Control", "no-store");
    r.set_content(bytes, "image/png");
  });

  int port = o.port;
  if (port == 0) {
    port = server.bind_to_any_port(o.host);
  } else if (!server.bind_to_port(o.host, port)) {
    port = -1;
  }
  if (port < 0) throw IoError(fmt::format("explore serve: cannot listen on {}:{}", o.host, o.port));
  std::thread watcher;
  if (o.stop)
    watcher = std::thread([&] {
      while (!o.stop->load()) std::this_thread::sleep_for(std::chrono::milliseconds(50));
      server.stop();
    });
  if (o.onListening) o.onListening(fmt::format("http://{}:{}/", o.host, port));
  server.listen_after_bind();
  if (watcher.joinable()) watcher.join();
}

}  // namespace kiln::explore
