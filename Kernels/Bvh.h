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

// Builds over boxes that are already in spatial (Morton) order: every node covers a contiguous range of
// that order, so leaves need no index array (a leaf is `count` cells from `leftOrFirst`). Splits are
// chosen by the surface-area heuristic among all positions in the range; depth is capped so the kernel's
// fixed stack always suffices.
std::vector<gpu::BvhNode> buildBvh(const std::vector<Box>& boxes, unsigned maxLeafSize = 4);

constexpr unsigned kBvhMaxDepth = 60;

} // namespace rqv
