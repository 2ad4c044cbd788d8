#include "harness/perception/occupancy_octree.h"

#include <octomap/OcTree.h>

#include <algorithm>
#include <cstdio>
#include <sstream>
#include <tuple>

#include "core/error.h"
#include "core/rng.h"
#include "harness/perception/internal/octree_from_tree.h"

namespace horti::perception {
namespace {

constexpr char kHeader[] = "# Octomap OcTree binary file";
constexpr unsigned kTreeDepth = 16;  // OctoMap's fixed depth

// Walks one node of OctoMap's binary encoding (2 bits per child: 00 unknown, 01 occupied leaf,
// 10 free leaf, 11 inner node, whose children follow depth first). Returns false when the data
// ends early or nests deeper than the tree can.
bool SkipNode(const std::string& data, size_t& at, unsigned depth) {
  if (depth >= kTreeDepth || at + 2 > data.size()) return false;
  const unsigned bits = static_cast<unsigned char>(data[at]) |
                        (static_cast<unsigned>(static_cast<unsigned char>(data[at + 1])) << 8);
  at += 2;
  for (unsigned child = 0; child < 8; ++child) {
    if (((bits >> (2 * child)) & 3u) == 3u && !SkipNode(data, at, depth + 1)) return false;
  }
  return true;
}

// The parsed text header: OctoMap writes "# Octomap OcTree binary file", comment lines, then
// "id OcTree", "size <nodes>", "res <metres>" and "data", each on its own line.
struct Header {
  double resolution_m = 0;
  long long nodes = -1;
  size_t data_offset = 0;
};

Header ParseHeader(const std::string& bytes, const std::string& source) {
  auto fail = [&](const std::string& problem) -> Header {
    throw InputError(source, "", "not an OctoMap binary tree: " + problem);
  };
  if (bytes.compare(0, sizeof(kHeader) - 1, kHeader) != 0)
    return fail(std::string("the first line is not '") + kHeader + "'");
  Header h;
  std::string id;
  size_t at = bytes.find('\n');
  while (at != std::string::npos) {
    const size_t end = bytes.find('\n', at + 1);
    if (end == std::string::npos) break;
    const std::string line = bytes.substr(at + 1, end - at - 1);
    at = end;
    if (line.empty() || line[0] == '#') continue;
    std::istringstream in(line);
    std::string key;
    in >> key;
    if (key == "data") {
      if (id != "OcTree") return fail("id is '" + id + "', expected 'OcTree'");
      if (!(h.resolution_m > 0)) return fail("no positive 'res' line");
      if (h.nodes < 0) return fail("no 'size' line");
      h.data_offset = end + 1;
      return h;
    }
    if (key == "id") {
      in >> id;
    } else if (key == "res") {
      in >> h.resolution_m;
    } else if (key == "size") {
      in >> h.nodes;
    } else {
      return fail("unknown header line '" + line + "'");
    }
    if (in.fail()) return fail("malformed header line '" + line + "'");
  }
  return fail("no 'data' line");
}

}  // namespace

struct OccupancyOctree::Impl {
  std::string binary;
  size_t data_offset = 0;
  std::unique_ptr<octomap::OcTree> tree;  // null for the empty octree
};

OccupancyOctree::OccupancyOctree() : impl_(std::make_shared<Impl>()) {}

OccupancyOctree OccupancyOctree::FromBinary(std::string bytes, const std::string& source) {
  const Header header = ParseHeader(bytes, source);
  // OctoMap trusts its input; check the node structure first so that a truncated or corrupted
  // file is an error here and not a read past the end.
  size_t at = header.data_offset;
  const bool complete =
      header.nodes == 0 ? at == bytes.size() : SkipNode(bytes, at, 0) && at == bytes.size();
  if (!complete) {
    throw InputError(source, "",
                     "corrupted OctoMap binary tree (node data ends early, nests too deep or "
                     "has trailing bytes)");
  }
  auto tree = std::make_unique<octomap::OcTree>(header.resolution_m);
  if (header.nodes > 0) {
    std::istringstream in(bytes);
    in.seekg(static_cast<std::streamoff>(header.data_offset));
    tree->readBinaryData(in);
  }
  OccupancyOctree out;
  auto impl = std::make_shared<Impl>();
  impl->binary = std::move(bytes);
  impl->data_offset = header.data_offset;
  impl->tree = std::move(tree);
  out.impl_ = std::move(impl);
  return out;
}

OccupancyOctree OccupancyOctree::FromOccupiedPoints(const std::vector<Eigen::Vector3d>& points_W,
                                                    double resolution_m) {
  HORTI_CHECK(resolution_m > 0, "octree resolution must be > 0");
  octomap::OcTree tree(resolution_m);
  std::vector<octomap::OcTreeKey> keys;
  keys.reserve(points_W.size());
  for (const Eigen::Vector3d& p : points_W) {
    octomap::OcTreeKey key;
    if (tree.coordToKeyChecked(p.x(), p.y(), p.z(), key)) keys.push_back(key);
  }
  // Sorted and unique, so that the tree is built the same way whatever the points' order.
  std::sort(keys.begin(), keys.end(), [](const octomap::OcTreeKey& a, const octomap::OcTreeKey& b) {
    return std::make_tuple(a[0], a[1], a[2]) < std::make_tuple(b[0], b[1], b[2]);
  });
  keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
  for (const octomap::OcTreeKey& key : keys)
    tree.setNodeValue(key, tree.getClampingThresMaxLog(), /*lazy_eval=*/true);
  tree.updateInnerOccupancy();
  return internal::OccupancyOctreeFromTree(tree, "an octree of occupied points");
}

const std::string& OccupancyOctree::binary() const { return impl_->binary; }

std::string_view OccupancyOctree::node_data() const {
  return std::string_view(impl_->binary).substr(impl_->data_offset);
}

std::string OccupancyOctree::Hash() const { return HashOf(impl_->binary); }

std::string OccupancyOctree::HashOf(std::string_view bytes) {
  char buf[17];
  std::snprintf(buf, sizeof(buf), "%016llx", static_cast<unsigned long long>(StableHash(bytes)));
  return buf;
}

bool OccupancyOctree::empty() const { return impl_->tree == nullptr || impl_->tree->size() == 0; }

double OccupancyOctree::resolution_m() const {
  return impl_->tree ? impl_->tree->getResolution() : 0.0;
}

OccupancyOctree::Voxel OccupancyOctree::At(const Eigen::Vector3d& p_W) const {
  if (!impl_->tree) return Voxel::kUnknown;
  octomap::OcTreeKey key;
  if (!impl_->tree->coordToKeyChecked(p_W.x(), p_W.y(), p_W.z(), key)) return Voxel::kUnknown;
  const octomap::OcTreeNode* node = impl_->tree->search(key);
  if (node == nullptr) return Voxel::kUnknown;
  return impl_->tree->isNodeOccupied(node) ? Voxel::kOccupied : Voxel::kFree;
}

size_t OccupancyOctree::OccupiedVoxelCount() const {
  if (!impl_->tree) return 0;
  size_t count = 0;
  for (auto it = impl_->tree->begin_leafs(), end = impl_->tree->end_leafs(); it != end; ++it) {
    if (impl_->tree->isNodeOccupied(*it)) count += size_t{1} << (3 * (kTreeDepth - it.getDepth()));
  }
  return count;
}

namespace internal {

OccupancyOctree OccupancyOctreeFromTree(octomap::OcTree& tree, const std::string& source) {
  std::ostringstream out;
  tree.writeBinary(out);
  return OccupancyOctree::FromBinary(out.str(), source);
}

}  // namespace internal
}  // namespace horti::perception
