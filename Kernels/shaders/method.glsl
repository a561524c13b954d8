// The method a kernel is compiled for (RQV_METHOD, as the build numbers them) and its dispatch path's
// trace functions: what the query kernel and the marcher both include after the buffers and cell tests.

#if defined(RQV_RAY_PIPELINE)
#include "trace_pipeline.glsl"
#elif defined(RQV_RAY_QUERY)
#include "trace_query.glsl"
#endif

#define RQV_METHOD_BVH 1
#define RQV_METHOD_RT_BVH 2
#define RQV_METHOD_REP_FACES 3
#define RQV_METHOD_SHARED_FACES 4
#define RQV_METHOD_SHARED_BILINEAR_FACES 5

#if RQV_METHOD == RQV_METHOD_BVH
#include "../methods/bvh.glsl"
#elif RQV_METHOD == RQV_METHOD_RT_BVH
#include "../methods/rt_bvh.glsl"
#elif RQV_METHOD == RQV_METHOD_REP_FACES
#include "../methods/rep_faces.glsl"
#elif RQV_METHOD == RQV_METHOD_SHARED_FACES
#include "../methods/shared_faces.glsl"
#elif RQV_METHOD == RQV_METHOD_SHARED_BILINEAR_FACES
#include "../methods/shared_bilinear_faces.glsl"
#else
#error "RQV_METHOD names no method"
#endif
