// bvh: the paper's software reference (cuda-bvh). Depth-first traversal of a BVH over cell boxes, read
// as pairs of children (one 64-byte record a step) or, with BVH_WIDTH 4, as nodes of four children with
// quantized boxes (one 64-byte record for two levels, as the paper's four-wide tree); point-in-cell tests
// at the leaves; the first cell that holds p wins. Needs no ray-tracing hardware or driver support: the
// fallback on every device.

// Deep enough for the builder's depth limit (BvhBuilder caps depth at 60).
#define RQV_BVH_STACK 64

layout(local_size_x_id = RQV_SC_LOCAL_SIZE) in;

// Without `&&`, whose short circuit glslang writes as branches: one mask of the six comparisons.
bool boxHolds(BvhChild c, vec3 p)
{
  const uvec3 held = uvec3(greaterThanEqual(p, c.lo)) & uvec3(lessThanEqual(p, c.hi));
  return (held.x & held.y & held.z) != 0u;
}

// Pair `pair` as four 16-byte words (shared.h's BvhPair: lo, index, hi, count a child), so that the driver
// sees four aligned 16-byte loads rather than a structure of three-float members to take apart.
BvhPair loadPair(uint pair)
{
  BvhQuadBuffer words = BvhQuadBuffer(params.bvhPairs);
  const uvec4 a = words.v[4u * pair], b = words.v[4u * pair + 1u];
  const uvec4 c = words.v[4u * pair + 2u], d = words.v[4u * pair + 3u];
  BvhPair n;
  n.child[0].lo = uintBitsToFloat(a.xyz);
  n.child[0].index = a.w;
  n.child[0].hi = uintBitsToFloat(b.xyz);
  n.child[0].count = b.w;
  n.child[1].lo = uintBitsToFloat(c.xyz);
  n.child[1].index = c.w;
  n.child[1].hi = uintBitsToFloat(d.xyz);
  n.child[1].count = d.w;
  return n;
}

// How far p lies outside the box along its worst axis, doubled: below 0 inside, the more so the deeper.
// Where both children's boxes hold p, the one that holds it deeper more likely holds its cell, and taking
// it first ends more traversals early. Without the division by the extent of the measure before (how
// centrally the box holds p), which met a few more pairs: on a GPU the two ran as fast, and this one is
// simpler.
float outsideBy(vec3 lo, vec3 hi, vec3 p)
{
  const vec3 d = abs(2.0 * p - (lo + hi)) - (hi - lo);
  return max(max(d.x, d.y), d.z);
}

// The first of a leaf's `count` cells from `first` that holds p, -1 if none (either tree's leaves).
int leafCell(uint first, uint count, vec3 p, inout vec3 pc)
{
  if (STAGE == RQV_STAGE_BOXES)
    return int(first); // a measuring stage: the traversal without its cell tests
  for (uint cell = first; cell < first + count; ++cell)
    if (pointInCell(cell, p, pc))
      return int(cell);
  return -1;
}

// The traversal from pair `root` down: every cell that may hold p must lie in its subtree (0: the whole
// tree; the ray marcher passes a deeper one, RenderFrame::occupancyStarts). Two loops, as Aila and Laine's
// while-while: the inner one only walks pairs until this invocation has a leaf that holds p; the leaf's
// cell tests, the costly part, then run for every invocation of a subgroup at once rather than each while
// the others wait on it.
int locateBelowPairs(vec3 p, uint root, out vec3 pc)
{
  pc = vec3(0.0);
  uint stack[RQV_BVH_STACK];
  int top = 0;
  uint pair = root;
  // A pair holding p in both of its leaves: the second waits here while the first is tested.
  BvhChild pending;
  pending.count = 0u;
  for (;;)
  {
    BvhChild leaf;
    leaf.count = 0u;
    while (leaf.count == 0u)
    {
      if (pending.count != 0u)
      {
        leaf = pending;
        pending.count = 0u;
        break;
      }
      if (pair == RQV_BVH_NO_CELL)
      {
        if (top == 0)
          return -1;
        --top;
        pair = stack[top];
      }
      const BvhPair n = loadPair(pair);
      const bool in0 = boxHolds(n.child[0], p), in1 = boxHolds(n.child[1], p);
      // Leaves are tested in the order met, before the walk goes deeper.
      if (in0 && n.child[0].count != 0u)
        leaf = n.child[0];
      if (in1 && n.child[1].count != 0u)
      {
        if (leaf.count != 0u)
          pending = n.child[1];
        else
          leaf = n.child[1];
      }
      const bool down0 = in0 && n.child[0].count == 0u, down1 = in1 && n.child[1].count == 0u;
      if (down0 && down1)
      {
        const bool firstIsNearer = outsideBy(n.child[0].lo, n.child[0].hi, p) <= outsideBy(n.child[1].lo, n.child[1].hi, p);
        const uint later = firstIsNearer ? n.child[1].index : n.child[0].index;
        stack[top] = later;
        ++top;
        pair = firstIsNearer ? n.child[0].index : n.child[1].index;
      }
      else if (down0 || down1)
        pair = down0 ? n.child[0].index : n.child[1].index;
      else
        pair = RQV_BVH_NO_CELL;
    }
    const int cell = leafCell(leaf.index, leaf.count, p, pc);
    if (cell >= 0)
      return cell;
  }
}

// The wide tree's stack: a node leaves at most three of its children waiting, along a path no longer than
// the binary tree's depth limit.
#define RQV_BVH_QUAD_STACK 184

bool isLeafRef(uint ref) { return (ref & RQV_BVH_LEAF) != 0u; }

// The same walk over the wide tree from node `root`: per node the four children's boxes are decoded from
// their bytes (origin + q * step, as Bvh.cpp's quadBvh checked they hold the children) and tested at once.
// Leaves met are tested before the walk goes deeper, the held inner child that holds p deepest goes next,
// the others wait on the stack.
int locateBelowQuads(vec3 p, uint root, out vec3 pc)
{
  pc = vec3(0.0);
  BvhQuadBuffer tree = BvhQuadBuffer(params.bvhPairs);
  uint stack[RQV_BVH_QUAD_STACK];
  int top = 0;
  uint ref = root;
  const uvec4 bytes = uvec4(0u, 8u, 16u, 24u);
  for (;;)
  {
    uint leaf = RQV_BVH_NO_CELL;
    while (leaf == RQV_BVH_NO_CELL)
    {
      if (ref == RQV_BVH_NO_CELL)
      {
        if (top == 0)
          return -1;
        ref = stack[--top];
      }
      if (isLeafRef(ref))
      {
        leaf = ref;
        ref = RQV_BVH_NO_CELL;
        break;
      }
      const uvec4 frame = tree.v[4u * ref], bounds = tree.v[4u * ref + 1u], more = tree.v[4u * ref + 2u];
      const uvec4 children = tree.v[4u * ref + 3u];
      const vec3 origin = uintBitsToFloat(frame.xyz);
      const vec3 step = uintBitsToFloat(((uvec3(frame.w) >> uvec3(0u, 8u, 16u)) & 255u) << 23);
      const vec4 lox = fma(vec4((uvec4(bounds.x) >> bytes) & 255u), vec4(step.x), vec4(origin.x));
      const vec4 loy = fma(vec4((uvec4(bounds.y) >> bytes) & 255u), vec4(step.y), vec4(origin.y));
      const vec4 loz = fma(vec4((uvec4(bounds.z) >> bytes) & 255u), vec4(step.z), vec4(origin.z));
      const vec4 hix = fma(vec4((uvec4(bounds.w) >> bytes) & 255u), vec4(step.x), vec4(origin.x));
      const vec4 hiy = fma(vec4((uvec4(more.x) >> bytes) & 255u), vec4(step.y), vec4(origin.y));
      const vec4 hiz = fma(vec4((uvec4(more.y) >> bytes) & 255u), vec4(step.z), vec4(origin.z));
      const uvec4 held = ((uvec4(frame.w >> 24) >> uvec4(0u, 1u, 2u, 3u)) & 1u) &
        uvec4(greaterThanEqual(vec4(p.x), lox)) & uvec4(greaterThanEqual(vec4(p.y), loy)) &
        uvec4(greaterThanEqual(vec4(p.z), loz)) & uvec4(lessThanEqual(vec4(p.x), hix)) &
        uvec4(lessThanEqual(vec4(p.y), hiy)) & uvec4(lessThanEqual(vec4(p.z), hiz));
      // How far p lies outside each child's box (outsideBy), for the inner ones.
      const vec4 dx = abs(2.0 * p.x - (lox + hix)) - (hix - lox);
      const vec4 dy = abs(2.0 * p.y - (loy + hiy)) - (hiy - loy);
      const vec4 dz = abs(2.0 * p.z - (loz + hiz)) - (hiz - loz);
      const vec4 off = max(max(dx, dy), dz);
      uint next = RQV_BVH_NO_CELL;
      float nextOff = 0.0;
      for (int k = 0; k < 4; ++k)
        if (held[k] != 0u && !isLeafRef(children[k]))
        {
          if (next == RQV_BVH_NO_CELL || off[k] < nextOff)
          {
            if (next != RQV_BVH_NO_CELL)
              stack[top++] = next;
            next = children[k];
            nextOff = off[k];
          }
          else
            stack[top++] = children[k];
        }
      for (int k = 0; k < 4; ++k)
        if (held[k] != 0u && isLeafRef(children[k]))
        {
          if (leaf == RQV_BVH_NO_CELL)
          {
            // The leaves first: the walk goes deeper only after them.
            if (next != RQV_BVH_NO_CELL)
              stack[top++] = next;
            next = RQV_BVH_NO_CELL;
            leaf = children[k];
          }
          else
            stack[top++] = children[k];
        }
      ref = next;
    }
    const int cell = leafCell(leaf & RQV_BVH_LEAF_FIRST_MASK, ((leaf >> RQV_BVH_LEAF_COUNT_SHIFT) & 7u) + 1u, p, pc);
    if (cell >= 0)
      return cell;
  }
}

int locateBelow(vec3 p, uint root, out vec3 pc)
{
  return BVH_WIDTH == 4u ? locateBelowQuads(p, root, pc) : locateBelowPairs(p, root, pc);
}

// The start grid (shared.h's BvhStartGridHeader) in the push constants' face-group slot, which bvh does not
// otherwise use. A resolution of 0 means no grid: every query starts at the root.
BvhStartGridBuffer startGrid() { return BvhStartGridBuffer(params.faceGroups); }

int locate(vec3 p, uint query, out vec3 pc)
{
  BvhStartGridBuffer grid = startGrid();
  const uint packed = grid.header.resolution;
  if (packed == 0u)
    return STAGE == RQV_STAGE_START ? 0 : locateBelow(p, 0u, pc);
  pc = vec3(0.0);
  const uvec3 resolution = uvec3(packed & 1023u, (packed >> 10) & 1023u, packed >> 20);
  const vec3 at = (p - grid.header.lo) * grid.header.scale;
  if (!all(greaterThanEqual(at, vec3(0.0))) || !all(lessThan(at, vec3(resolution))))
    return -1; // outside every cell's box (or NaN)
  const uvec3 voxel = min(uvec3(at), resolution - 1u);
  const uint start = grid.starts[voxel.x + resolution.x * (voxel.y + resolution.y * voxel.z)];
  if (STAGE == RQV_STAGE_START)
    return start == RQV_BVH_NO_CELL ? -1 : 0; // a measuring stage: the lookup alone
  return start == RQV_BVH_NO_CELL ? -1 : locateBelow(p, start, pc);
}
