// Buffer declarations, specialisation constants and push constants every kernel shares.
#ifndef RQV_BUFFERS_GLSL
#define RQV_BUFFERS_GLSL

#extension GL_EXT_buffer_reference : require
#extension GL_EXT_scalar_block_layout : require
#extension GL_GOOGLE_include_directive : require

// Forward declarations: shared.h's structures and push constants refer to these.
layout(buffer_reference) buffer Vec3Buffer;
layout(buffer_reference) buffer Vec4Buffer;
layout(buffer_reference) buffer FloatBuffer;
layout(buffer_reference) buffer IntBuffer;
layout(buffer_reference) buffer UintBuffer;
layout(buffer_reference) buffer BvhPairBuffer;
layout(buffer_reference) buffer FaceGroupBuffer;
layout(buffer_reference) buffer BilinearQuadBuffer;
layout(buffer_reference) buffer RenderFrameBuffer;
layout(buffer_reference) buffer BvhStartGridBuffer;

#include "shared.h"

layout(buffer_reference, scalar, buffer_reference_align = 4) buffer Vec3Buffer { vec3 v[]; };
layout(buffer_reference, scalar, buffer_reference_align = 4) buffer FloatBuffer { float v[]; };
layout(buffer_reference, scalar, buffer_reference_align = 4) buffer Vec4Buffer { vec4 v[]; };
layout(buffer_reference, scalar, buffer_reference_align = 4) buffer IntBuffer { int v[]; };
layout(buffer_reference, scalar, buffer_reference_align = 4) buffer UintBuffer { uint v[]; };
layout(buffer_reference, scalar, buffer_reference_align = 16) buffer BvhPairBuffer { BvhPair v[]; };
layout(buffer_reference, scalar, buffer_reference_align = 4) buffer FaceGroupBuffer { FaceGroup v[]; };
layout(buffer_reference, scalar, buffer_reference_align = 4) buffer BilinearQuadBuffer { BilinearQuad v[]; };

layout(buffer_reference, scalar, buffer_reference_align = 8) buffer RenderFrameBuffer { RenderFrame f; };
layout(buffer_reference, scalar, buffer_reference_align = 4) buffer BvhStartGridBuffer
{
  BvhStartGridHeader header;
  uint starts[];
};

layout(constant_id = RQV_SC_HAS_TETRA) const bool HAS_TETRA = true;
layout(constant_id = RQV_SC_HAS_PYRAMID) const bool HAS_PYRAMID = true;
layout(constant_id = RQV_SC_HAS_WEDGE) const bool HAS_WEDGE = true;
layout(constant_id = RQV_SC_HAS_HEX) const bool HAS_HEX = true;
layout(constant_id = RQV_SC_CELL_STRIDE) const uint CELL_STRIDE = 0;
layout(constant_id = RQV_SC_OUTPUT) const uint OUTPUT = RQV_OUTPUT_CELL_ID;
layout(constant_id = RQV_SC_CELL_SCALARS) const bool CELL_SCALARS = false;
layout(constant_id = RQV_SC_BILINEAR) const bool BILINEAR = false;
layout(constant_id = RQV_SC_FINAL_TEST) const bool FINAL_TEST = true;

layout(push_constant, scalar) uniform QueryParamsBlock
{
  RQV_QUERY_PARAMS;
} params;

#define RQV_INF uintBitsToFloat(0x7f800000u)

vec3 meshVertex(uint point) { return params.vertices.v[point]; }

uint cellFirstIndex(uint cell)
{
  return CELL_STRIDE != 0 ? cell * CELL_STRIDE : params.cellOffsets.v[cell];
}

uint cellPointCount(uint cell)
{
  return CELL_STRIDE != 0 ? CELL_STRIDE : params.cellOffsets.v[cell + 1] - params.cellOffsets.v[cell];
}

uint cellPoint(uint first, uint k) { return params.cellIndices.v[first + k]; }

#endif
