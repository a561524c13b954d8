#version 460
// The query order: a counting sort of the query points by their bin along a Morton curve, so that the
// invocations of one subgroup locate neighbouring points and read the same nodes, faces and cells (random
// queries otherwise send each of them down its own path). One pass per compile (RQV_ORDER_PASS):
//   1 count    each point's bin; its rank in the bin from an atomic add on the bin's count
//   2 reduce   one sum per block of RQV_ORDER_BLOCK counts
//   3 sums     the block sums scanned (exclusive), one workgroup
//   4 scan     each block's counts scanned (exclusive) from its block's sum: a bin's first slot
//   5 scatter  each point, with its own index (or the index alone), to its bin's first slot plus its rank
// Kernels/QueryOrder.cpp records them with barriers between; the query kernel then reads the records
// (RQV_FLAG_ORDERED_QUERIES). The order within a bin is the atomics' and does not matter: every result is
// written back to its query's own index.
#extension GL_GOOGLE_include_directive : require
#include "buffer_types.glsl"

layout(push_constant, scalar) uniform QueryOrderBlock
{
  RQV_ORDER_PARAMS;
} params;

layout(local_size_x = RQV_ORDER_GROUP) in;

uint invocation() { return (gl_WorkGroupID.y * gl_NumWorkGroups.x + gl_WorkGroupID.x) * RQV_ORDER_GROUP + gl_LocalInvocationID.x; }
uint workgroup() { return gl_WorkGroupID.y * gl_NumWorkGroups.x + gl_WorkGroupID.x; }

// Bits 0..7 of v spread to every third bit.
uint spreadBits(uint v)
{
  v &= 0xffu;
  v = (v | (v << 8)) & 0x0300f00fu;
  v = (v | (v << 4)) & 0x030c30c3u;
  v = (v | (v << 2)) & 0x09249249u;
  return v;
}

// Points outside the box fall into its border bins, NaN into bin 0: every point has a bin.
uint binOf(vec3 p)
{
  const float last = float((1u << params.bits) - 1u);
  vec3 at = (p - vec3(params.lo[0], params.lo[1], params.lo[2])) * vec3(params.scale[0], params.scale[1], params.scale[2]);
  if (any(isnan(at)))
    at = vec3(0.0);
  const uvec3 q = uvec3(clamp(at, vec3(0.0), vec3(last)));
  return spreadBits(q.x) | (spreadBits(q.y) << 1) | (spreadBits(q.z) << 2);
}

#if RQV_ORDER_PASS == 2 || RQV_ORDER_PASS == 3 || RQV_ORDER_PASS == 4
shared uint partial[RQV_ORDER_GROUP];

// Exclusive scan of one value per invocation across the workgroup (Hillis-Steele over shared memory);
// `total` gets the sum of all of them.
uint workgroupExclusiveScan(uint value, out uint total)
{
  const uint t = gl_LocalInvocationID.x;
  partial[t] = value;
  barrier();
  for (uint offset = 1u; offset < RQV_ORDER_GROUP; offset <<= 1)
  {
    const uint add = t >= offset ? partial[t - offset] : 0u;
    barrier();
    partial[t] += add;
    barrier();
  }
  total = partial[RQV_ORDER_GROUP - 1u];
  return partial[t] - value;
}

// One block of RQV_ORDER_BLOCK entries of `data` from `first` (entries at or beyond `end` count as 0),
// each invocation taking RQV_ORDER_PER_INVOCATION consecutive ones. write: replaces them by their
// exclusive prefix sums plus `offset`. Returns the block's sum.
uint scanBlock(UintBuffer data, uint first, uint end, uint offset, bool write)
{
  const uint from = first + gl_LocalInvocationID.x * RQV_ORDER_PER_INVOCATION;
  uint values[RQV_ORDER_PER_INVOCATION];
  uint own = 0u;
  for (uint k = 0u; k < RQV_ORDER_PER_INVOCATION; ++k)
  {
    values[k] = from + k < end ? data.v[from + k] : 0u;
    own += values[k];
  }
  uint total;
  uint running = workgroupExclusiveScan(own, total) + offset;
  if (write)
    for (uint k = 0u; k < RQV_ORDER_PER_INVOCATION; ++k)
      if (from + k < end)
      {
        data.v[from + k] = running;
        running += values[k];
      }
  return total;
}
#endif

void main()
{
  const uint binCount = 1u << (3u * params.bits);
#if RQV_ORDER_PASS == 1
  const uint i = invocation();
  if (i < params.pointCount)
    params.slots.v[i] = atomicAdd(params.counts.v[binOf(params.points.v[i])], 1u);
#elif RQV_ORDER_PASS == 2
  const uint block = workgroup();
  if (block >= params.blockCount)
    return;
  const uint total = scanBlock(params.counts, block * RQV_ORDER_BLOCK, binCount, 0u, false);
  if (gl_LocalInvocationID.x == 0u)
    params.blockSums.v[block] = total;
#elif RQV_ORDER_PASS == 3
  scanBlock(params.blockSums, 0u, params.blockCount, 0u, true);
#elif RQV_ORDER_PASS == 4
  const uint block = workgroup();
  if (block >= params.blockCount)
    return;
  scanBlock(params.counts, block * RQV_ORDER_BLOCK, binCount, params.blockSums.v[block], true);
#elif RQV_ORDER_PASS == 5
  const uint i = invocation();
  if (i >= params.pointCount)
    return;
  const vec3 p = params.points.v[i];
  const uint slot = params.counts.v[binOf(p)] + params.slots.v[i];
  params.ordered.v[slot] = i;
#else
#error "RQV_ORDER_PASS names no pass"
#endif
}
