// SPDX-License-Identifier: Apache-2.0
// The dump container, all of it: files, records, the reader, folder layout
// and the writers' sink interface. Include the part you need where one will do.
#pragma once

#include "kiln/formats/dump_file.h"
#include "kiln/formats/dump_folder.h"
#include "kiln/formats/dump_reader.h"
#include "kiln/formats/partial_record.h"
#include "kiln/formats/view_record.h"
