// Point-in-cell tests and interpolation, shared by every method. VTK's parametric coordinates and shape
// functions throughout, so interpolated values match vtkProbeFilter. Branches on cell types the scene
// lacks are guarded by specialisation constants and vanish from the compiled kernel.
#ifndef RQV_CELLS_GLSL
#define RQV_CELLS_GLSL

#extension GL_EXT_control_flow_attributes : enable

#include "buffers.glsl"

// ---- tetrahedra: barycentric coordinates by signed volumes (Cramer's rule, as Pineda's edge functions) ----

// Orientation of (p, a, b, c): det(a - p, b - p, c - p), evaluated with a, b, c in lexicographic order of
// their coordinates and the sign of the permutation applied afterwards. Two cells sharing a face therefore
// compute bit-identical values for it, with opposite signs: a point on the face is inside at least one of
// them, never in a gap between them (a watertight test). Ordering by position rather than by point id
// keeps that true where a mesh repeats a point under two ids.
bool pointBefore(vec3 a, vec3 b)
{
  return a.x < b.x || (a.x == b.x && (a.y < b.y || (a.y == b.y && a.z < b.z)));
}

// det(a - p, b - p, c - p) of corners already in lexicographic order.
float sortedOrientation(vec3 p, vec3 a, vec3 b, vec3 c) { return dot(a - p, cross(b - p, c - p)); }

// The orientation of face (a, b, c), given in the cell's order, from which of its corners come before which
// in lexicographic order (ab: b before a; ac: c before a; bc: c before b): the corners sorted as a stable
// sort puts them, and the sort's parity.
float faceOrientation(vec3 p, vec3 a, vec3 b, vec3 c, bool ab, bool ac, bool bc)
{
  const uint atA = uint(ab) + uint(ac), atB = uint(!ab) + uint(bc); // each corner's place in the order
  const vec3 first = atA == 0u ? a : atB == 0u ? b : c;
  const vec3 second = atA == 1u ? a : atB == 1u ? b : c;
  const vec3 third = atA == 2u ? a : atB == 2u ? b : c;
  const float parity = (ab != ac) != bc ? -1.0 : 1.0;
  return parity * sortedOrientation(p, first, second, third);
}

// pc = (l1, l2, l3): VTK's tetra parametric coordinates (weights 1 - r - s - t, r, s, t), of the tet with
// corners x0 to x3 in VTK's order.
bool pointInTetraCorners(vec3 x0, vec3 x1, vec3 x2, vec3 x3, vec3 p, out vec3 pc)
{
  // The corners' lexicographic order, compared once for the four faces (each pair of corners shares two).
  const bool s01 = pointBefore(x1, x0), s02 = pointBefore(x2, x0), s03 = pointBefore(x3, x0);
  const bool s12 = pointBefore(x2, x1), s13 = pointBefore(x3, x1), s23 = pointBefore(x3, x2);
  // Each numerator is the orientation of the tetra with one corner replaced by p.
  const float d0 = faceOrientation(p, x1, x2, x3, s12, s13, s23);
  const float d1 = -faceOrientation(p, x0, x2, x3, s02, s03, s23);
  const float d2 = faceOrientation(p, x0, x1, x3, s01, s03, s13);
  const float d3 = -faceOrientation(p, x0, x1, x2, s01, s02, s12);
  const float volume = d0 + d1 + d2 + d3; // six times the signed volume; negative for inverted cells
  pc = vec3(d1, d2, d3) / volume;
  if (!(abs(volume) > 0.0))
    return false; // degenerate (or NaN)
  // Both orientations are accepted. Every point the exact-sign test accepts (same sign as the volume, zero
  // included) is accepted; so are points up to RQV_INSIDE_TOLERANCE outside in barycentric terms, as for
  // the other cell types: consistent signs per face leave no gap on a shared face, but around a shared
  // edge, and on the mesh's boundary, a point rounded to float may fall a few ulps outside every cell.
  const float least = volume > 0.0 ? min(min(d0, d1), min(d2, d3)) : -max(max(d0, d1), max(d2, d3));
  if (least >= 0.0)
    return true;
  if (least < -RQV_INSIDE_TOLERANCE * abs(volume))
    return false;
  // Within the tolerance in barycentric terms, outside by the exact signs: accepted only within the
  // tolerance of the cell's size in world units too: a needle's barycentric tolerance along its length
  // would otherwise reach far into its neighbours.
  const float sign = volume > 0.0 ? 1.0 : -1.0;
  vec3 a = x1, b = x2, c = x3;
  float beyond = d0 * sign;
  if (d1 * sign < beyond) { beyond = d1 * sign; a = x0; b = x2; c = x3; }
  if (d2 * sign < beyond) { beyond = d2 * sign; a = x0; b = x1; c = x3; }
  if (d3 * sign < beyond) { beyond = d3 * sign; a = x0; b = x1; c = x2; }
  // beyond = -(distance past that face) x twice the face's area.
  return -beyond <= RQV_INSIDE_TOLERANCE * length(cross(b - a, c - a)) * pow(abs(volume), 1.0 / 3.0);
}

// The tet whose point ids start at `first`. Its four corners are read once and kept in registers: each
// is shared by three of the faces, and on a GPU these dependent loads, not the arithmetic, are what a
// candidate costs.
bool pointInTetra(uint first, vec3 p, out vec3 pc)
{
  const uvec4 ids = tetPoints(first);
  return pointInTetraCorners(meshVertex(ids.x), meshVertex(ids.y), meshVertex(ids.z), meshVertex(ids.w), p, pc);
}

// Tet `cell` from its own copy of its corners (TET_CORNERS): three 16-byte loads side by side, where
// the ids and then four points gathered from the mesh are two dependent rounds of five.
bool pointInTetraCell(uint cell, vec3 p, out vec3 pc)
{
  TetCornerBuffer corners = TetCornerBuffer(params.faceCells);
  const vec4 a = corners.v[3u * cell], b = corners.v[3u * cell + 1u], c = corners.v[3u * cell + 2u];
  return pointInTetraCorners(a.xyz, vec3(a.w, b.xy), vec3(b.zw, c.x), c.yzw, p, pc);
}

// ---- pyramids, wedges, hexahedra: Newton-Raphson on VTK's shape functions ----

void shapeWeights(uint n, vec3 pc, out float w[8])
{
  const float r = pc.x, s = pc.y, t = pc.z;
  const float rm = 1.0 - r, sm = 1.0 - s, tm = 1.0 - t;
  for (int k = 0; k < 8; ++k)
    w[k] = 0.0;
  if (HAS_TETRA && n == 4)
  {
    w[0] = 1.0 - r - s - t; w[1] = r; w[2] = s; w[3] = t;
  }
  else if (HAS_PYRAMID && n == 5)
  {
    w[0] = rm * sm * tm; w[1] = r * sm * tm; w[2] = r * s * tm; w[3] = rm * s * tm; w[4] = t;
  }
  else if (HAS_WEDGE && n == 6)
  {
    const float u = 1.0 - r - s;
    w[0] = u * tm; w[1] = r * tm; w[2] = s * tm; w[3] = u * t; w[4] = r * t; w[5] = s * t;
  }
  else if (HAS_HEX && n == 8)
  {
    w[0] = rm * sm * tm; w[1] = r * sm * tm; w[2] = r * s * tm; w[3] = rm * s * tm;
    w[4] = rm * sm * t;  w[5] = r * sm * t;  w[6] = r * s * t;  w[7] = rm * s * t;
  }
}

// d[k] = (dw_k/dr, dw_k/ds, dw_k/dt).
void shapeDerivatives(uint n, vec3 pc, out vec3 d[8])
{
  const float r = pc.x, s = pc.y, t = pc.z;
  const float rm = 1.0 - r, sm = 1.0 - s, tm = 1.0 - t;
  for (int k = 0; k < 8; ++k)
    d[k] = vec3(0.0);
  if (HAS_TETRA && n == 4)
  {
    d[0] = vec3(-1.0);
    d[1] = vec3(1.0, 0.0, 0.0);
    d[2] = vec3(0.0, 1.0, 0.0);
    d[3] = vec3(0.0, 0.0, 1.0);
  }
  else if (HAS_PYRAMID && n == 5)
  {
    d[0] = vec3(-sm * tm, -rm * tm, -rm * sm);
    d[1] = vec3(sm * tm, -r * tm, -r * sm);
    d[2] = vec3(s * tm, r * tm, -r * s);
    d[3] = vec3(-s * tm, rm * tm, -rm * s);
    d[4] = vec3(0.0, 0.0, 1.0);
  }
  else if (HAS_WEDGE && n == 6)
  {
    const float u = 1.0 - r - s;
    d[0] = vec3(-tm, -tm, -u);
    d[1] = vec3(tm, 0.0, -r);
    d[2] = vec3(0.0, tm, -s);
    d[3] = vec3(-t, -t, u);
    d[4] = vec3(t, 0.0, r);
    d[5] = vec3(0.0, t, s);
  }
  else if (HAS_HEX && n == 8)
  {
    d[0] = vec3(-sm * tm, -rm * tm, -rm * sm);
    d[1] = vec3(sm * tm, -r * tm, -r * sm);
    d[2] = vec3(s * tm, r * tm, -r * s);
    d[3] = vec3(-s * tm, rm * tm, -rm * s);
    d[4] = vec3(-sm * t, -rm * t, rm * sm);
    d[5] = vec3(sm * t, -r * t, r * sm);
    d[6] = vec3(s * t, r * t, r * s);
    d[7] = vec3(-s * t, rm * t, rm * s);
  }
}

vec3 parametricCentre(uint n)
{
  return n == 5 ? vec3(0.4, 0.4, 0.2) : n == 6 ? vec3(1.0 / 3.0, 1.0 / 3.0, 0.5) : vec3(0.5);
}

// VTK's parametric coordinates of corner k of a pyramid (5), wedge (6) or hexahedron (8).
vec3 parametricCorner(uint n, uint k)
{
  if (n == 6)
    return vec3(k % 3u == 1u ? 1.0 : 0.0, k % 3u == 2u ? 1.0 : 0.0, k >= 3u ? 1.0 : 0.0);
  if (n == 5 && k == 4u)
    return vec3(0.0, 0.0, 1.0);
  const uint b = k & 3u;
  return vec3(b == 1u || b == 2u ? 1.0 : 0.0, b >= 2u ? 1.0 : 0.0, k >= 4u ? 1.0 : 0.0);
}

// How far inside the parametric domain pc is (negative outside), in parametric units. A pyramid's r and s
// shrink to nothing at the apex: they count scaled by 1 - t, which is the distance to the side faces.
float parametricMargin(uint n, vec3 pc)
{
  const vec3 lo = pc, hi = 1.0 - pc;
  if (n == 4)
    return min(min(pc.x, pc.y), min(pc.z, 1.0 - pc.x - pc.y - pc.z));
  if (n == 6)
    return min(min(min(pc.x, pc.y), 1.0 - pc.x - pc.y), min(lo.z, hi.z));
  if (n == 5)
    return min(min(min(lo.x, lo.y), min(hi.x, hi.y)) * max(hi.z, 0.0), min(lo.z, hi.z));
  return min(min(min(lo.x, lo.y), lo.z), min(min(hi.x, hi.y), hi.z));
}

// Newton-Raphson on corners x (relative to the first) for the point q, from `start`; false when it
// diverges (`diverged`: beyond 4 in a parametric coordinate), does not converge, or settles on coordinates
// that do not map back onto q.
bool newtonIterate(uint n, vec3 x[8], vec3 q, float size, vec3 start, out vec3 pc, out bool diverged)
{
  diverged = false;
  pc = start;
  float lastStep = 1e30, moved = 1e30;
  for (int iteration = 0; iteration < RQV_NEWTON_MAX_ITERATIONS; ++iteration)
  {
    float w[8];
    vec3 d[8];
    shapeWeights(n, pc, w);
    shapeDerivatives(n, pc, d);
    vec3 residual = -q;
    mat3 jacobian = mat3(0.0); // columns: dx/dr, dx/ds, dx/dt
    for (uint k = 0; k < 8; ++k) // unused corners are 0 with weight 0: a constant bound unrolls
    {
      residual += w[k] * x[k];
      jacobian[0] += d[k].x * x[k];
      jacobian[1] += d[k].y * x[k];
      jacobian[2] += d[k].z * x[k];
    }
    // Columns scaled to unit length before the inversion: near a pyramid's apex dx/dr and dx/ds shrink like
    // (1 - t), and flat or thin cells have columns of very different lengths; float inverts the equilibrated
    // matrix accurately where the raw one has a condition number beyond 1e7.
    const vec3 columns = vec3(length(jacobian[0]), length(jacobian[1]), length(jacobian[2]));
    const mat3 unit = mat3(jacobian[0] / columns.x, jacobian[1] / columns.y, jacobian[2] / columns.z);
    const bool regular = abs(determinant(unit)) > 1e-6 && min(min(columns.x, columns.y), columns.z) > 1e-10 * size;
    // Singular or nearly so (a collapsed edge or face: repeated points): damped least squares moves along the
    // directions that change the position and leaves the degenerate one alone. (One inversion either way:
    // lavapipe compiles every copy of this loop.)
    mat3 system = unit;
    vec3 right = residual;
    if (!regular)
    {
      const mat3 jt = transpose(jacobian);
      system = jt * jacobian;
      system += (1e-6 * (system[0][0] + system[1][1] + system[2][2]) + 1e-30) * mat3(1.0);
      right = jt * residual;
    }
    vec3 step = inverse(system) * right;
    if (regular)
      step /= columns;
    if (any(isnan(step)) || any(isinf(step)))
      return false; // NaN input, or nothing to solve (a cell of no extent)
    pc -= step;
    lastStep = max(max(abs(step.x), abs(step.y)), abs(step.z));
    // Converged when the step is small in parametric terms, or moves the point by less than its float
    // resolution: near a pyramid's apex or a collapsed edge a parametric coordinate is only defined to
    // (noise of the residual) / (length of its column), and Newton dithers there without converging.
    moved = length(jacobian * step);
    if (lastStep < RQV_NEWTON_CONVERGENCE || moved < 2.5e-7 * size)
      break;
    if (max(max(abs(pc.x), abs(pc.y)), abs(pc.z)) > 4.0)
    {
      diverged = true;
      return false; // diverging: far outside this cell
    }
  }
  if (!(lastStep < RQV_NEWTON_ACCEPT || moved < RQV_INSIDE_TOLERANCE * size))
    return false;
  // The coordinates must map back onto q: a damped step also settles, at the nearest point, where the cell
  // has no volume to hold q (a hexahedron whose repeated points flatten it).
  float w[8];
  shapeWeights(n, pc, w);
  vec3 residual = -q;
  for (uint k = 0; k < 8; ++k)
    residual += w[k] * x[k];
  return dot(residual, residual) <= RQV_INSIDE_TOLERANCE * RQV_INSIDE_TOLERANCE * size * size;
}

// True when q (relative to corner 0, as the corners x) is plainly outside the convex hull of the corners:
// beyond the slab of their projections on a normal of the cell's frame (the cross products of its mean
// edges, for a hexahedron; of the edges at corner 0 otherwise). Every point of a linear cell is a convex
// combination of its corners (its shape functions are >= 0 in the parametric domain), so such a q is in
// no part of the cell, however twisted; the slack covers the inside tolerance and float rounding. Most of
// bvh's and rt-bvh's candidates that do not hold q end here, without Newton.
bool outsideCornerHull(uint n, vec3 x[8], vec3 q, float size)
{
  vec3 e1 = x[1], e2 = n == 6u ? x[2] : x[3], e3 = n == 6u ? x[3] : x[4];
  if (n == 8u)
  {
    e1 = x[1] + (x[2] - x[3]) + (x[5] - x[4]) + (x[6] - x[7]);
    e2 = x[3] + (x[2] - x[1]) + (x[7] - x[4]) + (x[6] - x[5]);
    e3 = x[4] + (x[5] - x[1]) + (x[6] - x[2]) + (x[7] - x[3]);
  }
  const vec3 normals[3] = vec3[3](cross(e2, e3), cross(e3, e1), cross(e1, e2));
  for (int a = 0; a < 3; ++a)
  {
    float lo = 0.0, hi = 0.0; // corner 0 is the origin
    for (uint k = 1; k < 8; ++k)
    {
      const float v = dot(normals[a], x[k]);
      lo = k < n ? min(lo, v) : lo;
      hi = k < n ? max(hi, v) : hi;
    }
    const float v = dot(normals[a], q);
    const float slack = length(normals[a]) * size * (4.0 * RQV_INSIDE_TOLERANCE + 1e-5);
    if (v > hi + slack || v < lo - slack)
      return true;
  }
  return false;
}

// Newton-Raphson for the parametric coordinates of p from `start`; false when it diverges or does not
// converge from there nor from next to the corner nearest p (the reference's restart: near a degenerate
// or nearly flat corner a start at the centre may stall or diverge). The ray marcher starts from the
// previous sample's coordinates: one or two steps then suffice.
bool newtonSolveFrom(uint n, uint first, vec3 p, vec3 start, bool candidate, out vec3 pc)
{
  // Work relative to the first corner: the residual then carries no cancellation from the mesh's extent.
  vec3 x[8];
  const vec3 x0 = meshVertex(cellPoint(first, 0));
  for (uint k = 0; k < 8; ++k)
    x[k] = k < n ? meshVertex(cellPoint(first, k)) - x0 : vec3(0.0);
  const vec3 q = p - x0;
  float size = 0.0;
  for (uint k = 1; k < 8; ++k)
    size = max(size, length(x[k])); // unused corners are 0
  if (candidate && outsideCornerHull(n, x, q, size))
    return false;
  // A point on a corner (within the tolerance of the cell's size) takes that corner's coordinates: the
  // Jacobian vanishes at a pyramid's apex and wherever a cell repeats a point (hexahedra collapsed into
  // wedges or pyramids, as reservoir grids make them), where Newton cannot converge.
  uint nearest = 0u;
  float nearestDistance = 3.0e38;
  for (uint k = 0; k < 8; ++k)
  {
    const vec3 toCorner = x[k] - q;
    const float distance = k < n ? dot(toCorner, toCorner) : 3.0e38;
    nearest = distance < nearestDistance ? k : nearest;
    nearestDistance = min(distance, nearestDistance);
  }
  const vec3 corner = parametricCorner(n, nearest);
  if (nearestDistance <= RQV_INSIDE_TOLERANCE * RQV_INSIDE_TOLERANCE * size * size)
  {
    pc = corner;
    return true;
  }
  // Only a failed solve pays for the restart; a `candidate` (bvh's and rt-bvh's cells whose boxes hold p)
  // whose solve diverges is rejected at once: those are mostly cells that do not hold p, and restarting them
  // cost bvh 30 % on hexahedra. A cell known to hold p (found by a face, or the marcher's walk) restarts
  // either way: a 1e-7-flat pyramid diverges from its centre. One call site, in a loop kept rolled: lavapipe
  // compiles every inlined copy of Newton when it creates a kernel.
  const vec3 restart = corner + 0.2 * (parametricCentre(n) - corner);
  vec3 from = start;
  [[dont_unroll]] for (uint round = 0u; round < 2u; ++round)
  {
    bool diverged;
    if (newtonIterate(n, x, q, size, from, pc, diverged))
      return true;
    if (diverged && candidate)
      return false; // p is far outside this candidate: a restart would only confirm it
    from = restart;
  }
  return false;
}

bool newtonSolve(uint n, uint first, vec3 p, out vec3 pc)
{
  return newtonSolveFrom(n, first, p, parametricCentre(n), true, pc);
}

bool pointInNewtonCell(uint n, uint first, vec3 p, out vec3 pc)
{
  return newtonSolve(n, first, p, pc) && parametricMargin(n, pc) >= -RQV_INSIDE_TOLERANCE;
}

// Parametric coordinates of p in a cell (for interpolation, or to see which face p lies beyond), Newton
// starting from `start`. Returns false only when they cannot be found (a degenerate cell, divergence).
bool cellParametricFrom(uint cell, vec3 p, vec3 start, out vec3 pc)
{
  const uint first = cellFirstIndex(cell);
  const uint n = cellPointCount(cell);
  pc = vec3(0.0);
  if (HAS_TETRA && n == 4)
  {
    pointInTetra(first, p, pc);
    return true;
  }
  // One call site for the three types (loops run to 8 with zero corners beyond n, so they unroll and the
  // corners stay in registers): lavapipe compiles every inlined copy of Newton when it creates a kernel.
  if ((HAS_PYRAMID && n == 5) || (HAS_WEDGE && n == 6) || (HAS_HEX && n == 8))
    return newtonSolveFrom(n, first, p, start, false, pc);
  return false;
}

bool cellParametric(uint cell, vec3 p, out vec3 pc)
{
  return cellParametricFrom(cell, p, parametricCentre(cellPointCount(cell)), pc);
}

// True when p lies in the cell; pc gets its parametric coordinates.
bool pointInCell(uint cell, vec3 p, out vec3 pc)
{
  if (TET_CORNERS)
    return pointInTetraCell(cell, p, pc);
  const uint first = cellFirstIndex(cell);
  const uint n = cellPointCount(cell);
  pc = vec3(0.0);
  if (HAS_TETRA && n == 4)
    return pointInTetra(first, p, pc);
  if ((HAS_PYRAMID && n == 5) || (HAS_WEDGE && n == 6) || (HAS_HEX && n == 8))
    return pointInNewtonCell(n, first, p, pc);
  return false;
}

// As pointInCell, with the parametric tolerance applied to tetrahedra too: for confirming a cell found
// another way (rep-faces' final test), where a point on a face may have reached either side's copy.
bool pointNearCell(uint cell, vec3 p, out vec3 pc)
{
  return cellParametric(cell, p, pc) && parametricMargin(cellPointCount(cell), pc) >= -RQV_INSIDE_TOLERANCE;
}

// The scalar at parametric coordinates pc of a cell: interpolated per-point data, or the cell's value.
// A NaN or inf point value counts only where its weight is positive: a weight rounded to -1e-8 (a point on
// the opposite face, or accepted a little outside the cell) would turn +inf into -inf, the outside marker,
// and 0 * inf would make the opposite face NaN. Finite values extrapolate as the weights say.
float sampleScalar(uint cell, vec3 pc)
{
  if (CELL_SCALARS)
    return params.scalars.v[cell];
  const uint first = cellFirstIndex(cell);
  const uint n = cellPointCount(cell);
  float w[8];
  shapeWeights(n, pc, w);
  float value = 0.0;
  for (uint k = 0; k < 8; ++k)
    if (k < n)
    {
      const float s = params.scalars.v[cellPoint(first, k)];
      if (w[k] > 0.0 || !(isnan(s) || isinf(s)))
        value += w[k] * s;
    }
  return value;
}

#endif
