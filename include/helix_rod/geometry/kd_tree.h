/**
 * @file kd_tree.h
 * @brief A small static k-d tree for k-nearest-neighbour queries in a few dimensions (the atlas of
 * equilibria/clamped_search.h). ROS-free, header only, no dependencies beyond the standard library.
 *
 * Built once from a point set (float coordinates, Euclidean metric), then queried from any number of threads
 * (queries are const and allocate only into the caller's output vector). Leaves hold at most kLeaf points; every
 * node keeps the bounding box of its points, so a query visits a subtree only when that box is closer than the
 * current k-th nearest point (exact k nearest, ties broken arbitrarily). Points are stored in tree order.
 */
#pragma once

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <utility>
#include <vector>

namespace helix_rod::core {

/// Static k-d tree over D-dimensional float points, each with a 32-bit id; exact k-nearest queries.
template <int D>
class KdTree {
 public:
  using Point = std::array<float, D>;
  /// (squared Euclidean distance, id) of one neighbour.
  using Neighbour = std::pair<float, std::uint32_t>;

  /// Builds the tree over @p points with ids @p ids (same size; an id is returned by knn for its point).
  void build(std::vector<Point> points, std::vector<std::uint32_t> ids) {
    nodes_.clear();
    points_.clear();
    ids_.clear();
    const std::size_t n = std::min(points.size(), ids.size());
    if (n == 0) return;
    std::vector<std::uint32_t> order(n);
    for (std::size_t i = 0; i < n; ++i) order[i] = static_cast<std::uint32_t>(i);
    nodes_.reserve(2 * n / kLeaf + 2);
    buildNode(points, &order, 0, n);
    points_.resize(n);
    ids_.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      points_[i] = points[order[i]];
      ids_[i] = ids[order[i]];
    }
  }

  /// Number of points.
  std::size_t size() const { return points_.size(); }

  /// Bytes held (points, ids, nodes).
  std::size_t bytes() const {
    return points_.capacity() * sizeof(Point) + ids_.capacity() * sizeof(std::uint32_t) +
           nodes_.capacity() * sizeof(Node);
  }

  /// The @p k nearest points of @p q into @p out (cleared first), ascending distance; fewer if size() < k.
  void knn(const Point& q, int k, std::vector<Neighbour>* out) const {
    out->clear();
    if (points_.empty() || k <= 0) return;
    out->reserve(static_cast<std::size_t>(k));
    search(0, q, static_cast<std::size_t>(k), out);
    std::sort_heap(out->begin(), out->end());
  }

 private:
  static constexpr std::size_t kLeaf = 12;
  struct Node {
    std::uint32_t begin = 0, end = 0;  // range in tree order
    std::int32_t left = -1, right = -1;
    Point lo{}, hi{};
  };

  int buildNode(const std::vector<Point>& pts, std::vector<std::uint32_t>* order, std::size_t b, std::size_t e) {
    Node node;
    node.begin = static_cast<std::uint32_t>(b);
    node.end = static_cast<std::uint32_t>(e);
    node.lo.fill(std::numeric_limits<float>::infinity());
    node.hi.fill(-std::numeric_limits<float>::infinity());
    for (std::size_t i = b; i < e; ++i)
      for (int d = 0; d < D; ++d) {
        node.lo[d] = std::min(node.lo[d], pts[(*order)[i]][d]);
        node.hi[d] = std::max(node.hi[d], pts[(*order)[i]][d]);
      }
    const int idx = static_cast<int>(nodes_.size());
    nodes_.push_back(node);
    if (e - b <= kLeaf) return idx;
    int dim = 0;
    for (int d = 1; d < D; ++d)
      if (node.hi[d] - node.lo[d] > node.hi[dim] - node.lo[dim]) dim = d;
    const std::size_t mid = (b + e) / 2;
    std::nth_element(order->begin() + static_cast<std::ptrdiff_t>(b), order->begin() + static_cast<std::ptrdiff_t>(mid),
                     order->begin() + static_cast<std::ptrdiff_t>(e),
                     [&](std::uint32_t x, std::uint32_t y) { return pts[x][dim] < pts[y][dim]; });
    const int l = buildNode(pts, order, b, mid);
    const int r = buildNode(pts, order, mid, e);
    nodes_[static_cast<std::size_t>(idx)].left = l;
    nodes_[static_cast<std::size_t>(idx)].right = r;
    return idx;
  }

  static float boxDistance(const Node& n, const Point& q) {
    float s = 0.0f;
    for (int d = 0; d < D; ++d) {
      const float t = q[d] < n.lo[d] ? n.lo[d] - q[d] : (q[d] > n.hi[d] ? q[d] - n.hi[d] : 0.0f);
      s += t * t;
    }
    return s;
  }

  // `out` is a max-heap on distance while searching.
  void search(int ni, const Point& q, std::size_t k, std::vector<Neighbour>* out) const {
    const Node& n = nodes_[static_cast<std::size_t>(ni)];
    const float worst = out->size() < k ? std::numeric_limits<float>::infinity() : out->front().first;
    if (boxDistance(n, q) >= worst) return;
    if (n.left < 0) {
      for (std::uint32_t i = n.begin; i < n.end; ++i) {
        float s = 0.0f;
        for (int d = 0; d < D; ++d) {
          const float t = points_[i][d] - q[d];
          s += t * t;
        }
        if (out->size() < k) {
          out->emplace_back(s, ids_[i]);
          std::push_heap(out->begin(), out->end());
        } else if (s < out->front().first) {
          std::pop_heap(out->begin(), out->end());
          out->back() = Neighbour(s, ids_[i]);
          std::push_heap(out->begin(), out->end());
        }
      }
      return;
    }
    const Node& l = nodes_[static_cast<std::size_t>(n.left)];
    const Node& r = nodes_[static_cast<std::size_t>(n.right)];
    const bool left_first = boxDistance(l, q) <= boxDistance(r, q);
    search(left_first ? n.left : n.right, q, k, out);
    search(left_first ? n.right : n.left, q, k, out);
  }

  std::vector<Point> points_;
  std::vector<std::uint32_t> ids_;
  std::vector<Node> nodes_;
};

}  // namespace helix_rod::core
