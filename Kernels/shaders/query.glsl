#version 460
// The query kernel: one invocation per point. Compiled once per method (RQV_METHOD) and dispatch path
// (RQV_RAY_QUERY compute shader, RQV_RAY_PIPELINE ray-generation shader, or neither for bvh).
#extension GL_GOOGLE_include_directive : require

#include "buffers.glsl"
#include "cells.glsl"

#include "method.glsl"

#if defined(RQV_RAY_PIPELINE)
uint queryIndex() { return gl_LaunchIDEXT.y * gl_LaunchSizeEXT.x + gl_LaunchIDEXT.x; }
#else
layout(local_size_x_id = RQV_SC_LOCAL_SIZE) in;
uint queryIndex()
{
  return (gl_WorkGroupID.y * gl_NumWorkGroups.x + gl_WorkGroupID.x) * gl_WorkGroupSize.x + gl_LocalInvocationID.x;
}
#endif

void main()
{
  uint i = queryIndex();
  if (i >= params.queryCount)
    return;
  vec3 p;
  if ((params.flags & RQV_FLAG_ORDERED_QUERIES) != 0u)
  {
    // Invocation i takes the i-th query in spatial order, whose index follows the batch's points; its
    // results go to that index.
    i = UintBuffer(params.queries).v[3u * params.queryCount + i];
    p = params.queries.v[i];
  }
  else
    p = params.queries.v[i];
  vec3 pc = vec3(0.0);
  // A measuring stage (STAGE, never set for answers) stops here, having read the point alone.
  const int cell = STAGE == RQV_STAGE_READ_POINT ? (isinf(p.x) ? 0 : -1) : locate(p, i, pc);
  if (OUTPUT == RQV_OUTPUT_SCALAR)
    params.outValues.v[i] = cell < 0 ? -RQV_INF : sampleScalar(uint(cell), pc);
  else
  {
    params.outCells.v[i] = cell;
    if (OUTPUT == RQV_OUTPUT_PARAMETRIC)
      params.outParametric.v[i] = pc;
  }
}
