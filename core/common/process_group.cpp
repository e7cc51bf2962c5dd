#include "common/process_group.h"

#include <dlfcn.h>

#include <cstdlib>
#include <filesystem>
#include <string>

#include "common/error.h"
#include "common/mpi_backend.h"
#include "common/resources.h"

namespace dc3dcd {

namespace {

struct Module {
  mpi::AllreduceFn allreduce = nullptr;
  mpi::AllreduceFloatFn allreduceFloat = nullptr;
  mpi::AbortFn abort = nullptr;
  mpi::BarrierFn barrier = nullptr;
  mpi::FinalizeFn finalize = nullptr;
};
Module g_module;

void finalizeAtExit() {
  if (g_module.finalize) g_module.finalize();
}

void check(int rc, const char* what) {
  if (rc != 0) throw Error(std::string("MPI: ") + what + " failed (error " + std::to_string(rc) + ")");
}

int envInt(const char* name) {
  const char* v = std::getenv(name);
  return v && *v ? std::atoi(v) : 0;
}

}  // namespace

int ProcessGroup::launchedRanks() {
  for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMIX_SIZE", "PMI_SIZE"})
    if (const int n = envInt(name); n > 0) return n;
  return 1;
}

ProcessGroup& ProcessGroup::world() {
  static ProcessGroup group = [] {
    ProcessGroup g;
    if (launchedRanks() <= 1) return g;  // no mpirun, or one rank: nothing to load
    const std::string path =
        (std::filesystem::path(executableDir()) / ".." / "lib" / "dc3dcd" / mpi::kModuleFile).lexically_normal().string();
    if (!std::filesystem::exists(path))
      throw Error("started by mpirun with " + std::to_string(launchedRanks()) +
                  " ranks, but this dc3dcd was built without MPI (install libopenmpi-dev and rebuild; "
                  "packaging/install-deps.sh does): no " + path);
    // RTLD_GLOBAL: OpenMPI opens its own components, which need libmpi's symbols.
    void* handle = dlopen(path.c_str(), RTLD_NOW | RTLD_GLOBAL);
    if (!handle) throw Error(std::string("MPI module: ") + dlerror());
    auto init = reinterpret_cast<mpi::InitFn>(dlsym(handle, mpi::kInit));
    g_module.allreduce = reinterpret_cast<mpi::AllreduceFn>(dlsym(handle, mpi::kAllreduce));
    g_module.allreduceFloat = reinterpret_cast<mpi::AllreduceFloatFn>(dlsym(handle, mpi::kAllreduceFloat));
    g_module.abort = reinterpret_cast<mpi::AbortFn>(dlsym(handle, mpi::kAbort));
    g_module.barrier = reinterpret_cast<mpi::BarrierFn>(dlsym(handle, mpi::kBarrier));
    g_module.finalize = reinterpret_cast<mpi::FinalizeFn>(dlsym(handle, mpi::kFinalize));
    if (!init || !g_module.allreduce || !g_module.allreduceFloat || !g_module.abort || !g_module.barrier || !g_module.finalize)
      throw Error(path + ": not the MPI module of this dc3dcd");
    check(init(&g.rank_, &g.size_), "MPI_Init");
    std::atexit(finalizeAtExit);
    return g;
  }();
  return group;
}

void ProcessGroup::allreduceSum(double* values, std::size_t n) {
  if (size_ > 1) check(g_module.allreduce(values, static_cast<long long>(n)), "MPI_Allreduce");
}

void ProcessGroup::allreduceSum(float* values, std::size_t n) {
  if (size_ > 1) check(g_module.allreduceFloat(values, static_cast<long long>(n)), "MPI_Allreduce");
}

void ProcessGroup::abortJob(int code) {
  if (g_module.abort) g_module.abort(code);
}

void ProcessGroup::barrier() {
  if (size_ > 1) check(g_module.barrier(), "MPI_Barrier");
}

}  // namespace dc3dcd
