// Point-in-cell tests and interpolation, shared by every method. VTK's parametric coordinates and shape
// functions throughout, so interpolated values match vtkProbeFilter. Branches on cell types the scene
// lacks are guarded by specialisation constants and vanish from the compiled kernel.
#ifndef RQV_CELLS_GLSL
#define RQV_CELLS_GLSL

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

float faceOrientation(vec3 p, uint ia, uint ib, uint ic)
{
  vec3 a = meshVertex(ia), b = meshVertex(ib), c = meshVertex(ic), t;
  float parity = 1.0;
  if (pointBefore(b, a)) { t = a; a = b; b = t; parity = -parity; }
  if (pointBefore(c, b)) { t = b; b = c; c = t; parity = -parity; }
  if (pointBefore(b, a)) { t = a; a = b; b = t; parity = -parity; }
  return parity * dot(a - p, cross(b - p, c - p));
}

// pc = (l1, l2, l3): VTK's tetra parametric coordinates (weights 1 - r - s - t, r, s, t).
bool pointInTetra(uint first, vec3 p, out vec3 pc)
{
  const uint i0 = cellPoint(first, 0), i1 = cellPoint(first, 1);
  const uint i2 = cellPoint(first, 2), i3 = cellPoint(first, 3);
  // Each numerator is the orientation of the tetra with one corner replaced by p.
  const float d0 = faceOrientation(p, i1, i2, i3);
  const float d1 = -faceOrientation(p, i0, i2, i3);
  const float d2 = faceOrientation(p, i0, i1, i3);
  const float d3 = -faceOrientation(p, i0, i1, i2);
  const float volume = d0 + d1 + d2 + d3; // six times the signed volume; negative for inverted cells
  pc = vec3(d1, d2, d3) / volume;
  if (!(abs(volume) > 0.0))
    return false; // degenerate (or NaN)
  // Same sign as the volume, zero included: both orientations are accepted.
  return volume > 0.0 ? min(min(d0, d1), min(d2, d3)) >= 0.0 : max(max(d0, d1), max(d2, d3)) <= 0.0;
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
  if (HAS_PYRAMID && n == 5)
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

// Newton-Raphson for the parametric coordinates of p from `start`; false when it diverges or does not
// converge. The ray marcher starts from the previous sample's coordinates: one or two steps then suffice.
bool newtonSolveFrom(uint n, uint first, vec3 p, vec3 start, out vec3 pc)
{
  // Work relative to the first corner: the residual then carries no cancellation from the mesh's extent.
  vec3 x[8];
  const vec3 x0 = meshVertex(cellPoint(first, 0));
  for (uint k = 0; k < 8; ++k)
    x[k] = k < n ? meshVertex(cellPoint(first, k)) - x0 : vec3(0.0);
  const vec3 q = p - x0;
  // The pyramid's Jacobian vanishes at its apex: a point there (within the tolerance of the cell's size)
  // takes VTK's apex coordinates (0, 0, 1) instead of a Newton solve that cannot converge.
  if (n == 5)
  {
    const vec3 toApex = x[4] - q;
    const float size = max(max(length(x[1]), length(x[2])), max(length(x[3]), length(x[4])));
    if (dot(toApex, toApex) <= RQV_INSIDE_TOLERANCE * RQV_INSIDE_TOLERANCE * size * size)
    {
      pc = vec3(0.0, 0.0, 1.0);
      return true;
    }
  }
  pc = start;
  float lastStep = 1e30;
  for (int iteration = 0; iteration < RQV_NEWTON_MAX_ITERATIONS; ++iteration)
  {
    float w[8];
    vec3 d[8];
    shapeWeights(n, pc, w);
    shapeDerivatives(n, pc, d);
    vec3 residual = -q;
    mat3 jacobian = mat3(0.0); // columns: dx/dr, dx/ds, dx/dt
    for (uint k = 0; k < n; ++k)
    {
      residual += w[k] * x[k];
      jacobian[0] += d[k].x * x[k];
      jacobian[1] += d[k].y * x[k];
      jacobian[2] += d[k].z * x[k];
    }
    const float det = determinant(jacobian);
    if (!(abs(det) > 0.0))
      return false; // singular Jacobian (degenerate corner) or NaN
    const vec3 step = inverse(jacobian) * residual;
    pc -= step;
    lastStep = max(max(abs(step.x), abs(step.y)), abs(step.z));
    if (lastStep < RQV_NEWTON_CONVERGENCE)
      break;
    if (max(max(abs(pc.x), abs(pc.y)), abs(pc.z)) > 4.0)
      return false; // diverging: far outside this cell
  }
  return lastStep < RQV_NEWTON_ACCEPT;
}

bool newtonSolve(uint n, uint first, vec3 p, out vec3 pc)
{
  return newtonSolveFrom(n, first, p, parametricCentre(n), pc);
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
  if (HAS_PYRAMID && n == 5)
    return newtonSolveFrom(5, first, p, start, pc);
  if (HAS_WEDGE && n == 6)
    return newtonSolveFrom(6, first, p, start, pc);
  if (HAS_HEX && n == 8)
    return newtonSolveFrom(8, first, p, start, pc);
  return false;
}

bool cellParametric(uint cell, vec3 p, out vec3 pc)
{
  return cellParametricFrom(cell, p, parametricCentre(cellPointCount(cell)), pc);
}

// True when p lies in the cell; pc gets its parametric coordinates.
bool pointInCell(uint cell, vec3 p, out vec3 pc)
{
  const uint first = cellFirstIndex(cell);
  const uint n = cellPointCount(cell);
  pc = vec3(0.0);
  if (HAS_TETRA && n == 4)
    return pointInTetra(first, p, pc);
  if (HAS_PYRAMID && n == 5)
    return pointInNewtonCell(5, first, p, pc);
  if (HAS_WEDGE && n == 6)
    return pointInNewtonCell(6, first, p, pc);
  if (HAS_HEX && n == 8)
    return pointInNewtonCell(8, first, p, pc);
  return false;
}

// As pointInCell, with the parametric tolerance applied to tetrahedra too: for confirming a cell found
// another way (rep-faces' final test), where a point on a face may have reached either side's copy.
bool pointNearCell(uint cell, vec3 p, out vec3 pc)
{
  return cellParametric(cell, p, pc) && parametricMargin(cellPointCount(cell), pc) >= -RQV_INSIDE_TOLERANCE;
}

// The scalar at parametric coordinates pc of a cell: interpolated per-point data, or the cell's value.
float sampleScalar(uint cell, vec3 pc)
{
  if (CELL_SCALARS)
    return params.scalars.v[cell];
  const uint first = cellFirstIndex(cell);
  const uint n = cellPointCount(cell);
  float w[8];
  shapeWeights(n, pc, w);
  float value = 0.0;
  for (uint k = 0; k < n; ++k)
    value += w[k] * params.scalars.v[cellPoint(first, k)];
  return value;
}

#endif
