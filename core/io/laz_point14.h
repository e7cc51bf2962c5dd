// LASzip's layered "version 3" codec of LAS 1.4 point records (point formats 6–8): each field
// group (returns and x/y, z, classification, flags, intensity, scan angle, user data, point
// source, GPS time, RGB, NIR, each extra byte) is its own arithmetic stream in the chunk, with
// contexts per scanner channel.
#pragma once

#include <memory>

#include "io/laz_format.h"

namespace dc3dcd::laz {

std::unique_ptr<ChunkDecoder> makeLayeredDecoder(const LaszipVlr& v, int recordLength);
std::unique_ptr<ChunkEncoder> makeLayeredEncoder(const LaszipVlr& v, int recordLength);

}  // namespace dc3dcd::laz
