#include "data/cylinder_dataset.h"

#include <algorithm>
#include <cmath>
#include <exception>
#include <map>

#include "common/error.h"
#include "common/freed_memory.h"
#include "common/log.h"
#include "data/pyramid.h"
#include "features/change_context.h"
#include "features/hand_crafted.h"
#include "geometry/grid_subsampling.h"

namespace dc3dcd {

namespace {

// Majority raw label per dl0 voxel (ties to the smallest), read through the voxel map so that
// float-typed label channels are not averaged.
std::vector<std::int32_t> voxelMajorityLabels(const AttributeChannel& raw, const std::vector<std::uint32_t>& voxelOf,
                                              std::size_t voxels) {
  std::vector<std::map<std::int32_t, std::uint32_t>> votes(voxels);
  for (std::size_t i = 0; i < voxelOf.size(); ++i) ++votes[voxelOf[i]][std::int32_t(std::lround(raw.value(i)))];
  std::vector<std::int32_t> out(voxels, 0);
  for (std::size_t v = 0; v < voxels; ++v) {
    std::uint32_t best = 0;
    for (const auto& [label, count] : votes[v])  // ascending labels: strict > keeps the smallest
      if (count > best) {
        best = count;
        out[v] = label;
      }
  }
  return out;
}

// Per dl0 point, the input columns after the constant 1 (datasetInputChannels), row-major: each
// channel of the raw epoch reduced over its voxels (as gridSubsample reduces it) into the table in
// turn, never a dl0 cloud of all of them at once.
std::vector<float> handCraftedTable(const PointCloud& raw, const std::vector<std::uint32_t>& voxelOf, std::size_t voxels,
                                    const DatasetOptions& options, const std::string& tileName, const std::string& epoch) {
  const std::vector<std::string> names = datasetInputChannels(options);
  const std::size_t f = names.size();
  std::vector<float> table(voxels * f);
  reduceChannelsOverVoxels(raw, voxelOf, voxels, names, [&](std::size_t c, const AttributeChannel* channel) {
    if (!channel)
      throwFileError(tileName, epoch + " has no " + (c < std::size_t(CylinderDataset::kHandCraftedChannels) ? "hand-crafted feature" : "change context") + " channel '" +
                                   names[c] + "' (compute the features first, or train without them)");
    for (std::size_t i = 0; i < voxels; ++i) table[i * f + c] = float(channel->value(i));
  });
  return table;
}

}  // namespace

std::vector<std::string> datasetInputChannels(const DatasetOptions& options) {
  std::vector<std::string> names;
  for (int c = 0; options.handCraftedFeatures && c < CylinderDataset::kHandCraftedChannels; ++c) names.push_back(featureName(c));
  for (int c = 0; options.handCraftedFeatures && options.changeContext && c < kChangeContextFeatures; ++c)
    names.push_back(changeContextName(c, options.changeContextOptions));
  return names;
}

int CylinderDataset::handCraftedChannels() const {
  return options_.handCraftedFeatures ? kHandCraftedChannels + (options_.changeContext ? kChangeContextFeatures : 0) : 0;
}

CylinderDataset::CylinderDataset(DatasetOptions options, PyramidSpec spec)
    : options_(std::move(options)), spec_(std::move(spec)) {
  validatePyramidSpec(spec_);
  if (!(options_.cylinderRadius > 0)) throw Error("dataset: cylinder radius must be > 0");
  if (std::fabs(spec_.firstGridSize - options_.firstGridSize) > 1e-6f * options_.firstGridSize)
    throw Error("dataset: the pyramid's first grid size (" + std::to_string(spec_.firstGridSize) +
                ") differs from dl0 (" + std::to_string(options_.firstGridSize) + ")");
}

namespace {

std::size_t cloudBytes(const PointCloud& cloud) {
  std::size_t bytes = cloud.positionVector().capacity() * sizeof(float);
  for (const AttributeChannel& c : cloud.attributes()) bytes += c.size() * scalarSize(c.info().type);
  return bytes;
}

}  // namespace

std::size_t DatasetTile::residentBytes() const {
  // The trees: an index per point and its share of the nodes (~16 B per point, both epochs).
  const std::size_t trees = 16 * (dl0First.size() + dl0Second.size());
  return cloudBytes(dl0First) + cloudBytes(dl0Second) + trees +
         sizeof(std::uint32_t) * (voxelOfRaw1.capacity() + voxelOfRaw2.capacity()) +
         sizeof(float) * (handCrafted1.capacity() + handCrafted2.capacity());
}

std::unique_ptr<DatasetTile> CylinderDataset::buildTile(const EpochPair& pair, const std::string& name, Progress& progress,
                                                        const std::function<void()>& epoch1Done) const {
  auto tile = std::make_unique<DatasetTile>();
  tile->name = name;
  progress.report(0.0, name + ": grid subsampling (dl0)");
  // The dl0 clouds hold positions alone: the cylinders read them and the input tables. A dl0
  // cloud with every channel (the source's dimensions, f0..f9 and the context again) would be
  // half of what a resident tile holds, and lived beside the raw pair at a streamed read's peak.
  const auto dl0Of = [&](const PointCloud& raw, const std::string& epoch, PointCloud& dl0, std::vector<std::uint32_t>& voxelOf,
                         std::vector<float>& table) {
    GridSubsampling s = gridSubsamplePoints(raw, options_.firstGridSize);
    dl0 = std::move(s.cloud);
    voxelOf = std::move(s.voxelOf);
    if (options_.handCraftedFeatures) table = handCraftedTable(raw, voxelOf, dl0.size(), options_, name, epoch);
    progress.checkCancel();
  };
  dl0Of(pair.epoch1(), pair.name1(), tile->dl0First, tile->voxelOfRaw1, tile->handCrafted1);
  if (epoch1Done) epoch1Done();
  dl0Of(pair.epoch2(), pair.name2(), tile->dl0Second, tile->voxelOfRaw2, tile->handCrafted2);
  progress.report(0.6, name + ": cylinder trees");
  tile->sampler = std::make_unique<CylinderSampler>(tile->dl0First, tile->dl0Second);
  return tile;
}

void CylinderDataset::indexTile(std::unique_ptr<DatasetTile> tile, const EpochPair& pair, TilePairLoader loader) {
  TileEntry entry;
  entry.name = tile->name;
  entry.dl0Points2 = tile->dl0Second.size();
  if (const AttributeChannel* labels = pair.epoch2().find(options_.labelAttribute))
    entry.labels2 = voxelMajorityLabels(*labels, tile->voxelOfRaw2, tile->dl0Second.size());
  entry.candidates = candidateVoxels(tile->dl0Second.positions(), tile->dl0Second.size(), tile->dl0Second.origin(),
                                     options_.cylinderRadius);
  entry.loader = std::move(loader);
  const std::uint32_t t = std::uint32_t(tiles_.size());
  addGridCylinders(t, *tile);
  entry.resident = std::move(tile);
  {
    std::lock_guard<std::mutex> lock(mutex_);
    entry.lastUse = ++useClock_;
    tiles_.push_back(std::move(entry));
    if (limits_.tiles) capacity_ = std::min(capacity_, limits_.tiles);
    releaseBeyond(capacity_, t);
    if (limits_.bytes && residentBytesLocked() > limits_.bytes && residentCount() > 1) {
      // Release until the rest fits; their count is the capacity from now on.
      while (residentBytesLocked() > limits_.bytes && residentCount() > 1) releaseBeyond(residentCount() - 1, t);
      capacity_ = std::min(capacity_, residentCount());
    }
  }
  // A streamed dataset's draw waits for setPseudoLabels (its tiles are many: one rebuild each
  // would be quadratic).
  if (!tiles_.back().loader) rebuildTrainingDraw();
}

void CylinderDataset::addTile(const EpochPair& pair, const std::string& name, Progress& progress) {
  indexTile(buildTile(pair, name, progress), pair, {});
  progress.report(1.0, name + ": indexed");
}

void CylinderDataset::addStreamedTile(const std::string& name, TilePairLoader loader, Progress& progress) {
  if (!loader) throw Error("dataset: tile " + name + ": no loader (internal)");
  SubProgress load(progress, 0.0, 0.7), build(progress, 0.7, 1.0);
  {
    EpochPair pair = loader(load);
    std::unique_ptr<DatasetTile> tile = buildTile(pair, name, build, [&] { pair.epoch1() = PointCloud(); });
    indexTile(std::move(tile), pair, std::move(loader));
  }
  // Tiles read again between resident ones leave holes glibc keeps: a 4 km² campaign at 18
  // resident tiles peaked at 2.34 GB without this, 1.47 GB with it, for ~30 s of system time.
  returnFreedMemory();
  progress.report(1.0, name + ": indexed");
}

std::size_t CylinderDataset::residentCount() const {
  std::size_t n = 0;
  for (const TileEntry& e : tiles_) n += e.resident != nullptr;
  return n;
}

std::size_t CylinderDataset::residentBytesLocked() const {
  std::size_t bytes = 0;
  for (const TileEntry& e : tiles_)
    if (e.resident) bytes += e.resident->residentBytes();
  return bytes;
}

std::size_t CylinderDataset::residentBytes() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return residentBytesLocked();
}

void CylinderDataset::releaseBeyond(std::size_t capacity, std::uint32_t keep) const {
  // Called under mutex_. Tiles added whole are never released.
  for (std::size_t resident = residentCount(); resident > capacity; --resident) {
    TileEntry* oldest = nullptr;
    for (std::uint32_t t = 0; t < tiles_.size(); ++t) {
      TileEntry& e = tiles_[t];
      if (t != keep && e.resident && e.loader && (!oldest || e.lastUse < oldest->lastUse)) oldest = &e;
    }
    if (!oldest) return;
    oldest->resident.reset();  // freed once the last batch cutting from it is built
  }
}

std::shared_ptr<const DatasetTile> CylinderDataset::acquire(std::uint32_t t) const {
  std::lock_guard<std::mutex> lock(mutex_);
  TileEntry& e = tiles_.at(t);
  e.lastUse = ++useClock_;
  if (e.resident) return e.resident;
  releaseBeyond(capacity_ - 1, t);  // room first: the peak is capacity_ tiles
  std::unique_ptr<DatasetTile> tile;
  {
    EpochPair pair = e.loader(noProgress());
    tile = buildTile(pair, e.name, noProgress(), [&] { pair.epoch1() = PointCloud(); });
  }
  returnFreedMemory();
  if (tile->dl0Second.size() != e.dl0Points2)
    throw Error("dataset: tile " + e.name + " changed since it was indexed (" + std::to_string(tile->dl0Second.size()) +
                " epoch-2 dl0 points, " + std::to_string(e.dl0Points2) + " before)");
  e.resident = std::move(tile);
  ++loads_;
  return e.resident;
}

const DatasetTile& CylinderDataset::tile(std::size_t t) const {
  std::lock_guard<std::mutex> lock(mutex_);
  const TileEntry& e = tiles_.at(t);
  if (!e.resident) throw Error("dataset: tile " + e.name + " is not resident (a streamed dataset; internal)");
  return *e.resident;
}

void CylinderDataset::addGridCylinders(std::uint32_t t, const DatasetTile& tile) {
  const std::vector<CylinderCentre> all = gridCentres(tile.dl0Second, options_.cylinderRadius, options_.gridMode, options_.gridSpacing);
  std::size_t skipped = 0;
  for (const CylinderCentre& c : nonEmptyCentres(*tile.sampler, all, options_.cylinderRadius, &skipped))
    grid_.push_back({t, c});
  gridSkipped_ += skipped;
  if (skipped)
    logInfo(tile.name + ": " + std::to_string(skipped) + " of " + std::to_string(all.size()) +
            " grid cylinders skipped (no point of one epoch)");
}

bool CylinderDataset::hasLabels() const {
  for (const TileEntry& t : tiles_)
    if (t.labels2.empty()) return false;
  return !tiles_.empty();
}

void CylinderDataset::setPseudoLabels(std::vector<std::vector<std::int32_t>> labelsPerTile,
                                      std::vector<std::uint32_t> drawTiles) {
  if (labelsPerTile.size() != tiles_.size())
    throw Error("dataset: " + std::to_string(labelsPerTile.size()) + " label sets for " +
                std::to_string(tiles_.size()) + " tiles");
  for (std::size_t t = 0; t < tiles_.size(); ++t)
    if (labelsPerTile[t].size() != tiles_[t].dl0Points2)
      throw Error("dataset: tile " + tiles_[t].name + ": " + std::to_string(labelsPerTile[t].size()) +
                  " labels for " + std::to_string(tiles_[t].dl0Points2) + " epoch-2 dl0 points");
  for (std::uint32_t t : drawTiles)
    if (t >= tiles_.size()) throw Error("dataset: draw tile " + std::to_string(t) + " out of range (internal)");
  for (std::size_t t = 0; t < tiles_.size(); ++t) tiles_[t].labels2 = std::move(labelsPerTile[t]);
  drawTiles_ = std::move(drawTiles);
  rebuildTrainingDraw();
}

void CylinderDataset::rebuildTrainingDraw() {
  // One draw over the candidates of every tile (the reference balances over the whole training
  // set), or of the draw tiles of a streamed dataset. BalancedCentreDraw groups candidates by label with a stable sort; the same stable sort
  // of (candidate, tile) tells which tile a drawn candidate belongs to — checked below.
  struct Tagged {
    CylinderCentre centre;
    std::uint32_t tile;
  };
  std::vector<Tagged> tagged;
  std::vector<std::uint32_t> drawn = drawTiles_;
  if (drawn.empty())
    for (std::uint32_t t = 0; t < tiles_.size(); ++t) drawn.push_back(t);
  for (const std::uint32_t t : drawn) {
    const TileEntry& tile = tiles_[t];
    const std::vector<std::int32_t> zeros(tile.labels2.empty() ? tile.dl0Points2 : 0, 0);
    const std::int32_t* labels = tile.labels2.empty() ? zeros.data() : tile.labels2.data();
    for (const CylinderCentre& c : labelledCandidates(tile.candidates, labels))
      if (c.label >= 0) tagged.push_back({c, t});  // label −1: no label there (supervised), never a centre
  }
  draw_.reset();
  drawTile_.clear();
  if (tagged.empty()) return;
  std::vector<CylinderCentre> candidates;
  for (const Tagged& x : tagged) candidates.push_back(x.centre);
  draw_ = std::make_unique<BalancedCentreDraw>(std::move(candidates), options_.referenceCentreIndexing);
  std::stable_sort(tagged.begin(), tagged.end(),
                   [](const Tagged& a, const Tagged& b) { return a.centre.label < b.centre.label; });
  const std::vector<CylinderCentre>& sorted = draw_->candidates();
  if (sorted.size() != tagged.size()) throw Error("dataset: training draw lost candidates (internal)");
  for (std::size_t i = 0; i < tagged.size(); ++i) {
    const CylinderCentre& a = sorted[i];
    const CylinderCentre& b = tagged[i].centre;
    if (a.x != b.x || a.y != b.y || a.label != b.label)
      throw Error("dataset: training draw candidate order is not a stable sort by label (internal)");
    drawTile_.push_back(tagged[i].tile);
  }
}

const BalancedCentreDraw& CylinderDataset::trainingDraw() const {
  if (!draw_) throw Error("dataset: no training candidates (no tile added?)");
  return *draw_;
}

CylinderPair CylinderDataset::cylinderPair(const CylinderRef& ref, Rng* rng) const {
  const std::shared_ptr<const DatasetTile> held = acquire(ref.tile);
  const DatasetTile& tile = *held;
  const std::vector<std::int32_t>& labels2 = tiles_[ref.tile].labels2;
  CylinderIndices cyl = tile.sampler->extract(ref.centre, options_.cylinderRadius);
  if (rng) thinCylinder(cyl, options_.augmentation, *rng);
  if (cyl.empty())
    throw Error("dataset: tile " + tile.name + ": the cylinder at (" + std::to_string(ref.centre.x) + ", " +
                std::to_string(ref.centre.y) + ") has no point of one epoch");
  CylinderPair pair;
  pair.tile = ref.tile;
  pair.centre = ref.centre;
  normalisedPositions(*tile.sampler, cyl, ref.centre, rng ? &options_.augmentation : nullptr, rng, pair.xyz1,
                      pair.xyz2);
  const int f = handCraftedChannels();
  pair.featureChannels = 1 + f;
  pair.features1 = inputFeatures(cyl.epoch1, tile.handCrafted1, f);
  pair.features2 = inputFeatures(cyl.epoch2, tile.handCrafted2, f);
  pair.sourceIndex2 = cyl.epoch2;
  if (!labels2.empty()) {
    pair.labels2.reserve(cyl.epoch2.size());
    for (const std::uint32_t i : cyl.epoch2) pair.labels2.push_back(labels2[i]);
  }
  return pair;
}

NetworkBatch CylinderDataset::batchOf(const std::vector<CylinderRef>& cylinders, Rng* rng) const {
  // Cut (and augment) in order — the random draws follow the cylinder order — then build the
  // pyramids in parallel, one cylinder per thread (each result lands in its own slot).
  std::vector<CylinderPair> pairs;
  pairs.reserve(cylinders.size());
  for (const CylinderRef& ref : cylinders) pairs.push_back(cylinderPair(ref, rng));
  std::vector<NetworkBatch> parts(pairs.size());
  std::vector<std::exception_ptr> errors(pairs.size());
#pragma omp parallel for schedule(dynamic, 1)
  for (std::ptrdiff_t b = 0; b < std::ptrdiff_t(pairs.size()); ++b) {
    try {
      parts[std::size_t(b)] = buildCylinderBatch(std::move(pairs[std::size_t(b)]), spec_);
    } catch (...) {
      errors[std::size_t(b)] = std::current_exception();
    }
  }
  for (const std::exception_ptr& e : errors)
    if (e) std::rethrow_exception(e);
  return concatenateBatches(std::move(parts));
}

NetworkBatch CylinderDataset::trainingBatch(std::uint64_t seed, std::uint64_t batchIndex, int batchSize) const {
  if (batchSize < 1) throw Error("dataset: batch size must be >= 1");
  const BalancedCentreDraw& draw = trainingDraw();
  Rng rng(deriveSeed(seed, batchIndex));
  std::vector<CylinderRef> refs;
  for (int b = 0; b < batchSize; ++b) {
    for (int attempt = 0;; ++attempt) {
      if (attempt > options_.maxRedraws)
        throw Error("dataset: " + std::to_string(options_.maxRedraws) +
                    " training cylinders in a row had no point of one epoch (do the epochs overlap?)");
      const CylinderCentre& c = draw.draw(rng);
      const CylinderRef ref{drawTile_[std::size_t(&c - draw.candidates().data())], c};
      if (acquire(ref.tile)->sampler->hasBothEpochs(c.x, c.y, options_.cylinderRadius)) {
        refs.push_back(ref);
        break;
      }
      ++redrawn_;
    }
  }
  // Augmentation draws follow all centre draws (same stream, fixed order): deterministic.
  return batchOf(refs, &rng);
}

std::size_t CylinderDataset::batchCount(std::size_t cylinders, int batchSize) {
  if (batchSize < 1) throw Error("dataset: batch size must be >= 1");
  return (cylinders + std::size_t(batchSize) - 1) / std::size_t(batchSize);
}

NetworkBatch CylinderDataset::gridBatch(const std::vector<std::size_t>& order, std::uint64_t batchIndex,
                                        int batchSize) const {
  const std::size_t begin = std::size_t(batchIndex) * std::size_t(batchSize);
  if (batchSize < 1 || begin >= order.size())
    throw Error("dataset: grid batch " + std::to_string(batchIndex) + " is out of range (" +
                std::to_string(batchCount(order.size(), std::max(batchSize, 1))) + " batches)");
  const std::size_t end = std::min(order.size(), begin + std::size_t(batchSize));
  std::vector<CylinderRef> refs;
  for (std::size_t k = begin; k < end; ++k) refs.push_back(grid_.at(order[k]));
  return batchOf(refs, nullptr);
}

std::vector<std::uint16_t> CylinderDataset::gridCoverCounts(std::size_t t) const {
  std::vector<std::size_t> kept;
  return gridCoverCounts(t, {}, kept);
}

std::vector<std::uint16_t> CylinderDataset::gridCoverCounts(std::size_t t, const std::vector<char>& wanted,
                                                            std::vector<std::size_t>& kept) const {
  const std::shared_ptr<const DatasetTile> held = acquire(std::uint32_t(t));
  const DatasetTile& tile = *held;
  if (!wanted.empty() && wanted.size() != tile.dl0Second.size())
    throw Error("dataset: " + std::to_string(wanted.size()) + " flags for the " + std::to_string(tile.dl0Second.size()) +
                " epoch-2 dl0 points of tile " + tile.name + " (internal)");
  std::vector<std::uint16_t> count(tile.dl0Second.size(), 0);
  kept.clear();
  for (std::size_t c = 0; c < grid_.size(); ++c) {
    const CylinderRef& ref = grid_[c];
    if (ref.tile != t) continue;
    const CylinderIndices in = tile.sampler->extract(ref.centre, options_.cylinderRadius);
    const std::vector<std::uint32_t>& members = in.epoch2;
    if (!wanted.empty() && std::none_of(members.begin(), members.end(), [&](std::uint32_t i) { return wanted[i] != 0; }))
      continue;
    kept.push_back(c);
    for (const std::uint32_t i : members) {
      if (count[i] == UINT16_MAX) throw Error("dataset: a point is covered by more than 65535 grid cylinders");
      ++count[i];
    }
  }
  return count;
}

}  // namespace dc3dcd
