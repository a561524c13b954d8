// Buffer declarations, specialisation constants and push constants every kernel shares.
#ifndef RQV_BUFFERS_GLSL
#define RQV_BUFFERS_GLSL

#extension GL_GOOGLE_include_directive : require

#include "buffer_types.glsl"

layout(constant_id = RQV_SC_HAS_TETRA) const bool HAS_TETRA = true;
layout(constant_id = RQV_SC_HAS_PYRAMID) const bool HAS_PYRAMID = true;
layout(constant_id = RQV_SC_HAS_WEDGE) const bool HAS_WEDGE = true;
layout(constant_id = RQV_SC_HAS_HEX) const bool HAS_HEX = true;
layout(constant_id = RQV_SC_CELL_STRIDE) const uint CELL_STRIDE = 0;
layout(constant_id = RQV_SC_OUTPUT) const uint OUTPUT = RQV_OUTPUT_CELL_ID;
layout(constant_id = RQV_SC_CELL_SCALARS) const bool CELL_SCALARS = false;
layout(constant_id = RQV_SC_BILINEAR) const bool BILINEAR = false;
layout(constant_id = RQV_SC_FINAL_TEST) const bool FINAL_TEST = true;
layout(constant_id = RQV_SC_STAGE) const uint STAGE = RQV_STAGE_FULL;
layout(constant_id = RQV_SC_BVH_WIDTH) const uint BVH_WIDTH = 2;
layout(constant_id = RQV_SC_TET_CORNERS) const bool TET_CORNERS = false;
layout(constant_id = RQV_SC_COMPONENTS) const uint COMPONENTS = 1;
layout(constant_id = RQV_SC_BLEND) const uint BLEND = RQV_BLEND_COMPOSITE;
layout(constant_id = RQV_SC_CLIPPING) const bool CLIPPING = false;
layout(constant_id = RQV_SC_SHADE) const bool SHADE = false;
layout(constant_id = RQV_SC_GRADIENT_OPACITY) const bool GRADIENT_OPACITY = false;

layout(push_constant, scalar) uniform QueryParamsBlock
{
  RQV_QUERY_PARAMS;
} params;

#define RQV_INF uintBitsToFloat(0x7f800000u)

// Loaded whole before the swizzle: glslang marks `v[point].xyz` as 4-byte aligned (the component's
// alignment), and a GPU's compiler then reads the point as four words instead of one 16-byte load.
vec3 meshVertex(uint point)
{
  const vec4 v = params.vertices.v[point];
  return v.xyz;
}

uint cellFirstIndex(uint cell)
{
  return CELL_STRIDE != 0 ? cell * CELL_STRIDE : params.cellOffsets.v[cell];
}

uint cellPointCount(uint cell)
{
  return CELL_STRIDE != 0 ? CELL_STRIDE : params.cellOffsets.v[cell + 1] - params.cellOffsets.v[cell];
}

uint cellPoint(uint first, uint k) { return params.cellIndices.v[first + k]; }

// A tet's four point ids from its first index: one 16-byte load where every cell is a tet (a stride of 4,
// so first is a multiple of 4), else four.
uvec4 tetPoints(uint first)
{
  if (CELL_STRIDE == 4u)
    return TetIndexBuffer(params.cellIndices).v[first >> 2];
  return uvec4(cellPoint(first, 0), cellPoint(first, 1), cellPoint(first, 2), cellPoint(first, 3));
}

#endif
