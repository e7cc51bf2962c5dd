// The cpu preset shrunk to a network of a few thousand weights (2 levels, 15 kernel points,
// K = 12) on 8 m cylinders over a 10 m planar grid: training and prediction tests in seconds.
#pragma once

#include "nn/model_config.h"

namespace dc3dcd::test {

inline ModelConfig tinyNetworkConfig() {
  ModelConfig c = ModelConfig::preset("cpu");
  c.name = "tiny";
  NetworkConfig& n = c.network;
  n.levels = 2;
  n.encoderWidths = {8, 16};
  n.simpleWidth = 8;
  n.decoderWidths = {8};
  n.headWidth = 8;
  n.clusters = 12;
  n.maxNeighbours = {12, 12};
  c.data.cylinderRadius = 8;
  c.data.gridCentres = "column2d";
  c.data.gridSpacing = 10;
  return c;
}

}  // namespace dc3dcd::test
