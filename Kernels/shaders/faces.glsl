// What the three face methods share: the ray length for a point, and its ray directions.
#ifndef RQV_FACES_GLSL
#define RQV_FACES_GLSL

#include "buffers.glsl"

// After the face groups, the face-group buffer holds the query frame (entry faceGroupCount: the mean of the
// cells' centroids in lo, the half extents of the mesh's box in hi) and a ray-length grid (entry
// faceGroupCount + 1: its box's low corner in lo, bins per unit length in hi, the resolution packed 10 bits
// an axis in unused; then the bins, two an entry): for each bin the mean of the centroids of the cells whose
// boxes overlap it and their largest diameter (0 where none does).
FaceGroup queryFrame()
{
  return params.faceGroups.v[params.faceGroupCount];
}

// The ray must reach the faces of the cell holding p, at most that cell's diameter away: the grid bounds
// it by the cells near p (one long cell no longer lengthens every ray in the mesh), and an empty bin means
// p is in no cell at all. Without the grid, each BLAS group's box and largest diameter bound it. `centre`
// gets a point to aim at from the mesh's boundary: the centroids' mean of the cells near p (of all cells
// without the grid).
float rayLengthAt(vec3 p, out vec3 centre)
{
  const FaceGroup grid = params.faceGroups.v[params.faceGroupCount + 1u];
  centre = queryFrame().lo;
  if (grid.unused != 0u)
  {
    const uvec3 resolution = uvec3(grid.unused & 1023u, (grid.unused >> 10) & 1023u, grid.unused >> 20);
    const vec3 at = (p - grid.lo) * grid.hi;
    if (!all(greaterThanEqual(at, vec3(0.0))) || !all(lessThan(at, vec3(resolution))))
      return -1.0; // outside the grid (or NaN)
    const uvec3 bin = min(uvec3(at), resolution - 1u);
    const uint first = 8u * (params.faceGroupCount + 2u) + 4u * (bin.x + resolution.x * (bin.y + resolution.y * bin.z));
    FloatBuffer bins = FloatBuffer(params.faceGroups);
    const float length = bins.v[first + 3u];
    centre = vec3(bins.v[first], bins.v[first + 1u], bins.v[first + 2u]);
    return length > 0.0 ? length : -1.0;
  }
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

// A random direction per query and salt, uniform on the sphere.
vec3 hashedDirection(uint query, uint salt)
{
  const uint global = params.queryBase + query;
  const uint h1 = hashUint(global * 0x9e3779b9u + 0x1b873593u + salt * 0x632be5abu);
  const uint h2 = hashUint(h1 ^ 0x85ebca6bu);
  const float z = 1.0 - 2.0 * (float(h1 >> 8) * (1.0 / 16777216.0));
  const float phi = 6.28318530718 * (float(h2 >> 8) * (1.0 / 16777216.0));
  const float r = sqrt(max(0.0, 1.0 - z * z));
  return vec3(r * cos(phi), r * sin(phi), z);
}

// The first ray goes in a random direction per query (a fixed direction grazes the edges of axis-aligned
// meshes far more often: the paper saw artifacts with (1, 1, 1)), or in the fixed one asked for: this.
vec3 firstDirection(uint query)
{
  const uint axis = (params.flags >> RQV_FIXED_DIRECTION_SHIFT) & 3u;
  return axis == 0u ? vec3(0.57735027) : axis == 1u ? vec3(1, 0, 0) : axis == 2u ? vec3(0, 1, 0) : vec3(0, 0, 1);
}

// When a ray finds nothing: the second goes the opposite way (from a point on a boundary face one of the two
// points into the mesh); the third towards `centre` (rayLengthAt: the cells near p), in coordinates where the mesh's
// box is a cube (from a boundary edge or corner; a thin mesh is left at once by a ray tilted in world
// units), tilted a little so that it does not run along a lattice of points; the fourth and fifth a random
// direction and its opposite, independent of the first (which may be fixed: its own tilts would be
// structured, and could run exactly through an edge and name the cell beyond it).
vec3 queryDirection(uint query, uint attempt, vec3 p, vec3 centre)
{
  // One hashed direction per attempt (each inlined copy of the hash's sine and cosine costs kernel-creation
  // time): salt 0 for the first pair, 1 for the tilt, 2 for the last pair.
  const bool fixedFirst = (params.flags & RQV_FLAG_FIXED_DIRECTION) != 0u;
  const vec3 h = hashedDirection(query, attempt < 2u ? 0u : attempt == 2u ? 1u : 2u);
  if (attempt == 2u)
  {
    const vec3 halfExtent = max(queryFrame().hi, vec3(1e-30));
    const vec3 toCentre = (centre - p) / halfExtent;
    if (dot(toCentre, toCentre) > 0.0)
      return normalize((normalize(toCentre) + 0.05 * h) * halfExtent);
  }
  const vec3 d = attempt < 2u && fixedFirst ? firstDirection(query) : h;
  return attempt == 1u || attempt == 4u ? -d : d;
}

// Face-method rays start this far behind p (4 ulps of p's largest coordinate, or of a thousandth of the
// mesh's size near the origin): from a point on a face, a ray crosses the face at t = backoff instead of at
// the degenerate t = 0, which the traversal may or may not report; from anywhere else it changes what it
// meets only within that float resolution.
float rayBackoff(vec3 p)
{
  const vec3 halfExtent = queryFrame().hi;
  const float size = max(max(halfExtent.x, halfExtent.y), halfExtent.z);
  return 4.0 * 1.1920929e-7 * max(max(max(abs(p.x), abs(p.y)), abs(p.z)), 1e-3 * size);
}

// A face method's rays for p: how far they reach and where the third one aims (rayLengthAt), and how far
// behind p they start (rayBackoff). False where no cell lies near p: the answer is -1 without a ray.
bool faceRayRange(vec3 p, out float tmax, out vec3 centre, out float backoff)
{
  tmax = rayLengthAt(p, centre);
  backoff = rayBackoff(p);
  return tmax >= 0.0;
}

uint rayAttempts()
{
  return (params.flags & RQV_FLAG_RETRY) != 0u ? 5u : 1u;
}

// With the retries, after every ray failed: a probe, the segment of 2 backoffs through p along a random
// direction. It meets every face p lies on (unless parallel to it), so a point on the mesh's boundary whose
// rays all left the mesh (an edge or corner: only a quarter or an eighth of the directions go in) is found
// deterministically, and it meets nothing farther than float resolution from p.
bool isProbe(uint attempt)
{
  return attempt == 5u;
}

uint attemptsWithProbe()
{
  return (params.flags & RQV_FLAG_RETRY) != 0u ? 6u : 1u;
}

// A hit this near an edge of its triangle (its smallest barycentric) may name a cell that does not hold p:
// every face around that edge is met at the same t within float rounding, and the traversal may report any
// of them, whose sides name the cells around the edge. shared-faces tries another direction then. (About
// 100 times a float's rounding of the barycentrics on cells of 1 % of the mesh's size; such hits are a few
// in 10,000.)
const float RQV_EDGE_AMBIGUITY = 1.0e-4;

// Whether the output needs the parametric coordinates of the found cell (interpolation, probing).
bool outputNeedsParametric()
{
  return OUTPUT == RQV_OUTPUT_PARAMETRIC || (OUTPUT == RQV_OUTPUT_SCALAR && !CELL_SCALARS);
}

#endif
