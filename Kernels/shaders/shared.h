// Shared between the host (C++) and the kernels (GLSL): constants, specialisation-constant ids, the
// layout of the push constants and of the structures the kernels read. One definition, both sides.
#ifndef RQV_SHARED_H
#define RQV_SHARED_H

#ifdef __cplusplus
#include <cstddef>
#include <cstdint>
#include <glm/glm.hpp>
#include <glm/gtc/type_ptr.hpp>
namespace rqv
{
namespace gpu
{
// GLSL's types on the host side are GLM's, 4-byte aligned as the scalar block layout has them (vec3 is
// 12 bytes), so that each structure below is written once for both sides.
using uint = std::uint32_t;
using glm::ivec2;
using glm::uvec3;
using glm::uvec4;
using glm::vec3;
using glm::vec4;
// A buffer reference is a 64-bit device address on the host side.
#define RQV_REF(type) std::uint64_t
#else
#define RQV_REF(type) type
#endif

// ---- specialisation constants: what the scene holds, so the driver drops what it does not need ----
#define RQV_SC_LOCAL_SIZE 0   // workgroup size of compute kernels
#define RQV_SC_HAS_TETRA 1
#define RQV_SC_HAS_PYRAMID 2
#define RQV_SC_HAS_WEDGE 3
#define RQV_SC_HAS_HEX 4
#define RQV_SC_CELL_STRIDE 5  // 4, 5, 6 or 8 when every cell has that many points; 0 when mixed (offsets)
#define RQV_SC_OUTPUT 6       // RQV_OUTPUT_*
#define RQV_SC_CELL_SCALARS 7 // scalar output reads one value per cell (no interpolation)
#define RQV_SC_BILINEAR 8     // the scene has non-planar quads (bounding tetrahedra, patch test)
#define RQV_SC_FINAL_TEST 9   // face methods: confirm the found cell with a point-in-cell test
#define RQV_SC_STAGE 10      // RQV_STAGE_*: where a measuring run stops the query (QueryOptions::Stage)
#define RQV_SC_BVH_WIDTH 11  // bvh: 2, the tree as pairs (BvhPair); 4, as quantized nodes of four (BvhQuad)
#define RQV_SC_TET_CORNERS 12 // bvh, rt-bvh on tets only: their corners in cell order (BuildOptions::tetCorners), in the faceCells slot
#define RQV_SC_COMPONENTS 13 // the marcher: components per scalar tuple (1 to 4), interleaved
#define RQV_SC_BLEND 14      // the marcher: RQV_BLEND_* (vtkVolumeMapper's blend modes)
#define RQV_SC_CLIPPING 15 // the marcher: whether clipping planes (RenderFrame::clipPlaneCount) cut the rays
#define RQV_MAX_CLIP_PLANES 12 // the mapper's six and the cropping box's six
#define RQV_SC_SHADE 16      // the marcher: shading by the field's gradient (RenderFrame::shade*)
#define RQV_SC_GRADIENT_OPACITY 17 // the marcher: opacity scaled by a function of the gradient's magnitude
#define RQV_SC_COUNT 18

// The marcher's blend modes: vtkVolumeMapper's values.
#define RQV_BLEND_COMPOSITE 0u
#define RQV_BLEND_MAXIMUM 1u
#define RQV_BLEND_MINIMUM 2u
#define RQV_BLEND_AVERAGE 3u
#define RQV_BLEND_ADDITIVE 4u

// Query stages (QueryOptions::Stage): the whole query, or where a measurement of its parts stops it.
#define RQV_STAGE_FULL 0u
#define RQV_STAGE_READ_POINT 1u // read the point, write -1
#define RQV_STAGE_START 2u      // bvh: and look up its start pair (0 where there is one, -1 where none)
#define RQV_STAGE_BOXES 3u      // bvh: and traverse to the first leaf whose box holds it: that leaf's first cell

#define RQV_OUTPUT_CELL_ID 0    // cell id, -1 outside
#define RQV_OUTPUT_SCALAR 1     // interpolated or per-cell scalar, -inf outside
#define RQV_OUTPUT_PARAMETRIC 2 // cell id and VTK parametric coordinates (for probing every array)

// Acceleration structures are split into groups of at most 2^20 primitives, one BLAS each
// (the paper's pre-splitting); a primitive's global id is (instance << RQV_GROUP_BITS) | primitive.
#define RQV_GROUP_BITS 20

// ---- numerical tolerances, all parametric (relative to the cell's size) ----
#define RQV_NEWTON_MAX_ITERATIONS 16
#define RQV_NEWTON_CONVERGENCE 1e-6   // |delta pcoords| at which Newton has converged
#define RQV_NEWTON_ACCEPT 1e-4        // a last step larger than this after all iterations: not converged
#define RQV_INSIDE_TOLERANCE 1e-5     // how far outside the parametric domain still counts as inside

// ---- structures in device buffers (scalar block layout: vec3 is 12 bytes) ----
// Query flags (push constant `flags`).
#define RQV_FLAG_RETRY 1u           // face methods: more rays (opposite, to the centre) when one finds nothing
#define RQV_FLAG_FIXED_DIRECTION 2u // first ray along a fixed direction (measurements of grazing rays)
#define RQV_FIXED_DIRECTION_SHIFT 2 // two bits: 0 (1,1,1)/sqrt(3), 1 +x, 2 +y, 3 +z
#define RQV_FLAG_ORDERED_QUERIES 16u // `queries` holds the points as given, then (from word 3 * queryCount)
                                     // the queries' indices in spatial order (shaders/query_order.comp)

struct FaceGroup
{
  vec3 lo;
  float rayLength; // the largest diameter of the cells whose faces are in this group
  vec3 hi;         // lo, hi: the box of those cells
  uint unused;
};
struct BilinearQuad
{
  uvec4 ids;   // the non-planar quad, counter-clockwise seen from inside cells[0]
  ivec2 cells; // the cell on each side (-1: none)
};
#ifdef __cplusplus
static_assert(sizeof(FaceGroup) == 32 && sizeof(BilinearQuad) == 24, "the scalar block layout");
#endif

// ---- the ray marcher's frame: camera, transfer function, buffers it alone reads ----
#define RQV_RENDER_PARALLEL 1u   // parallel projection: rays share viewDirection, start on the image plane
#define RQV_RENDER_COHERENT 2u   // test the previous sample's cell, walk to neighbours, enter by the shell
#define RQV_RENDER_DEPTH 4u      // stop each ray at maxDistance (the opaque geometry's depth)
#define RQV_RENDER_SHELL 8u      // a boundary-shell acceleration structure is bound (entries by one ray)
#define RQV_RENDER_PIXEL_LIST 16u // invocation i traces pixel pixelList[i] (adaptive sampling's second launch)
#define RQV_RENDER_OCCUPANCY 32u  // the occupancy grid is bound
#define RQV_RENDER_TET_RECORDS 64u // the tets' records are bound
#define RQV_RENDER_BVH_STARTS 128u // bvh: a sample's point query starts at its voxel's pair (occupancyStarts)
#define RQV_RENDER_DEPENDENT 256u // the components are the colour itself: RGBA, or gray and alpha (no tables)
#define RQV_RENDER_HITS 512u     // adaptive sampling: write each ray's first cell and entry distance (hits)
#define RQV_RENDER_MAX_WALK 8    // neighbour steps before a sample falls back to a fresh point query

struct RenderFrame
{
  RQV_REF(Vec4Buffer) transfer; // vec4 per entry: colour, attenuation per unit length
  RQV_REF(FloatBuffer) maxDistance; // float per pixel (RQV_RENDER_DEPTH)
  RQV_REF(UintBuffer) image; // uint per pixel: premultiplied RGBA8
  RQV_REF(IntBuffer) neighbours; // int per cell face (RQV_RENDER_COHERENT)
  RQV_REF(IntBuffer) shellCells; // int per shell triangle: the cell behind it
  vec3 eye;
  uint width;
  vec3 pixel00; // the centre of pixel (0, 0), bottom left
  uint height;
  vec3 pixelDx;
  float sampleDistance;
  vec3 pixelDy;
  float dependentScale; // RQV_RENDER_DEPENDENT: attenuation per unit length per unit of alpha
  vec3 viewDirection;
  uint unused2;
  vec3 boxLo;
  uint entries;
  vec3 boxHi;
  uint flags; // RQV_RENDER_*
  uint neighbourStride;
  uint seed;
  RQV_REF(UintBuffer) opaqueFrom; // uint per transfer entry: the first entry at or after it with opacity > 0
  // Adaptive sampling's launches (Render.cpp): invocation i traces pixel pixelList[i] and writes its
  // colour to image[i] (RQV_RENDER_PIXEL_LIST). Otherwise invocation i traces pixel i into image[i].
  RQV_REF(UintBuffer) pixelList; // uint per invocation: the pixel it traces
  uint launchCount; // invocations with a pixel
  uint unused;
  // Which voxels of a grid over the box (boxLo up) some cell's box touches, one bit each, x fastest
  // (RQV_RENDER_OCCUPANCY): a sample in an empty voxel is outside the mesh without a point query.
  RQV_REF(UintBuffer) occupancy;
  uvec3 occupancyDims;
  vec3 occupancyScale; // voxels per unit length, per axis
  // Four vec4 per cell, read for tets (RQV_RENDER_TET_RECORDS): the rows of the inverse of
  // (v1 - v0, v2 - v0, v3 - v0) with v0 in their w, so that barycentric coordinates 1 to 3 are
  // row . (p - v0); then the four point scalars (or the cell scalar four times). A tet a ray enters costs
  // one 64-byte read instead of four vertices, a 3x3 inverse and four scalars.
  RQV_REF(Vec4Buffer) tetRecords;
  // int per voxel of the occupancy grid: the cell whose centre is nearest the voxel's among those
  // touching it (-1: none). A walk from it, not a point query, finds the cell of a sample entering the
  // mesh (RQV_RENDER_COHERENT).
  RQV_REF(IntBuffer) occupancySeeds;
  // bvh, uint per voxel of the occupancy grid: the deepest pair of the tree holding every cell that
  // touches the voxel (RQV_RENDER_BVH_STARTS). A point in the voxel lies in none of the cells outside that
  // subtree, so its query starts there instead of at the root: fewer steps, above all for the points near
  // the mesh that lie in no cell, which otherwise search the tree from the top.
  RQV_REF(UintBuffer) occupancyStarts;
  // Per component: the table's scalar at entry 0, and entries per unit scalar ((entries - 1) / range);
  // component c's table is entries c * entries to (c + 1) * entries - 1 of transfer and opaqueFrom.
  // RQV_RENDER_DEPENDENT: no tables; the scale sets how finely a stretch is split (pieces per unit).
  vec4 componentMin;
  vec4 componentScale;
  // RQV_RENDER_HITS: two uints a slot, the first cell the ray entered plus one (0: it met no cell) and the
  // bits of the distance where it entered; adaptive sampling splits blocks whose corners differ there.
  RQV_REF(UintBuffer) hits;
  // The blend modes other than compositing: component 0's scalar opacity unit distance (maximum and
  // minimum intensity take the raw opacity), the scalar range they normalise by (average, additive) and
  // the range average intensity counts (vtkVolumeMapper::AverageIPScalarRange).
  float opacityUnit;
  float normalMin, normalScale;
  float averageMin, averageMax;
  uint clipPlaneCount; // (1 to RQV_MAX_CLIP_PLANES where RQV_SC_CLIPPING, read only then)
  // Clipping planes: a point p is kept where dot(xyz, p) + w >= 0.
  vec4 clipPlanes[RQV_MAX_CLIP_PLANES];
  // Shading (RQV_SC_SHADE), VTK's headlight model: the light's direction (towards it) and colours, and
  // the volume property's ambient, diffuse and specular coefficients and specular power.
  vec3 lightDirection;
  float shadeAmbient;
  vec3 lightDiffuse;
  float shadeDiffuse;
  vec3 lightSpecular;
  float shadeSpecular;
  float shadePower;
  uint unused4;
  // RQV_SC_GRADIENT_OPACITY: a table of the gradient opacity function (gradientEntries floats) over its
  // argument from gradientMin up, gradientScale entries per unit; the argument is the gradient's
  // magnitude times gradientLength (the mesh's mean cell size), in scalar units, at most a quarter of the
  // scalar range: VTK's image mappers' argument, with the voxel's spacing for the length.
  RQV_REF(FloatBuffer) gradientOpacity;
  float gradientMin, gradientScale, gradientLength;
  uint gradientEntries;
  // The box whose entry along each ray anchors its samples (RenderRequest::latticeBox; boxLo to boxHi
  // by default): sample k sits at that entry plus (k + phase) sample distances.
  vec3 latticeLo;
  uint unused5;
  vec3 latticeHi;
  uint unused6;
};
#ifdef __cplusplus
static_assert(sizeof(RenderFrame) == 40 + 7 * 16 + 32 + 32 + 24 + 32 + 8 + 24 + 16 * RQV_MAX_CLIP_PLANES + 64 + 16 + 32,
  "must match the GLSL layout");
#endif

// The bvh method's nodes as the kernel reads them: one record per inner node of the binary tree, holding
// both children's boxes, so that a step of the traversal is one 64-byte read (a binary node per child
// would be two dependent reads) and the nearer child can be taken first.
struct BvhChild
{
  vec3 lo;
  uint index; // inner child: its own pair's index; leaf: its first cell
  vec3 hi;
  uint count; // 0 for an inner child, else cells in the leaf
};
struct BvhPair
{
  BvhChild child[2];
};
#ifdef __cplusplus
static_assert(sizeof(BvhPair) == 64, "BvhPair must match its GLSL layout");
#endif

// bvh's wide tree (BuildOptions::bvhWidth 4): the binary tree collapsed into nodes of up to four children,
// whose boxes are quantized to a byte per bound in the node's frame, so that one 64-byte read covers two
// levels of the binary tree (Bvh.h quadBvh). Sixteen words, read as four uvec4:
//   0-2  the frame's origin (float); 3: the frame's steps per axis as biased float exponents (bits 0-7 x,
//        8-15 y, 16-23 z; a step is exactly 2^(e-127)), and in bits 24-27 which of the four children exist;
//   4-9  the children's bounds, child k in bits 8k..8k+7: lo x, lo y, lo z, hi x, hi y, hi z. Decoded as
//        origin + q * step (the product exact, one rounding in the sum), they hold the child's own box;
//   10-11 unused; 12-15 the children: an inner child's node index, or a leaf, RQV_BVH_LEAF | (cells - 1)
//        << RQV_BVH_LEAF_COUNT_SHIFT | its first cell.
#define RQV_BVH_LEAF 0x80000000u
#define RQV_BVH_LEAF_COUNT_SHIFT 28
#define RQV_BVH_LEAF_FIRST_MASK 0x0fffffffu
#ifdef __cplusplus
struct BvhQuad
{
  uint words[16];
};
static_assert(sizeof(BvhQuad) == 64, "BvhQuad is four uvec4");
#endif

// bvh's start grid (methods/bvh.glsl): a header, then one uint a voxel, x fastest: the deepest pair holding
// every cell whose query box touches the voxel (Bvh.h's buildBvhStartGrid), RQV_BVH_NO_CELL where none does.
#define RQV_BVH_NO_CELL 0xffffffffu
#define RQV_BVH_START_GRID_HEADER_WORDS 8u
struct BvhStartGridHeader
{
  vec3 lo;         // the grid's low corner
  uint resolution; // voxels along x, y, z, 10 bits each
  vec3 scale;      // voxels per unit length
  uint unused;
};
#ifdef __cplusplus
static_assert(sizeof(BvhStartGridHeader) == 4 * RQV_BVH_START_GRID_HEADER_WORDS, "the header's words");
#endif

// ---- the query order's passes (shaders/query_order.comp, Kernels/QueryOrder.cpp) ----
// A counting sort of the queries by their bin along a Morton curve: count per bin, scan the counts in
// blocks of RQV_ORDER_BLOCK (RQV_ORDER_GROUP invocations, RQV_ORDER_PER_INVOCATION counts each), scan the
// block sums in one workgroup, then scatter. At most RQV_ORDER_BLOCK blocks: 2^24 bins, 8 bits an axis.
#define RQV_ORDER_GROUP 256u
#define RQV_ORDER_PER_INVOCATION 16u
#define RQV_ORDER_BLOCK (RQV_ORDER_GROUP * RQV_ORDER_PER_INVOCATION)
#define RQV_ORDER_MAX_BITS 8u

#define RQV_ORDER_PARAMS                                                                            \
  RQV_REF(Vec3Buffer) points;  /* the queries as uploaded, recentred, float */                    \
  RQV_REF(UintBuffer) ordered; /* out: each query's index, in bin order */                       \
  RQV_REF(UintBuffer) slots;   /* each query's rank within its bin */                             \
  RQV_REF(UintBuffer) counts;  /* per bin: queries in it, then (scanned) its first slot */        \
  RQV_REF(UintBuffer) blockSums; /* per block of RQV_ORDER_BLOCK bins */                          \
  float lo[3];                 /* the bins' low corner */                                          \
  uint pointCount;                                                                                 \
  float scale[3];              /* bins per unit length, per axis */                               \
  uint bits;                   /* bits per axis: 2^bits bins a side, 8^bits in all */              \
  uint blockCount

#ifdef __cplusplus
struct QueryOrderParams
{
  RQV_ORDER_PARAMS;
};
static_assert(sizeof(QueryOrderParams) <= 128, "push constants must fit the guaranteed 128 bytes");
#endif

// ---- push constants of the query kernels: every buffer by device address ----
#define RQV_QUERY_PARAMS                                                                            \
  RQV_REF(Vec3Buffer) queries;        /* points to locate, recentred, float */                   \
  RQV_REF(IntBuffer) outCells;        /* cell id per query (sorted order), -1 outside */         \
  RQV_REF(FloatBuffer) outValues;     /* scalar per query, -inf outside */                       \
  RQV_REF(Vec3Buffer) outParametric;  /* parametric coordinates per query */                     \
  RQV_REF(PointBuffer) vertices;      /* mesh points, recentred, 16 bytes each (x, y, z, 0) */   \
  RQV_REF(UintBuffer) cellIndices;    /* point ids of each cell, VTK order */                    \
  RQV_REF(UintBuffer) cellOffsets;    /* first index of each cell (mixed meshes only) */         \
  RQV_REF(FloatBuffer) scalars;       /* per point or per cell */                                \
  RQV_REF(BvhPairBuffer) bvhPairs;    /* software BVH (bvh method) */                            \
  RQV_REF(IntBuffer) faceCells;       /* face methods: cell(s) on each triangle's sides; */      \
                                      /* bvh, rt-bvh: the tets' corners (TET_CORNERS)        */  \
  RQV_REF(BilinearQuadBuffer) faceQuads; /* shared-bilinear-faces: the non-planar quads */        \
  RQV_REF(FaceGroupBuffer) faceGroups;   /* face methods: box and ray length per BLAS group; */  \
                                      /* bvh: its start grid (the slot is free there) */       \
  uint queryCount;                                                                               \
  uint queryBase;                     /* index of the first query of this launch */              \
  float rayLength;                    /* the longest cell diameter of the mesh */                \
  uint faceGroupCount;                                                                           \
  uint flags;                         /* RQV_FLAG_* */                                           \
  RQV_REF(RenderFrameBuffer) frame    /* the ray marcher's frame (rendering only) */

#ifdef __cplusplus
struct QueryParams
{
  RQV_QUERY_PARAMS;
};
static_assert(sizeof(QueryParams) <= 128, "push constants must fit the guaranteed 128 bytes");
static_assert(offsetof(QueryParams, frame) % 8 == 0, "buffer references are 8-byte aligned");
} // namespace gpu
} // namespace rqv
#endif

#endif
