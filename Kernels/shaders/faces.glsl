// What the three face methods share: the ray length for a point, and its ray directions.
#ifndef RQV_FACES_GLSL
#define RQV_FACES_GLSL

#include "buffers.glsl"

// The ray must reach the faces of the cell holding p, at most that cell's diameter away. Each BLAS group
// knows the box of the cells whose faces it holds and their largest diameter: the longest over the groups
// whose box holds p bounds the ray, and no such group means p is in no cell at all.
float rayLengthAt(vec3 p)
{
  float length = -1.0;
  for (uint g = 0; g < params.faceGroupCount; ++g)
  {
    const FaceGroup group = params.faceGroups.v[g];
    if (all(greaterThanEqual(p, group.lo)) && all(lessThanEqual(p, group.hi)))
      length = max(length, group.rayLength);
  }
  return length;
}

uint hashUint(uint x)
{
  x ^= x >> 16;
  x *= 0x7feb352du;
  x ^= x >> 15;
  x *= 0x846ca68bu;
  x ^= x >> 16;
  return x;
}

// A random direction per query, uniform on the sphere: a fixed direction grazes the edges of axis-aligned
// meshes far more often (the paper saw artifacts with (1, 1, 1)). When a ray finds nothing, the second
// goes the opposite way (from a point on a boundary face one of the two points into the mesh), the third
// towards the mesh's centre, the origin of the recentred coordinates (from a boundary edge or corner).
vec3 firstDirection(uint query)
{
  if ((params.flags & RQV_FLAG_FIXED_DIRECTION) != 0u)
  {
    const uint axis = (params.flags >> RQV_FIXED_DIRECTION_SHIFT) & 3u;
    return axis == 0u ? vec3(0.57735027) : axis == 1u ? vec3(1, 0, 0) : axis == 2u ? vec3(0, 1, 0) : vec3(0, 0, 1);
  }
  const uint global = params.queryBase + query;
  const uint h1 = hashUint(global * 0x9e3779b9u + 0x1b873593u);
  const uint h2 = hashUint(h1 ^ 0x85ebca6bu);
  const float z = 1.0 - 2.0 * (float(h1 >> 8) * (1.0 / 16777216.0));
  const float phi = 6.28318530718 * (float(h2 >> 8) * (1.0 / 16777216.0));
  const float r = sqrt(max(0.0, 1.0 - z * z));
  return vec3(r * cos(phi), r * sin(phi), z);
}

vec3 queryDirection(uint query, uint attempt, vec3 p)
{
  const vec3 d = firstDirection(query);
  // Towards the centre, tilted by the random direction so that it does not run along a lattice of
  // points (structured grids put their centre on one).
  if (attempt == 2u && dot(p, p) > 0.0)
    return normalize(-normalize(p) + 0.3 * d);
  return attempt == 0u ? d : -d;
}

uint rayAttempts()
{
  return (params.flags & RQV_FLAG_RETRY) != 0u ? 3u : 1u;
}

// Whether the output needs the parametric coordinates of the found cell (interpolation, probing).
bool outputNeedsParametric()
{
  return OUTPUT == RQV_OUTPUT_PARAMETRIC || (OUTPUT == RQV_OUTPUT_SCALAR && !CELL_SCALARS);
}

#endif
