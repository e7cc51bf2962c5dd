// Layered point14 v3 (see laz_point14.h).
#include "io/laz_point14.h"

namespace dc3dcd::laz {

std::unique_ptr<ChunkDecoder> makeLayeredDecoder(const LaszipVlr&, int) {
  throw FormatError("layered LAZ (LAS 1.4 point formats 6-8) is not readable yet");
}
std::unique_ptr<ChunkEncoder> makeLayeredEncoder(const LaszipVlr&, int) {
  throw FormatError("layered LAZ (LAS 1.4 point formats 6-8) is not writable yet");
}

}  // namespace dc3dcd::laz
