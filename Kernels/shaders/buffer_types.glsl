// The buffer reference types every kernel reads through, and shared.h with them (the structures and
// push constant layouts refer to these types). The query order's passes include this alone.
#ifndef RQV_BUFFER_TYPES_GLSL
#define RQV_BUFFER_TYPES_GLSL

#extension GL_EXT_buffer_reference : require
#extension GL_EXT_scalar_block_layout : require

// Forward declarations: shared.h's structures and push constants refer to these.
layout(buffer_reference) buffer Vec3Buffer;
layout(buffer_reference) buffer PointBuffer;
layout(buffer_reference) buffer TetIndexBuffer;
layout(buffer_reference) buffer Vec4Buffer;
layout(buffer_reference) buffer FloatBuffer;
layout(buffer_reference) buffer IntBuffer;
layout(buffer_reference) buffer UintBuffer;
layout(buffer_reference) buffer BvhPairBuffer;
layout(buffer_reference) buffer FaceGroupBuffer;
layout(buffer_reference) buffer BilinearQuadBuffer;
layout(buffer_reference) buffer RenderFrameBuffer;
layout(buffer_reference) buffer BvhStartGridBuffer;
layout(buffer_reference) buffer TetCornerBuffer;

#include "shared.h"

// The mesh, the trees and the start grid (below) are read-only and alias no output: declared so (readonly
// restrict), a driver may load them through its read-only data path.
layout(buffer_reference, scalar, buffer_reference_align = 4) buffer Vec3Buffer { vec3 v[]; };
layout(buffer_reference, scalar, buffer_reference_align = 4) buffer FloatBuffer { float v[]; };
layout(buffer_reference, scalar, buffer_reference_align = 16) readonly restrict buffer Vec4Buffer { vec4 v[]; }; // whole buffers only
layout(buffer_reference, scalar, buffer_reference_align = 4) buffer IntBuffer { int v[]; };
layout(buffer_reference, scalar, buffer_reference_align = 4) buffer UintBuffer { uint v[]; };
// The mesh's points, 16 bytes each (SharedBuffers::vertices), and a tets-only mesh's point ids, a cell's
// four in one 16-byte load.
layout(buffer_reference, scalar, buffer_reference_align = 16) readonly restrict buffer PointBuffer { vec4 v[]; };
layout(buffer_reference, scalar, buffer_reference_align = 16) readonly restrict buffer TetIndexBuffer { uvec4 v[]; };
// A mesh of tets only, with BuildOptions::tetCorners: each tet's four corners (12 floats) in cell order.
layout(buffer_reference, scalar, buffer_reference_align = 16) readonly restrict buffer TetCornerBuffer { vec4 v[]; };
layout(buffer_reference, scalar, buffer_reference_align = 16) readonly restrict buffer BvhPairBuffer { BvhPair v[]; };
// bvh's wide tree (shared.h's BvhQuad): four words a node, in the bvhPairs slot.
layout(buffer_reference, scalar, buffer_reference_align = 16) readonly restrict buffer BvhQuadBuffer { uvec4 v[]; };
layout(buffer_reference, scalar, buffer_reference_align = 4) readonly restrict buffer FaceGroupBuffer { FaceGroup v[]; };
layout(buffer_reference, scalar, buffer_reference_align = 4) readonly restrict buffer BilinearQuadBuffer { BilinearQuad v[]; };

layout(buffer_reference, scalar, buffer_reference_align = 8) buffer RenderFrameBuffer { RenderFrame f; };
layout(buffer_reference, scalar, buffer_reference_align = 4) readonly restrict buffer BvhStartGridBuffer
{
  BvhStartGridHeader header;
  uint starts[];
};

#endif
