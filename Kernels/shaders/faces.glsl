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

// A random direction per query (and per attempt), uniform on the sphere: a fixed direction grazes the
// edges of axis-aligned meshes far more often (the paper saw artifacts with (1, 1, 1)).
vec3 queryDirection(uint query, uint attempt)
{
  const uint global = params.queryBase + query;
  const uint h1 = hashUint(global * 2u + attempt * 0x68e31da4u + 0x1b873593u);
  const uint h2 = hashUint(h1 ^ 0x85ebca6bu);
  const float z = 1.0 - 2.0 * (float(h1 >> 8) * (1.0 / 16777216.0));
  const float phi = 6.28318530718 * (float(h2 >> 8) * (1.0 / 16777216.0));
  const float r = sqrt(max(0.0, 1.0 - z * z));
  return vec3(r * cos(phi), r * sin(phi), z);
}

uint rayAttempts()
{
  return (params.flags & RQV_FLAG_RETRY) != 0u ? 2u : 1u;
}

// Whether the output needs the parametric coordinates of the found cell (interpolation, probing).
bool outputNeedsParametric()
{
  return OUTPUT == RQV_OUTPUT_PARAMETRIC || (OUTPUT == RQV_OUTPUT_SCALAR && !CELL_SCALARS);
}

#endif
