#include "cloud/point_cloud.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <sstream>
#include <unordered_map>

namespace dc3dcd {

std::string Box3d::toString() const {
  if (empty()) return "[empty]";
  std::ostringstream s;
  s.precision(3);
  s << std::fixed << "[" << min.x() << ", " << max.x() << "] x [" << min.y() << ", " << max.y()
    << "] x [" << min.z() << ", " << max.z() << "]";
  return s.str();
}

void PointCloud::resize(std::size_t count) {
  positions_.resize(3 * count);
  for (auto& a : attributes_) a.resize(count);
  if (!grid_.empty()) grid_.xyz.resize(3 * count);
}

void PointCloud::reserve(std::size_t count) { positions_.reserve(3 * count); }

void PointCloud::rebase(const Eigen::Vector3d& newOrigin) {
  const Eigen::Vector3d shift = origin_ - newOrigin;
  if (!hasSourceGrid()) {
    for (std::size_t i = 0; i < size(); ++i)
      for (int d = 0; d < 3; ++d)
        positions_[3 * i + d] = float(double(positions_[3 * i + d]) + shift[d]);
  } else {
    // Shifting a float that was already rounded rounds twice: it could leave its record's
    // rounding. A point still on its record is rounded once, from the record (as readLas does).
    for (std::size_t i = 0; i < size(); ++i)
      for (int d = 0; d < 3; ++d) {
        float& f = positions_[3 * i + d];
        f = onSourceGrid(i, d) ? float(double(grid_.xyz[3 * i + d]) * grid_.scale[d] + (grid_.offset[d] - newOrigin[d]))
                               : float(double(f) + shift[d]);
      }
  }
  origin_ = newOrigin;
}

void PointCloud::setPosition(std::size_t i, const Eigen::Vector3d& absolute) {
  for (int d = 0; d < 3; ++d) positions_[3 * i + d] = float(absolute[d] - origin_[d]);
}

void PointCloud::appendPoint(const Eigen::Vector3d& absolute) {
  const std::size_t n = size();
  positions_.resize(3 * (n + 1));
  setPosition(n, absolute);
  for (auto& a : attributes_) a.resize(n + 1);
  if (!grid_.empty()) grid_.xyz.resize(3 * (n + 1));
}

Box3d PointCloud::bounds() const {
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(std::numeric_limits<float>::infinity());
  Eigen::Vector3f hi = -lo;
  for (std::size_t i = 0; i < size(); ++i) {
    lo = lo.cwiseMin(offsetAt(i));
    hi = hi.cwiseMax(offsetAt(i));
  }
  Box3d box;
  if (!empty()) {
    box.min = origin_ + lo.cast<double>();
    box.max = origin_ + hi.cast<double>();
  }
  return box;
}

AttributeChannel* PointCloud::find(const std::string& name) {
  for (auto& a : attributes_)
    if (a.name() == name) return &a;
  return nullptr;
}

const AttributeChannel* PointCloud::find(const std::string& name) const {
  return const_cast<PointCloud*>(this)->find(name);
}

AttributeChannel& PointCloud::attribute(const std::string& name) {
  if (auto* a = find(name)) return *a;
  throw Error("the cloud has no attribute '" + name + "'");
}

const AttributeChannel& PointCloud::attribute(const std::string& name) const {
  return const_cast<PointCloud*>(this)->attribute(name);
}

AttributeChannel& PointCloud::addAttribute(const AttributeInfo& info) {
  if (auto* a = find(info.name)) {
    if (a->type() == info.type) return *a;
    *a = AttributeChannel(info, size());
    return *a;
  }
  attributes_.emplace_back(info, size());
  return attributes_.back();
}

void PointCloud::addAttributes(const std::vector<AttributeInfo>& infos) {
  std::unordered_map<std::string, std::size_t> at;
  for (std::size_t k = 0; k < attributes_.size(); ++k) at.emplace(attributes_[k].name(), k);
  attributes_.reserve(attributes_.size() + infos.size());
  for (const AttributeInfo& info : infos) {
    auto [it, added] = at.emplace(info.name, attributes_.size());
    if (added) attributes_.emplace_back(info, size());
    else if (attributes_[it->second].type() != info.type) attributes_[it->second] = AttributeChannel(info, size());
  }
}

std::int32_t* PointCloud::keepSourceGrid(const std::array<double, 3>& scale, const std::array<double, 3>& offset) {
  grid_.scale = scale;
  grid_.offset = offset;
  grid_.xyz.assign(positions_.size(), 0);
  return grid_.xyz.data();
}

void PointCloud::dropSourceGrid() { grid_ = SourceGrid(); }

void PointCloud::removeAttribute(const std::string& name) {
  for (auto it = attributes_.begin(); it != attributes_.end(); ++it)
    if (it->name() == name) {
      attributes_.erase(it);
      return;
    }
}

void PointCloud::retainAttributes(const std::vector<std::string>& names) {
  attributes_.erase(std::remove_if(attributes_.begin(), attributes_.end(),
                                   [&](const AttributeChannel& a) {
                                     return std::find(names.begin(), names.end(), a.name()) == names.end();
                                   }),
                    attributes_.end());
}

PointCloud PointCloud::subset(const std::vector<std::uint32_t>& indices) const {
  PointCloud out;
  out.origin_ = origin_;
  out.header_ = header_;
  out.positions_.resize(3 * indices.size());
  for (std::size_t k = 0; k < indices.size(); ++k)
    for (int d = 0; d < 3; ++d) out.positions_[3 * k + d] = positions_[3 * std::size_t(indices[k]) + d];
  for (const auto& a : attributes_) out.attributes_.push_back(a.gather(indices));
  if (hasSourceGrid()) {
    out.grid_.scale = grid_.scale;
    out.grid_.offset = grid_.offset;
    out.grid_.xyz.resize(3 * indices.size());
    for (std::size_t k = 0; k < indices.size(); ++k)
      for (int d = 0; d < 3; ++d) out.grid_.xyz[3 * k + d] = grid_.xyz[3 * std::size_t(indices[k]) + d];
  }
  return out;
}

namespace {

// Whether `b`'s points can be copied into `a` record by record.
bool sameLayout(const PointCloud& a, const PointCloud& b) {
  bool same = b.origin() == a.origin() && b.attributes().size() == a.attributes().size() && a.sourceGrid().empty() &&
              !b.hasSourceGrid();
  for (std::size_t i = 0; same && i < a.attributes().size(); ++i)
    same = a.attributes()[i].name() == b.attributes()[i].name() && a.attributes()[i].type() == b.attributes()[i].type();
  return same;
}

}  // namespace

void PointCloud::append(const PointCloud& other, const std::vector<std::uint32_t>& indices) {
  if (!sameLayout(*this, other)) throw Error("point cloud: appended points differ in origin, channels or source grid (internal)");
  const std::size_t n = size();
  positions_.resize(3 * (n + indices.size()));
  for (std::size_t k = 0; k < indices.size(); ++k)
    for (int d = 0; d < 3; ++d) positions_[3 * (n + k) + d] = other.positions_[3 * std::size_t(indices[k]) + d];
  for (std::size_t a = 0; a < attributes_.size(); ++a) {
    const std::size_t bytes = scalarSize(attributes_[a].type());
    attributes_[a].resize(n + indices.size());
    std::byte* to = attributes_[a].bytes() + n * bytes;
    const std::byte* from = other.attributes_[a].bytes();
    for (std::size_t k = 0; k < indices.size(); ++k) std::memcpy(to + k * bytes, from + std::size_t(indices[k]) * bytes, bytes);
  }
}

void PointCloud::place(const PointCloud& other, const std::vector<std::uint32_t>& at) {
  if (!sameLayout(*this, other) || at.size() != other.size())
    throw Error("point cloud: placed points differ in origin, channels, source grid or count (internal)");
  const std::size_t n = size();
  for (const std::uint32_t i : at)
    if (i >= n) throw Error("point cloud: a point placed past the cloud's end (internal)");
  for (std::size_t k = 0; k < at.size(); ++k)
    for (int d = 0; d < 3; ++d) positions_[3 * std::size_t(at[k]) + d] = other.positions_[3 * k + d];
  for (std::size_t a = 0; a < attributes_.size(); ++a) {
    const std::size_t bytes = scalarSize(attributes_[a].type());
    std::byte* to = attributes_[a].bytes();
    const std::byte* from = other.attributes_[a].bytes();
    for (std::size_t k = 0; k < at.size(); ++k) std::memcpy(to + std::size_t(at[k]) * bytes, from + k * bytes, bytes);
  }
}

void PointCloud::checkFinite(const std::string& sourceName) const {
  for (std::size_t i = 0; i < positions_.size(); ++i)
    if (!std::isfinite(positions_[i]))
      throwFileError(sourceName, "point " + std::to_string(i / 3) + " has a non-finite " +
                                     "xyz"[i % 3] + " coordinate");
}

}  // namespace dc3dcd
