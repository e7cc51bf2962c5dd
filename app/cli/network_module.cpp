// dc3dcd-network.so: the commands that run the network (LibTorch). `dc3dcd` loads it only when one
// of them is asked for (command_modules.h); the engine's Torch-free areas come from the executable.
#include "network_commands.h"
#include "nn/torch_threads.h"

extern "C" __attribute__((visibility("default"))) void dc3dcd_register_network_commands(CLI::App* app) {
  using namespace dc3dcd::cli;
  dc3dcd::followComputeThreads();  // LibTorch's pool obeys --threads from now on
  for (Registrar r : {registerTrain, registerPredict, registerRun, registerDemo, registerRefine}) r(*app);
}
