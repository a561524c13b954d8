// The software BVH of the `bvh` method: binary, over cell boxes, built on the host.
#pragma once

#include "Kernels/shaders/shared.h"

#include <cstdint>
#include <vector>

namespace rqv
{

struct Box
{
  float lo[3];
  float hi[3];
};

// A node of the binary tree as built; the kernel reads the tree as pairs (shared.h's BvhPair).
struct BvhNode
{
  float lo[3];
  std::uint32_t leftOrFirst; // inner: index of the left child (the right one follows); leaf: first cell
  float hi[3];
  std::uint32_t count;       // 0 for inner nodes, else cells in the leaf
};

// Builds over boxes that are already in spatial (Morton) order: every node covers a contiguous range of
// that order, so leaves need no index array (a leaf is `count` cells from `leftOrFirst`). Splits are
// chosen by the surface-area heuristic among all positions in the range; depth is capped so the kernel's
// fixed stack always suffices.
std::vector<BvhNode> buildBvh(const std::vector<Box>& boxes, unsigned maxLeafSize = 4);

// The tree as the kernel reads it: one pair record per inner node, in depth-first order (a parent's
// first child follows it). A tree that is a single leaf becomes one pair with an empty second child.
std::vector<gpu::BvhPair> pairBvh(const std::vector<BvhNode>& nodes);

// The same tree collapsed into nodes of up to four children (shared.h's BvhQuad), in depth-first order
// (a node's first inner child follows it): each binary node's two children, then the child of largest
// surface area replaced by its own two while fewer than four. Child boxes are quantized conservatively: a
// point in a cell's box is in its leaf's decoded box and in every ancestor's. Leaves of at most 8 cells and
// fewer than 2^28 cells in all (std::length_error otherwise). A tree that is a single leaf becomes one node.
std::vector<gpu::BvhQuad> quadBvh(const std::vector<BvhNode>& nodes);

// Whether the wide tree can name the leaves of a tree over `cells` cells with leaves of up to `leafSize`
// (a leaf's first cell in 28 bits, its count in 3).
constexpr bool quadBvhTakes(std::size_t cells, std::size_t leafSize)
{
  return cells <= RQV_BVH_LEAF_FIRST_MASK && leafSize <= 8;
}
// A wide node's leaf reference (RQV_BVH_LEAF | ...): its first cell and its count of cells.
constexpr std::uint32_t quadLeafFirst(std::uint32_t ref) { return ref & RQV_BVH_LEAF_FIRST_MASK; }
constexpr std::uint32_t quadLeafCount(std::uint32_t ref) { return ((ref >> RQV_BVH_LEAF_COUNT_SHIFT) & 7u) + 1; }

// Child k of a wide node, decoded as the kernel decodes it (methods/bvh.glsl): whether it exists, its box,
// and its reference (a node index, or RQV_BVH_LEAF | ...).
struct QuadChild
{
  bool exists = false;
  Box box{};
  std::uint32_t ref = 0;
};
QuadChild quadChild(const gpu::BvhQuad& node, int k);

// For each range [first[i], last[i]] of cells, the deepest pair whose subtree holds every cell of the
// range (0, the root, where none below does; for an empty range, first > last, 0 too). A traversal that
// starts at that pair meets every leaf holding such a cell, as one from the root does, in the same order
// (cells are in the tree's order, so a subtree holds a contiguous range of them).
std::vector<std::uint32_t> deepestPairsHolding(const std::vector<gpu::BvhPair>& pairs,
  const std::vector<std::uint32_t>& first, const std::vector<std::uint32_t>& last);

// Per voxel of `grid`, the deepest pair holding every cell whose box touches it (`boxes` in the tree's
// order), RQV_BVH_NO_CELL where none does: bvh's start grid below, and the ray marcher's starts over its
// occupancy grid (RenderFrame::occupancyStarts).
// The same for the wide tree: the deepest node (its index) holding each range.
std::vector<std::uint32_t> deepestQuadsHolding(const std::vector<gpu::BvhQuad>& quads,
  const std::vector<std::uint32_t>& first, const std::vector<std::uint32_t>& last);

struct BoxGrid;
std::vector<std::uint32_t> startsPerVoxel(const std::vector<gpu::BvhPair>& pairs, const BoxGrid& grid, const std::vector<Box>& boxes);
std::vector<std::uint32_t> startsPerVoxel(const std::vector<gpu::BvhQuad>& quads, const BoxGrid& grid, const std::vector<Box>& boxes);

// bvh's start grid: over the box of `boxes` (the cells in the tree's order), grown a little, about
// `cellsPerVoxel` cells a voxel (at most 1023 a side, 2^24 in all); per voxel the deepest pair holding every
// cell whose box touches it, RQV_BVH_NO_CELL where no box does. A point query starts at its voxel's pair,
// not at the root, and ends at once in an empty voxel or outside the grid; it meets the same leaves in the
// same order, so its answer is the same.
struct BvhStartGrid
{
  gpu::BvhStartGridHeader header{}; // zeros: resolution 0, no grid
  std::vector<std::uint32_t> starts;

  // The pair a query for p (recentred, float) starts at, mapped as methods/bvh.glsl maps it:
  // RQV_BVH_NO_CELL outside the grid, for NaN and in an empty voxel; 0 without a grid.
  std::uint32_t startOf(const float p[3]) const;
};
BvhStartGrid buildBvhStartGrid(const std::vector<gpu::BvhPair>& pairs, const std::vector<Box>& boxes, double cellsPerVoxel = 4);
// Over the wide tree: per voxel the deepest node.
BvhStartGrid buildBvhStartGrid(const std::vector<gpu::BvhQuad>& quads, const std::vector<Box>& boxes, double cellsPerVoxel = 4);

constexpr unsigned kBvhMaxDepth = 60;

} // namespace rqv
