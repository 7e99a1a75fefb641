// SPDX-License-Identifier: Apache-2.0
// kiln-image-oiio.so: EXR (and any format OpenImageIO reads) for kiln,
// loaded only by the programs that need it (module_codec.cpp).
#include "oiio_module.h"

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>

#include <OpenImageIO/imageio.h>

namespace {

int report(char* error, size_t size, const std::string& message) {
  if (error && size > 0) std::snprintf(error, size, "%s", message.c_str());
  return 1;
}

struct Writer {
  std::unique_ptr<OIIO::ImageOutput> out;
  int width = 0, channels = 0;
};

}  // namespace

extern "C" {

int kiln_oiio_abi(void) { return KILN_OIIO_MODULE_ABI; }

const char* kiln_oiio_version(void) { return "OpenImageIO " OIIO_VERSION_STRING; }

int kiln_oiio_writer_open(const char* path, const char* extension, int width, int height, int channels, int half,
                          void** writer, char* error, size_t error_size) {
  try {
    auto w = std::make_unique<Writer>();
    OIIO::ImageSpec spec(width, height, channels, half ? OIIO::TypeDesc::HALF : OIIO::TypeDesc::FLOAT);
    if (channels == 4) spec.alpha_channel = 3;
    spec.attribute("compression", "zip");
    spec.attribute("Software", "kiln");
    w->out = OIIO::ImageOutput::create(extension);
    if (!w->out) return report(error, error_size, "OpenImageIO has no '" + std::string(extension) + "' writer: " + OIIO::geterror());
    if (!w->out->open(path, spec)) return report(error, error_size, w->out->geterror());
    w->width = width, w->channels = channels;
    *writer = w.release();
    return 0;
  } catch (const std::exception& e) {
    return report(error, error_size, e.what());
  }
}

int kiln_oiio_writer_rows(void* writer, int y0, int y1, const float* data, char* error, size_t error_size) {
  try {  // no exception crosses the C interface
    auto* w = static_cast<Writer*>(writer);
    if (!w->out->write_scanlines(y0, y1, 0, OIIO::TypeDesc::FLOAT, data)) return report(error, error_size, w->out->geterror());
    return 0;
  } catch (const std::exception& e) {
    return report(error, error_size, e.what());
  }
}

int kiln_oiio_writer_close(void* writer, char* error, size_t error_size) {
  std::unique_ptr<Writer> w(static_cast<Writer*>(writer));
  try {
    if (!w->out->close()) return report(error, error_size, w->out->geterror());
    return 0;
  } catch (const std::exception& e) {
    return report(error, error_size, e.what());
  }
}

int kiln_oiio_read(const char* path, int* width, int* height, int* channels, int* straight, float** data, char* error,
                   size_t error_size) {
  try {
    OIIO::ImageSpec config;
    config.attribute("oiio:UnassociatedAlpha", 1);
    auto in = OIIO::ImageInput::open(path, &config);
    if (!in) return report(error, error_size, OIIO::geterror());
    const OIIO::ImageSpec& spec = in->spec();
    if (spec.nchannels != 3 && spec.nchannels != 4)
      return report(error, error_size, "image has " + std::to_string(spec.nchannels) + " channels; expected 3 or 4");
    const std::size_t n = static_cast<std::size_t>(spec.width) * spec.height * spec.nchannels;
    // Owned until handed over, also if OpenImageIO throws.
    std::unique_ptr<float, decltype(&std::free)> out(static_cast<float*>(std::malloc(n * sizeof(float))), &std::free);
    if (!out) return report(error, error_size, "out of memory");
    if (!in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, out.get()))
      return report(error, error_size, in->geterror());
    *width = spec.width, *height = spec.height, *channels = spec.nchannels;
    *straight = spec.get_int_attribute("oiio:UnassociatedAlpha", 0) != 0;
    *data = out.release();
    return 0;
  } catch (const std::exception& e) {
    return report(error, error_size, e.what());
  }
}

void kiln_oiio_free(float* data) { std::free(data); }

}  // extern "C"
