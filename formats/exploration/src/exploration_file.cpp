// SPDX-License-Identifier: Apache-2.0
#include "kiln/formats/exploration_file.h"

#include <hdf5.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <functional>
#include <mutex>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "kiln/core/atomic_file.h"
#include "kiln/core/error.h"
#include "kiln/core/half.h"
#include "kiln/core/output_names.h"
#include "kiln/formats/view_record.h"

namespace kiln::formats {
namespace fs = std::filesystem;
namespace {

constexpr const char* kFormat = "kiln exploration 1";
// Dumps one file may list (a run of 16 million steps).
constexpr hssize_t kMaxDumps = hssize_t{1} << 24;

// An HDF5 handle closed on scope exit.
class Handle {
 public:
  Handle(hid_t id, herr_t (*close)(hid_t)) : id_(id), close_(close) {}
  ~Handle() {
    if (id_ >= 0) close_(id_);
  }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  operator hid_t() const { return id_; }
  bool ok() const { return id_ >= 0; }

 private:
  hid_t id_;
  herr_t (*close_)(hid_t);
};

const char* precisionName(PixelPrecision p) { return toString(p); }

// IEEE binary16, as h5py and numpy's float16 read it.
hid_t halfType() {
  const hid_t t = H5Tcopy(H5T_IEEE_F32LE);
  H5Tset_fields(t, 15, 10, 5, 0, 10);
  H5Tset_size(t, 2);
  H5Tset_ebias(t, 15);
  return t;
}

hid_t fileTypeOf(PixelPrecision p) {
  switch (p) {
    case PixelPrecision::U8: return H5Tcopy(H5T_STD_U8LE);
    case PixelPrecision::U16: return H5Tcopy(H5T_STD_U16LE);
    case PixelPrecision::F16: return halfType();
    case PixelPrecision::F32: return H5Tcopy(H5T_IEEE_F32LE);
  }
  return H5Tcopy(H5T_IEEE_F32LE);
}

class Hdf5Errors {
 public:
  explicit Hdf5Errors(const fs::path& path) : path_(path) { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); }
  void check(bool ok, const std::string& what) const {
    if (!ok) throw IoError(fmt::format("{}: HDF5 could not {}", path_.string(), what));
  }

 private:
  const fs::path& path_;
};

void writeStringAttribute(hid_t object, const char* name, const std::string& value) {
  Handle type(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(type, std::max<std::size_t>(1, value.size()));
  H5Tset_strpad(type, H5T_STR_NULLPAD);
  Handle space(H5Screate(H5S_SCALAR), H5Sclose);
  Handle attr(H5Acreate2(object, name, type, space, H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  H5Awrite(attr, type, value.empty() ? "" : value.data());
}

std::string readStringAttribute(hid_t object, const char* name) {
  if (H5Aexists(object, name) <= 0) return {};
  Handle attr(H5Aopen(object, name, H5P_DEFAULT), H5Aclose);
  Handle type(H5Aget_type(attr), H5Tclose);
  Handle space(H5Aget_space(attr), H5Sclose);
  // One string: a read of an attribute of several would write past the one buffer.
  if (H5Tget_class(type) != H5T_STRING || H5Sget_simple_extent_npoints(space) != 1) return {};
  if (H5Tis_variable_str(type) > 0) {  // as h5py writes strings: read as one, then given back to HDF5
    Handle memory(H5Tcopy(H5T_C_S1), H5Tclose);
    H5Tset_size(memory, H5T_VARIABLE);
    char* text = nullptr;
    if (H5Aread(attr, memory, &text) < 0 || !text) return {};
    std::string value(text);
    H5Dvlen_reclaim(memory, space, H5P_DEFAULT, &text);
    return value;
  }
  if (H5Tget_size(type) > (1u << 20)) return {};  // no attribute of ours is a megabyte
  std::string value(H5Tget_size(type), '\0');
  Handle memory(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(memory, value.size());
  H5Tset_strpad(memory, H5T_STR_NULLPAD);
  if (H5Aread(attr, memory, value.data()) < 0) return {};
  value.erase(std::find(value.begin(), value.end(), '\0'), value.end());
  return value;
}

void writeIntAttribute(hid_t object, const char* name, long long value) {
  Handle space(H5Screate(H5S_SCALAR), H5Sclose);
  Handle attr(H5Acreate2(object, name, H5T_STD_I64LE, space, H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  H5Awrite(attr, H5T_NATIVE_LLONG, &value);
}

std::vector<std::byte> viewRecordBytes(const View& view) { return encodeViewRecord(view); }

// The view record is the dump format's.
View viewFromRecord(const std::vector<std::byte>& record, const std::string& source) {
  return decodeViewRecord(record, source + ":/view_record");
}

// A fixed-size 1-D dataset written whole.
void writeWhole(hid_t file, const fs::path& path, const char* name, hid_t fileType, hid_t memoryType, std::size_t count,
                const void* data) {
  const hsize_t n = count;
  Handle space(H5Screate_simple(1, &n, nullptr), H5Sclose);
  Handle set(H5Dcreate2(file, name, fileType, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Dclose);
  Hdf5Errors(path).check(set.ok() && H5Dwrite(set, memoryType, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) >= 0,
                         fmt::format("write /{}", name));
}

void createFile(const fs::path& path, const ExplorationInfo& info) {
  const Hdf5Errors errors(path);
  Handle file(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose);
  errors.check(file.ok(), "create the file");
  writeStringAttribute(file, "kiln_format", kFormat);
  writeStringAttribute(file, "variable", info.variable);
  writeStringAttribute(file, "view_name", info.view.name);
  writeStringAttribute(file, "precision", precisionName(info.precision));
  writeStringAttribute(file, "layer_order", info.order == LayerOrder::InsideOut ? "inside-out" : "outside-in");
  writeStringAttribute(file, "pixels", "premultiplied RGBA, layers[dump, shell, row, column, channel], shell 0 innermost");
  writeIntAttribute(file, "width", info.width());
  writeIntAttribute(file, "height", info.height());
  writeIntAttribute(file, "layer_count", info.layers());

  writeWhole(file, path, "shell_radii", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, info.view.shellRadii.size(),
             info.view.shellRadii.data());
  const std::vector<std::byte> record = viewRecordBytes(info.view);
  writeWhole(file, path, "view_record", H5T_STD_U8LE, H5T_NATIVE_UCHAR, record.size(), record.data());
  Handle recordSet(H5Dopen2(file, "view_record", H5P_DEFAULT), H5Dclose);
  writeStringAttribute(recordSet, "about", "the kiln dump-format view record (formats/dump/DUMP_FORMAT.md)");

  const hsize_t none = 0, unlimited = H5S_UNLIMITED, dumpChunk = 64;
  Handle dumpSpace(H5Screate_simple(1, &none, &unlimited), H5Sclose);
  Handle dumpProps(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
  H5Pset_chunk(dumpProps, 1, &dumpChunk);
  Handle dumpSet(H5Dcreate2(file, "dumps", H5T_STD_U64LE, dumpSpace, H5P_DEFAULT, dumpProps, H5P_DEFAULT), H5Dclose);
  errors.check(dumpSet.ok(), "create /dumps");

  const hsize_t dims[5] = {0, static_cast<hsize_t>(info.layers()), static_cast<hsize_t>(info.height()),
                           static_cast<hsize_t>(info.width()), 4};
  const hsize_t maxDims[5] = {H5S_UNLIMITED, dims[1], dims[2], dims[3], 4};
  const hsize_t chunk[5] = {1, 1, std::min<hsize_t>(dims[2], 256), std::min<hsize_t>(dims[3], 256), 4};
  Handle layerSpace(H5Screate_simple(5, dims, maxDims), H5Sclose);
  Handle layerProps(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
  H5Pset_chunk(layerProps, 5, chunk);
  H5Pset_shuffle(layerProps);
  // Level 1: on the demo's 8 shells of 4096x1024 (f16, shuffled) a whole
  // `kiln explore build` of 2 dumps took 12.3 s against level 4's 17.9 s,
  // for a file 1.05x the size.
  H5Pset_deflate(layerProps, 1);
  Handle type(fileTypeOf(info.precision), H5Tclose);
  Handle layerSet(H5Dcreate2(file, "layers", type, layerSpace, H5P_DEFAULT, layerProps, H5P_DEFAULT), H5Dclose);
  errors.check(layerSet.ok(), "create /layers");
}

// Quantizes one dump's layers to the stored precision, layer-major.
template <typename T, typename Convert>
std::vector<T> packLayer(const RgbaImage& image, Convert convert) {
  std::vector<T> out;
  out.reserve(image.pixels.size() * 4);
  for (const PremultipliedRgba& p : image.pixels)
    for (float v : {p.r, p.g, p.b, p.a}) out.push_back(convert(v));
  return out;
}

struct Datasets {
  Handle dumps, layers;
  explicit Datasets(hid_t file)
      : dumps(H5Dopen2(file, "dumps", H5P_DEFAULT), H5Dclose), layers(H5Dopen2(file, "layers", H5P_DEFAULT), H5Dclose) {}
  // [dumps, layers, height, width, 4]
  std::array<hsize_t, 5> layerDims() const {
    std::array<hsize_t, 5> dims{};
    Handle space(H5Dget_space(layers), H5Sclose);
    H5Sget_simple_extent_dims(space, dims.data(), nullptr);
    return dims;
  }
  bool resize(hsize_t steps) const {
    std::array<hsize_t, 5> dims = layerDims();
    dims[0] = steps;
    return H5Dset_extent(layers, dims.data()) >= 0 && H5Dset_extent(dumps, &steps) >= 0;
  }
};

// One layer image into slot `index` of /layers, converted to the file's precision.
void writeLayer(hid_t file, const fs::path& path, const ExplorationInfo& info, hsize_t index, std::uint32_t layer,
                const RgbaImage& image) {
  const Hdf5Errors errors(path);
  const Datasets sets(file);
  errors.check(sets.dumps.ok() && sets.layers.ok(), "open /dumps and /layers");
  const std::array<hsize_t, 5> dims = sets.layerDims();
  const hsize_t start[5] = {index, layer, 0, 0, 0}, count[5] = {1, 1, dims[2], dims[3], 4};
  Handle fileSpace(H5Dget_space(sets.layers), H5Sclose);
  H5Sselect_hyperslab(fileSpace, H5S_SELECT_SET, start, nullptr, count, nullptr);
  Handle memorySpace(H5Screate_simple(5, count, nullptr), H5Sclose);
  herr_t written = -1;
  switch (info.precision) {
    case PixelPrecision::U8: {
      const auto data = packLayer<std::uint8_t>(image, [](float v) {
        return static_cast<std::uint8_t>(std::lround(std::clamp(v, 0.0f, 1.0f) * 255));
      });
      written = H5Dwrite(sets.layers, H5T_NATIVE_UINT8, memorySpace, fileSpace, H5P_DEFAULT, data.data());
      break;
    }
    case PixelPrecision::U16: {
      const auto data = packLayer<std::uint16_t>(image, [](float v) {
        return static_cast<std::uint16_t>(std::lround(std::clamp(v, 0.0f, 1.0f) * 65535));
      });
      written = H5Dwrite(sets.layers, H5T_NATIVE_UINT16, memorySpace, fileSpace, H5P_DEFAULT, data.data());
      break;
    }
    case PixelPrecision::F16: {
      const auto data = packLayer<std::uint16_t>(image, [](float v) { return halfFromFloat(v); });
      Handle memoryType(halfType(), H5Tclose);
      written = H5Dwrite(sets.layers, memoryType, memorySpace, fileSpace, H5P_DEFAULT, data.data());
      break;
    }
    case PixelPrecision::F32: {
      const auto data = packLayer<float>(image, [](float v) { return v; });
      written = H5Dwrite(sets.layers, H5T_NATIVE_FLOAT, memorySpace, fileSpace, H5P_DEFAULT, data.data());
      break;
    }
  }
  errors.check(written >= 0, fmt::format("write layer {}", layer));
}

}  // namespace

LayerOrder layerOrderOf(const View& view) {
  if (view.shellRadii.empty()) return LayerOrder::InsideOut;
  const double eye = length(view.camera.eye - view.sphereClip.centre);
  return eye <= view.shellRadii.front() ? LayerOrder::InsideOut : LayerOrder::OutsideIn;
}

ExplorationWriter::ExplorationWriter(const fs::path& path, const ExplorationInfo& info, bool append)
    : path_(path), output_(std::make_unique<AtomicFile>(path)), temporary_(output_->temporaryPath()), info_(info) {
  validate(info.view);
  if (const std::string problem = fileStemProblem(info.variable); !problem.empty())
    throw InvalidArgument(fmt::format("{}: variable {}", path.string(), problem));
  if (info.view.shellRadii.size() < 2)
    throw InvalidArgument(fmt::format("{}: view '{}' has no shells; expected a view with shell radii", path.string(),
                                      info.view.name));
  std::error_code ec;
  try {
    if (append && fs::exists(path, ec)) {
      const ExplorationReader old(path);
      const ExplorationInfo& o = old.info();
      if (!(o.view == info.view) || o.variable != info.variable || o.precision != info.precision)
        throw InvalidArgument(fmt::format("{}: holds variable '{}' of view '{}' at {}; cannot append '{}' of view '{}' "
                                          "at {}", path.string(), o.variable, o.view.name, toString(o.precision),
                                          info.variable, info.view.name, toString(info.precision)));
      present_ = o.dumps;
      fs::copy_file(path, temporary_, fs::copy_options::overwrite_existing);
    } else {
      createFile(temporary_, info);
    }
    file_ = H5Fopen(temporary_.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    Hdf5Errors(temporary_).check(file_ >= 0, "reopen the temporary file");
  } catch (...) {
    fs::remove(temporary_, ec);
    throw;
  }
}

// Never committed: the AtomicFile removes the temporary.
ExplorationWriter::~ExplorationWriter() {
  if (file_ >= 0) H5Fclose(file_);
}

void ExplorationWriter::beginStep(std::uint64_t dump) {
  if (file_ < 0) throw InvalidArgument(fmt::format("{}: dumps added after commit", path_.string()));
  if (step_) throw InvalidArgument(fmt::format("{}: dump {} begun before dump {} ended", path_.string(), dump, step_->dump));
  if (std::find(present_.begin(), present_.end(), dump) != present_.end())
    throw InvalidArgument(fmt::format("{}: already holds dump {}", path_.string(), dump));
  if (!present_.empty() && dump < present_.back())
    throw InvalidArgument(fmt::format("{}: dump {} comes before dump {}, the last one held; expected ascending dumps",
                                      path_.string(), dump, present_.back()));
  const Datasets sets(file_);
  const Hdf5Errors errors(path_);
  errors.check(sets.dumps.ok() && sets.layers.ok(), "open /dumps and /layers");
  const hsize_t index = sets.layerDims()[0];
  // The new slot reads as the fill value, zero: a layer no brick reached stays clear.
  errors.check(sets.resize(index + 1), "extend the datasets");
  step_ = OpenStep{dump, index};
}

void ExplorationWriter::addLayer(std::uint32_t layer, const RgbaImage& image) {
  if (!step_) throw InvalidArgument(fmt::format("{}: layer {} added outside a dump", path_.string(), layer));
  if (static_cast<int>(layer) >= info_.layers())
    throw InvalidArgument(fmt::format("{}: dump {}: layer {}; the view has {}", path_.string(), step_->dump, layer,
                                      info_.layers()));
  if (image.width != info_.width() || image.height != info_.height())
    throw InvalidArgument(fmt::format("{}: dump {}: a {}x{} layer; expected {}x{}", path_.string(), step_->dump,
                                      image.width, image.height, info_.width(), info_.height()));
  writeLayer(file_, path_, info_, step_->index, layer, image);
}

void ExplorationWriter::endStep() {
  if (!step_) throw InvalidArgument(fmt::format("{}: no dump to end", path_.string()));
  const Hdf5Errors errors(path_);
  const Datasets sets(file_);
  Handle dumpFileSpace(H5Dget_space(sets.dumps), H5Sclose);
  const hsize_t one = 1;
  H5Sselect_hyperslab(dumpFileSpace, H5S_SELECT_SET, &step_->index, nullptr, &one, nullptr);
  Handle dumpMemory(H5Screate_simple(1, &one, nullptr), H5Sclose);
  const std::uint64_t number = step_->dump;
  errors.check(H5Dwrite(sets.dumps, H5T_NATIVE_UINT64, dumpMemory, dumpFileSpace, H5P_DEFAULT, &number) >= 0,
               "write /dumps");
  present_.push_back(step_->dump);
  ++added_;
  step_.reset();
}

void ExplorationWriter::abandonStep() {
  if (!step_) return;
  const hsize_t index = step_->index;
  step_.reset();
  Hdf5Errors(path_).check(Datasets(file_).resize(index), "drop an unfinished dump");
}

void ExplorationWriter::add(const ExplorationStep& step) {
  if (static_cast<int>(step.layers.size()) != info_.layers())
    throw InvalidArgument(fmt::format("{}: dump {} has {} layers; the view has {}", path_.string(), step.dump,
                                      step.layers.size(), info_.layers()));
  beginStep(step.dump);
  try {
    for (std::size_t l = 0; l < step.layers.size(); ++l) addLayer(static_cast<std::uint32_t>(l), step.layers[l]);
  } catch (...) {
    abandonStep();
    throw;
  }
  endStep();
}

void ExplorationWriter::commit() {
  if (file_ < 0) return;
  const Hdf5Errors errors(path_);
  const bool flushed = H5Fflush(file_, H5F_SCOPE_GLOBAL) >= 0;
  const bool closed = H5Fclose(file_) >= 0;
  file_ = -1;
  errors.check(flushed && closed, "flush and close the file");
  output_->commit();
}

void writeExploration(const fs::path& path, const ExplorationInfo& info, const std::vector<ExplorationStep>& steps,
                      bool append) {
  ExplorationWriter writer(path, info, append);
  for (const ExplorationStep& step : steps) writer.add(step);
  writer.commit();
}

namespace {

// Readers of different files may run on different threads (`kiln explore
// serve`): where HDF5 was built without its thread-safety, their calls take
// turns (Spack's default build, for one); a thread-safe build does not wait.
std::unique_lock<std::mutex> hdf5Turn() {
  static std::mutex mutex;
  static const bool threadSafe = [] {
    hbool_t safe = 0;
    return H5is_library_threadsafe(&safe) >= 0 && safe;
  }();
  return threadSafe ? std::unique_lock<std::mutex>() : std::unique_lock<std::mutex>(mutex);
}

}  // namespace

ExplorationReader::ExplorationReader(const fs::path& path) : path_(path) {
  const auto turn = hdf5Turn();
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const std::string p = path.string();
  std::error_code ec;
  if (!fs::exists(path, ec)) throw IoError(fmt::format("{}: no such exploration file", p));
  if (H5Fis_hdf5(path.c_str()) <= 0)
    throw FormatError(fmt::format("{}: not an HDF5 file (truncated or damaged?); expected a kiln exploration file", p));
  file_ = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (file_ < 0) throw FormatError(fmt::format("{}: HDF5 cannot open it (truncated or damaged)", p));
  try {
    const std::string format = readStringAttribute(file_, "kiln_format");
    if (format != kFormat)
      throw FormatError(fmt::format("{}: format '{}'; expected '{}'", p, format.empty() ? "none" : format, kFormat));
    info_.variable = readStringAttribute(file_, "variable");
    // Export names its files after it: a '/' or a leading '.' would climb out of the output folder.
    if (const std::string problem = fileStemProblem(info_.variable); !problem.empty())
      throw FormatError(fmt::format("{}: variable {}", p, problem));
    const std::string precision = readStringAttribute(file_, "precision");
    bool known = false;
    for (PixelPrecision q : {PixelPrecision::U8, PixelPrecision::U16, PixelPrecision::F16, PixelPrecision::F32})
      if (precision == toString(q)) info_.precision = q, known = true;
    if (!known) throw FormatError(fmt::format("{}: precision '{}'; expected u8, u16, f16 or f32", p, precision));
    info_.order = readStringAttribute(file_, "layer_order") == "outside-in" ? LayerOrder::OutsideIn : LayerOrder::InsideOut;

    // A 1-D dataset read whole, once its size is known to be one kiln writes
    // (a file may claim 2^31 entries it never wrote).
    const auto readWhole = [&](const char* name, hid_t memoryType, std::size_t elementSize, hssize_t most) {
      Handle set(H5Dopen2(file_, name, H5P_DEFAULT), H5Dclose);
      if (!set.ok()) throw FormatError(fmt::format("{}: no /{} dataset", p, name));
      Handle space(H5Dget_space(set), H5Sclose);
      const hssize_t n = H5Sget_simple_extent_npoints(space);
      if (H5Sget_simple_extent_ndims(space) != 1 || n < 0 || n > most)
        throw FormatError(fmt::format("{}: /{} has {} entries in {} dimensions; expected 1 dimension of at most {}", p,
                                      name, n, H5Sget_simple_extent_ndims(space), most));
      std::vector<std::byte> bytes(static_cast<std::size_t>(std::max<hssize_t>(n, 0)) * elementSize);
      if (n > 0 && H5Dread(set, memoryType, H5S_ALL, H5S_ALL, H5P_DEFAULT, bytes.data()) < 0)
        throw FormatError(fmt::format("{}: cannot read /{} (truncated or damaged)", p, name));
      return bytes;
    };
    info_.view = viewFromRecord(readWhole("view_record", H5T_NATIVE_UCHAR, 1, 1 << 20), p);
    const std::vector<std::byte> dumps = readWhole("dumps", H5T_NATIVE_UINT64, 8, kMaxDumps);
    info_.dumps.resize(dumps.size() / 8);
    std::memcpy(info_.dumps.data(), dumps.data(), dumps.size());
    Handle layers(H5Dopen2(file_, "layers", H5P_DEFAULT), H5Dclose);
    if (!layers.ok()) throw FormatError(fmt::format("{}: no /layers dataset", p));
    Handle space(H5Dget_space(layers), H5Sclose);
    hsize_t dims[5] = {};
    if (H5Sget_simple_extent_ndims(space) != 5) throw FormatError(fmt::format("{}: /layers is not 5-dimensional", p));
    H5Sget_simple_extent_dims(space, dims, nullptr);
    if (dims[0] != info_.dumps.size() || static_cast<int>(dims[1]) != info_.layers() ||
        static_cast<int>(dims[2]) != info_.height() || static_cast<int>(dims[3]) != info_.width() || dims[4] != 4)
      throw FormatError(fmt::format("{}: /layers is {}x{}x{}x{}x{}; expected {} dumps x {} layers x {} x {} x 4", p,
                                    dims[0], dims[1], dims[2], dims[3], dims[4], info_.dumps.size(), info_.layers(),
                                    info_.height(), info_.width()));
  } catch (...) {
    H5Fclose(file_);
    throw;
  }
}

ExplorationReader::~ExplorationReader() {
  const auto turn = hdf5Turn();
  if (file_ >= 0) H5Fclose(file_);
}

std::size_t ExplorationReader::dumpIndex(std::uint64_t dump) const {
  const auto it = std::find(info_.dumps.begin(), info_.dumps.end(), dump);
  if (it == info_.dumps.end())
    throw InvalidArgument(fmt::format("{}: no dump {}; it holds {}", path_.string(), dump, fmt::join(info_.dumps, ", ")));
  return static_cast<std::size_t>(it - info_.dumps.begin());
}

RgbaImage ExplorationReader::readLayer(std::size_t dumpIndex, int layer) const {
  const auto turn = hdf5Turn();
  if (dumpIndex >= info_.dumps.size() || layer < 0 || layer >= info_.layers())
    throw InvalidArgument(fmt::format("{}: dump index {} layer {}; it has {} dumps of {} layers", path_.string(),
                                      dumpIndex, layer, info_.dumps.size(), info_.layers()));
  Handle set(H5Dopen2(file_, "layers", H5P_DEFAULT), H5Dclose);
  Handle fileSpace(H5Dget_space(set), H5Sclose);
  const hsize_t start[5] = {dumpIndex, static_cast<hsize_t>(layer), 0, 0, 0};
  const hsize_t count[5] = {1, 1, static_cast<hsize_t>(info_.height()), static_cast<hsize_t>(info_.width()), 4};
  H5Sselect_hyperslab(fileSpace, H5S_SELECT_SET, start, nullptr, count, nullptr);
  Handle memorySpace(H5Screate_simple(5, count, nullptr), H5Sclose);
  RgbaImage image(info_.width(), info_.height());
  const std::size_t values = image.pixels.size() * 4;
  float* out = &image.pixels.front().r;
  const auto fail = [&] {
    throw FormatError(fmt::format("{}: cannot read dump {} layer {} (truncated or damaged)", path_.string(),
                                  info_.dumps[dumpIndex], layer));
  };
  switch (info_.precision) {
    case PixelPrecision::U8: {
      std::vector<std::uint8_t> raw(values);
      if (H5Dread(set, H5T_NATIVE_UINT8, memorySpace, fileSpace, H5P_DEFAULT, raw.data()) < 0) fail();
      for (std::size_t i = 0; i < values; ++i) out[i] = raw[i] / 255.0f;
      break;
    }
    case PixelPrecision::U16: {
      std::vector<std::uint16_t> raw(values);
      if (H5Dread(set, H5T_NATIVE_UINT16, memorySpace, fileSpace, H5P_DEFAULT, raw.data()) < 0) fail();
      for (std::size_t i = 0; i < values; ++i) out[i] = raw[i] / 65535.0f;
      break;
    }
    case PixelPrecision::F16: {
      std::vector<std::uint16_t> raw(values);
      Handle memoryType(halfType(), H5Tclose);
      if (H5Dread(set, memoryType, memorySpace, fileSpace, H5P_DEFAULT, raw.data()) < 0) fail();
      for (std::size_t i = 0; i < values; ++i) out[i] = floatFromHalf(raw[i]);
      break;
    }
    case PixelPrecision::F32:
      if (H5Dread(set, H5T_NATIVE_FLOAT, memorySpace, fileSpace, H5P_DEFAULT, out) < 0) fail();
      break;
  }
  return image;
}

std::vector<RgbaImage> ExplorationReader::readLayers(std::size_t dumpIndex) const {
  std::vector<RgbaImage> layers;
  for (int l = 0; l < info_.layers(); ++l) layers.push_back(readLayer(dumpIndex, l));
  return layers;
}

}  // namespace kiln::formats
