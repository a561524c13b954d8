// What both traversal paths share.
#ifndef RQV_TRACE_COMMON_GLSL
#define RQV_TRACE_COMMON_GLSL

struct FaceHit
{
  int primitive; // global triangle id, -1 for none within tmax
  bool frontFace;
  float t;
  // traceFaces: the hit's smallest barycentric (1 for none), how near it is to an edge of its triangle.
  float edge;
};

// rt-bvh: a point is a ray of vanishing length; any direction works.
const vec3 RQV_POINT_RAY_DIRECTION = vec3(0.57735027, 0.57735027, 0.57735027);
const float RQV_POINT_RAY_LENGTH = 1e-10;

#endif
