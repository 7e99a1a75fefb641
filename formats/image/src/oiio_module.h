// SPDX-License-Identifier: Apache-2.0
// The C interface of kiln-image-oiio.so, the OpenImageIO module
// (oiio_module.cpp) that module_codec.cpp loads on first use. Plain C types
// only: the module and its loader may be built apart. Every call returns 0
// on success, or writes a message into `error` (capacity `error_size`).
#pragma once

#include <stddef.h>

extern "C" {

// Bumped when a function below changes.
#define KILN_OIIO_MODULE_ABI 1
int kiln_oiio_abi(void);
const char* kiln_oiio_version(void);

// A writer of `channels` (3 or 4) float channels, stored as half when
// `half`, EXR-style attributes (zip compression, associated alpha).
int kiln_oiio_writer_open(const char* path, const char* extension, int width, int height, int channels, int half,
                          void** writer, char* error, size_t error_size);
int kiln_oiio_writer_rows(void* writer, int y0, int y1, const float* data, char* error, size_t error_size);
// Closes and frees the writer (also after a failure).
int kiln_oiio_writer_close(void* writer, char* error, size_t error_size);

// Reads 3 or 4 channels as float into *data (free with kiln_oiio_free);
// *straight is 1 when the file's alpha is unassociated.
int kiln_oiio_read(const char* path, int* width, int* height, int* channels, int* straight, float** data, char* error,
                   size_t error_size);
void kiln_oiio_free(float* data);
}
