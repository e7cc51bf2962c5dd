// Hands pages the process has freed back to the system (glibc keeps the holes between live
// blocks otherwise): after a streamed tile's raw pair is read, between a streamed training's
// clustering pass and its steps, and after training before a big pair is predicted, so that
// peak memory is what is live, not what once was.
#pragma once

#ifdef __GLIBC__
#include <malloc.h>
#endif

namespace dc3dcd {

inline void returnFreedMemory() {
#ifdef __GLIBC__
  malloc_trim(0);
#endif
}

}  // namespace dc3dcd
