#version 460
// The volume ray marcher: one invocation per pixel, fixed steps along the ray, front-to-back compositing
// in VTK's model for unstructured grids (the scalar opacity is an attenuation per unit length: a stretch of
// length L at attenuation tau has opacity 1 - exp(-tau L)), early termination at 99 % opacity, stopped at
// the opaque geometry's depth. The stretch between two samples is integrated with the scalar linear
// between them (the transfer function taken once per table entry the scalar crosses), and the stretches
// where the ray enters and leaves the mesh run from the boundary itself (found by the shell's ray or by
// bisection), so the image has no sampling noise and no wood grain at silhouettes: it does not depend on
// where along the ray the samples fall. A gap between two parts of the mesh is empty even where it is
// thinner than a step (the shell's ray tells where the ray enters again). Compiled per method
// (RQV_METHOD) and dispatch path, like the query kernel: a fresh point query is the method's locate().
//
// Coherence, beyond the paper (which locates every sample from scratch): the previous sample's cell is
// tested first, then the walk goes to the neighbour across the face the point lies beyond, and only when
// the walk fails (a boundary, a degenerate cell, too many steps) does a sample cost a point query. Where
// the ray is outside the mesh, one ray against the boundary shell finds where it enters next, instead of
// stepping through empty space; a sample whose voxel of the occupancy grid touches no cell is outside
// without a query. Sample positions are the same either way: the images agree. Adaptive sampling's
// launches trace a list of pixels (RQV_RENDER_PIXEL_LIST), each with the very ray of a full frame.
#extension GL_GOOGLE_include_directive : require

#define RQV_MARCHER
#include "buffers.glsl"
#include "cells.glsl"

#include "method.glsl"

#if defined(RQV_RAY_PIPELINE)
uint pixelIndex() { return gl_LaunchIDEXT.y * gl_LaunchSizeEXT.x + gl_LaunchIDEXT.x; }
#else
layout(local_size_x_id = RQV_SC_LOCAL_SIZE) in;
uint pixelIndex()
{
  return (gl_WorkGroupID.y * gl_NumWorkGroups.x + gl_WorkGroupID.x) * gl_WorkGroupSize.x + gl_LocalInvocationID.x;
}
#endif

// The face a point with parametric coordinates pc lies beyond (VTK's face order), and by how much
// (negative: outside; the most violated constraint wins).
float exitFace(uint n, vec3 pc, out uint face)
{
  const float r = pc.x, s = pc.y, t = pc.z;
  float worst;
  if (n == 4)
  {
    // Faces 1, 2, 0, 3 lie opposite vertices 0, 1, 2, 3.
    worst = 1.0 - r - s - t; face = 1u;
    if (r < worst) { worst = r; face = 2u; }
    if (s < worst) { worst = s; face = 0u; }
    if (t < worst) { worst = t; face = 3u; }
    return worst;
  }
  if (n == 6)
  {
    worst = t; face = 0u;
    if (1.0 - t < worst) { worst = 1.0 - t; face = 1u; }
    if (s < worst) { worst = s; face = 2u; }
    if (1.0 - r - s < worst) { worst = 1.0 - r - s; face = 3u; }
    if (r < worst) { worst = r; face = 4u; }
    return worst;
  }
  if (n == 5)
  {
    const float side = max(1.0 - t, 0.0); // r and s shrink towards the apex
    worst = t; face = 0u;
    if (s * side < worst) { worst = s * side; face = 1u; }
    if ((1.0 - r) * side < worst) { worst = (1.0 - r) * side; face = 2u; }
    if ((1.0 - s) * side < worst) { worst = (1.0 - s) * side; face = 3u; }
    if (r * side < worst) { worst = r * side; face = 4u; }
    if (1.0 - t < worst)
    {
      // Beyond the apex: out through the side face that r and s point to.
      worst = 1.0 - t;
      float least = s; face = 1u;
      if (1.0 - r < least) { least = 1.0 - r; face = 2u; }
      if (1.0 - s < least) { least = 1.0 - s; face = 3u; }
      if (r < least) { face = 4u; }
    }
    return worst;
  }
  worst = r; face = 0u;
  if (1.0 - r < worst) { worst = 1.0 - r; face = 1u; }
  if (s < worst) { worst = s; face = 2u; }
  if (1.0 - s < worst) { worst = 1.0 - s; face = 3u; }
  if (t < worst) { worst = t; face = 4u; }
  if (1.0 - t < worst) { worst = 1.0 - t; face = 5u; }
  return worst;
}

// From the cell that held the previous sample to the one holding p, across faces; -1 where the walk
// steps out of the mesh, -2 where it gives up (too many steps, Newton lost). Newton starts from the
// previous sample's coordinates in its own cell, from the centre in a neighbour. `onStart`: p lies on the
// start cell (a shell entry's point on its face), whose coordinates are taken wherever Newton finds them.
int walk(RenderFrameBuffer frame, int start, vec3 previous, vec3 p, bool onStart, out vec3 pc)
{
  pc = vec3(0.0);
  int cell = start;
  for (int step = 0; step < RQV_RENDER_MAX_WALK && cell >= 0; ++step)
  {
    vec3 q;
    const vec3 guess = step == 0 ? previous : parametricCentre(cellPointCount(uint(cell)));
    // Newton may not converge for a point well outside a warped cell; its last iterate still points
    // towards the face the ray left through, which is all the walk needs from a cell that lost p.
    const bool solved = cellParametricFrom(uint(cell), p, guess, q);
    if (onStart)
    {
      pc = q;
      return solved ? cell : -2;
    }
    if (!solved && !(all(lessThan(abs(q), vec3(1e6)))))
      return -2;
    uint face;
    if (exitFace(cellPointCount(uint(cell)), q, face) >= -RQV_INSIDE_TOLERANCE && solved)
    {
      pc = q;
      return cell;
    }
    cell = frame.f.neighbours.v[uint(cell) * frame.f.neighbourStride + face];
  }
  return cell < 0 ? -1 : -2;
}

// Along a ray, barycentric coordinates are affine in t: in a tetrahedron they advance by a constant per
// step, so a tet that holds several samples costs one 3x3 inverse (for the coordinates of p and their
// change per step together), then four additions a sample.
void tetraEnter(RenderFrameBuffer frame, uint cell, vec3 p, vec3 stepVector, out vec4 lambda, out vec4 lambdaStep)
{
  if ((frame.f.flags & RQV_RENDER_TET_RECORDS) != 0u)
  {
    // The inverse's rows, v0 in their w (shared.h): one contiguous read.
    const vec4 a = frame.f.tetRecords.v[4u * cell], b = frame.f.tetRecords.v[4u * cell + 1u];
    const vec4 c = frame.f.tetRecords.v[4u * cell + 2u];
    const vec3 q = p - vec3(a.w, b.w, c.w);
    const vec3 l = vec3(dot(a.xyz, q), dot(b.xyz, q), dot(c.xyz, q));
    const vec3 d = vec3(dot(a.xyz, stepVector), dot(b.xyz, stepVector), dot(c.xyz, stepVector));
    lambda = vec4(1.0 - l.x - l.y - l.z, l);
    lambdaStep = vec4(-(d.x + d.y + d.z), d);
    return;
  }
  const uint first = cellFirstIndex(cell);
  const uvec4 ids = tetPoints(first);
  const vec3 v0 = meshVertex(ids.x);
  const mat3 toBarycentric = inverse(mat3(meshVertex(ids.y) - v0, meshVertex(ids.z) - v0, meshVertex(ids.w) - v0));
  const vec3 l = toBarycentric * (p - v0), d = toBarycentric * stepVector;
  lambda = vec4(1.0 - l.x - l.y - l.z, l);
  lambdaStep = vec4(-(d.x + d.y + d.z), d);
}

// The marcher's values are vec4s: a point's or cell's COMPONENTS values (1 to 4), the rest zero.
vec4 tupleValue(uint tuple)
{
  if (COMPONENTS == 1u)
    return vec4(params.scalars.v[tuple], 0.0, 0.0, 0.0);
  vec4 v = vec4(0.0);
  for (uint c = 0u; c < COMPONENTS; ++c)
    v[c] = params.scalars.v[tuple * COMPONENTS + c];
  return v;
}

// Whether a value marks no value (NaN): a point outside, or a NaN in the data. (Only the components the
// scene has are read, so that a one-component kernel computes one lane.)
bool noValue(vec4 v)
{
  bool none = false;
  for (uint c = 0u; c < COMPONENTS; ++c)
    none = none || isnan(v[c]);
  return none;
}

bool sameValue(vec4 a, vec4 b)
{
  bool same = true;
  for (uint c = 0u; c < COMPONENTS; ++c)
    same = same && a[c] == b[c];
  return same;
}

// The value in a cell at parametric coordinates pc: sampleScalar's rules, every component.
vec4 sampleValue(uint cell, vec3 pc)
{
  if (COMPONENTS == 1u)
    return vec4(sampleScalar(cell, pc), 0.0, 0.0, 0.0);
  if (CELL_SCALARS)
    return tupleValue(cell);
  const uint first = cellFirstIndex(cell);
  const uint n = cellPointCount(cell);
  float w[8];
  shapeWeights(n, pc, w);
  vec4 value = vec4(0.0);
  for (uint k = 0; k < 8; ++k)
    if (k < n)
    {
      const vec4 s = tupleValue(cellPoint(first, k));
      for (uint c = 0u; c < COMPONENTS; ++c)
        if (w[k] > 0.0 || !(isnan(s[c]) || isinf(s[c])))
          value[c] += w[k] * s[c];
    }
  return value;
}

// A tet's four point values (columns; or its one cell value four times), kept while the ray stays in it.
mat4 tetScalars(RenderFrameBuffer frame, uint cell)
{
  if (COMPONENTS == 1u && (frame.f.flags & RQV_RENDER_TET_RECORDS) != 0u)
  {
    const vec4 s = frame.f.tetRecords.v[4u * cell + 3u];
    return mat4(vec4(s.x, 0.0, 0.0, 0.0), vec4(s.y, 0.0, 0.0, 0.0), vec4(s.z, 0.0, 0.0, 0.0), vec4(s.w, 0.0, 0.0, 0.0));
  }
  if (CELL_SCALARS)
  {
    const vec4 v = tupleValue(cell);
    return mat4(v, v, v, v);
  }
  const uvec4 ids = tetPoints(cellFirstIndex(cell));
  return mat4(tupleValue(ids.x), tupleValue(ids.y), tupleValue(ids.z), tupleValue(ids.w));
}

// The value in a tet at barycentric coordinates lambda: its cell value exactly (cell data, where faces are
// found by comparing values), else the point values interpolated.
vec4 tetValue(vec4 lambda, mat4 scalars)
{
  return CELL_SCALARS ? scalars[0] : scalars * lambda;
}

// The face of a tet that barycentric coordinates lambda lie beyond: the one opposite the most negative
// coordinate (faces 1, 2, 0, 3 lie opposite vertices 0, 1, 2, 3).
uint tetraExitFace(vec4 lambda)
{
  uint face = 1u;
  float least = lambda.x;
  if (lambda.y < least) { least = lambda.y; face = 2u; }
  if (lambda.z < least) { least = lambda.z; face = 0u; }
  if (lambda.w < least) { face = 3u; }
  return face;
}

// The transfer functions, the blend modes' normalisation, shading and the compositing of a stretch.
#include "march_transfer.glsl"

// Whether p may lie in a cell: false where the occupancy grid's voxel touches no cell's box. seed: the
// voxel's seed cell, where a walk to p may start (-1: none); start: bvh's pair where a point query for p
// may start (0: the root).
bool mayHoldCell(RenderFrameBuffer frame, vec3 p, out int seed, out uint start)
{
  seed = -1;
  start = 0u;
  if ((frame.f.flags & RQV_RENDER_OCCUPANCY) == 0u)
    return true;
  const vec3 v = (p - frame.f.boxLo) * frame.f.occupancyScale;
  if (any(lessThan(v, vec3(0.0))))
    return false;
  const uvec3 dims = frame.f.occupancyDims;
  const uvec3 i = min(uvec3(v), dims - 1u);
  const uint bit = (i.z * dims.y + i.y) * dims.x + i.x;
  if ((frame.f.occupancy.v[bit >> 5] & (1u << (bit & 31u))) == 0u)
    return false;
  if ((frame.f.flags & RQV_RENDER_COHERENT) != 0u)
    seed = frame.f.occupancySeeds.v[bit];
  if ((frame.f.flags & RQV_RENDER_BVH_STARTS) != 0u)
    start = frame.f.occupancyStarts.v[bit];
  return true;
}

float hashUnit(uint x)
{
  x ^= x >> 16;
  x *= 0x7feb352du;
  x ^= x >> 15;
  x *= 0x846ca68bu;
  x ^= x >> 16;
  return float(x >> 8) * (1.0 / 16777216.0);
}

// What cellAt is asked: a sample's cell; a bisection's, towards the boundary, where a walk that steps out
// of the mesh is the answer (a sample's is not: a ray may enter the mesh again in a gap); the cell a
// shell entry's point lies on, known.
#define RQV_LOCATE_SAMPLE 0
#define RQV_LOCATE_BISECTION 1
#define RQV_LOCATE_SHELL_ENTRY 2

// The cell holding p (negative: none) and its coordinates: a walk from `near` (coherent frames; -1: none),
// then, where it fails, nothing where the occupancy grid's voxel touches no cell, a walk from the voxel's
// seed cell and a point query; for a shell entry the walk's first cell alone. `walked`: the first walk's
// answer. Every location in the marcher goes through this one function, and its walks through one call
// site: lavapipe inlines each call site, walk, Newton and traversal all, and its compile of the marcher
// (the first frame's largest stage) grows with their number.
int cellAt(RenderFrameBuffer frame, int near, vec3 nearPc, vec3 p, int ask, uint salt, out vec3 pc, out int walked)
{
  pc = vec3(0.0);
  walked = -1;
  const bool walks = (frame.f.flags & RQV_RENDER_COHERENT) != 0u;
  int from = walks ? near : -1;
  vec3 fromPc = nearPc;
  int seed = -1;
  uint start = 0u;
  [[dont_unroll]] for (int round = 0; round < 2; ++round)
  {
    if (from >= 0)
    {
      const int found = walk(frame, from, fromPc, p, ask == RQV_LOCATE_SHELL_ENTRY, pc);
      if (round == 0)
        walked = found;
      if (found >= 0 || (round == 0 && ask == RQV_LOCATE_BISECTION && found == -1) || ask == RQV_LOCATE_SHELL_ENTRY)
        return found;
    }
    if (round == 1)
      break;
    if (!mayHoldCell(frame, p, seed, start))
      return -1;
    from = ask == RQV_LOCATE_BISECTION ? -1 : seed; // (seed is -1 unless the frame is coherent)
    fromPc = from >= 0 ? parametricCentre(cellPointCount(uint(from))) : vec3(0.0);
  }
#if RQV_METHOD == RQV_METHOD_BVH
  return locateBelow(p, start, pc);
#else
  return locate(p, salt, pc);
#endif
}

int cellNear(RenderFrameBuffer frame, int near, vec3 nearPc, vec3 p, uint salt, out vec3 pc)
{
  int walked;
  return cellAt(frame, near, nearPc, p, RQV_LOCATE_BISECTION, salt, pc, walked);
}

// Where the ray (origin, 1 / direction) enters a box (not before its origin) and where it leaves it.
vec2 boxSpan(vec3 lo, vec3 hi, vec3 origin, vec3 inverse)
{
  const vec3 t0 = (lo - origin) * inverse, t1 = (hi - origin) * inverse;
  const vec3 tNear = min(t0, t1), tFar = max(t0, t1);
  return vec2(max(max(max(tNear.x, tNear.y), tNear.z), 0.0), min(min(tFar.x, tFar.y), tFar.z));
}

// A point along the ray in a cell: where cell data is integrated between two samples.
struct RayPoint
{
  float t;
  int cell;
  vec3 pc;
  vec4 value;
};

// Where the ray crosses the mesh's boundary between `in` (a point inside) and tOut (outside), by
// bisection to a 64th of the stretch: t on the boundary, with the cell, coordinates and value of the
// point found inside nearest it.
#define RQV_RENDER_BISECTIONS 6
RayPoint boundaryBetween(RenderFrameBuffer frame, vec3 origin, vec3 direction, RayPoint inner, float tOut, uint salt)
{
  for (int i = 0; i < RQV_RENDER_BISECTIONS; ++i)
  {
    const float tm = 0.5 * (inner.t + tOut);
    vec3 q;
    const int c = cellNear(frame, inner.cell, inner.pc, origin + tm * direction, salt + uint(i), q);
    const vec4 v = c >= 0 ? sampleValue(uint(c), q) : vec4(0.0);
    if (c >= 0 && !noValue(v))
      inner = RayPoint(tm, c, q, v);
    else
      tOut = tm;
  }
  inner.t = 0.5 * (inner.t + tOut);
  return inner;
}

// The value at the clipping plane (`plane`, a point found there) of the stretch the unclipped ray
// integrates across it: from the lattice sample `known` on one side to the lattice point tOther on the
// other, linear between the two; or, where the ray crosses the mesh's boundary before tOther, to that
// boundary point (by bisection, as the unclipped ray finds an exit). Renders clipped on either side of the
// plane (parallel ranks' regions) then add up to the unclipped one. Where neither applies (a boundary on
// the plane's own side), the value found at the plane itself. In two halves, so that the marcher's loop
// runs the bisection at its one call site: splitAtOther is false where the point at tOther is outside the
// mesh, and splitAcross takes the boundary the bisection from `known` to tOther found.
struct Split
{
  RayPoint known;
  float tOther;
  RayPoint plane;
};

bool splitAtOther(RenderFrameBuffer frame, vec3 origin, vec3 direction, Split split, uint salt, out vec4 value)
{
  vec3 q;
  const int c = cellNear(frame, split.known.cell, split.known.pc, origin + split.tOther * direction, salt, q);
  const vec4 other = c >= 0 ? sampleValue(uint(c), q) : vec4(0.0);
  const float u = (split.plane.t - split.known.t) / (split.tOther - split.known.t);
  value = mix(split.known.value, other, clamp(u, 0.0, 1.0));
  return c >= 0 && !noValue(other);
}

vec4 splitAcross(Split split, RayPoint boundary)
{
  const RayPoint known = split.known, plane = split.plane;
  const bool across = (boundary.t - plane.t) * (known.t - plane.t) < 0.0;
  return across && !noValue(boundary.value)
    ? mix(known.value, boundary.value, clamp((plane.t - known.t) / (boundary.t - known.t), 0.0, 1.0))
    : plane.value;
}

// The first face between `from` and `to` where the cell data changes from `from`'s value, by bisection to
// a 64th of the stretch; returns the point just past it (its cell, coordinates and value: `to`'s where the
// bisection found no cell in between) with t on the face.
RayPoint valueChangeBetween(RenderFrameBuffer frame, vec3 origin, vec3 direction, RayPoint from, RayPoint to, uint salt)
{
  float tA = from.t;
  int cell = from.cell;
  vec3 pc = from.pc;
  RayPoint beyond = to;
  for (int i = 0; i < RQV_RENDER_BISECTIONS; ++i)
  {
    const float tm = 0.5 * (tA + beyond.t);
    vec3 q;
    const int c = cellNear(frame, cell, pc, origin + tm * direction, salt + uint(i), q);
    const vec4 v = c >= 0 ? sampleValue(uint(c), q) : from.value;
    if (c >= 0 && sameValue(v, from.value))
    {
      tA = tm;
      cell = c;
      pc = q;
    }
    else
    {
      beyond.t = tm;
      if (c >= 0)
      {
        beyond.cell = c;
        beyond.pc = q;
        beyond.value = v;
      }
    }
  }
  beyond.t = 0.5 * (tA + beyond.t);
  return beyond;
}

void shadeAt(RenderFrameBuffer frame, RayPoint a, vec3 direction)
{
  if (!(SHADE || GRADIENT_OPACITY) || a.cell < 0)
    return;
  const vec3 g = fieldGradient(uint(a.cell), a.pc);
  const float len = length(g);
  shadeNormal = len > 0.0 ? g / len : vec3(0.0);
  shadeView = -direction;
  if (GRADIENT_OPACITY)
  {
    const float arg = min(len * frame.f.gradientLength, 0.25 / frame.f.normalScale);
    const float x = clamp((arg - frame.f.gradientMin) * frame.f.gradientScale, 0.0, float(frame.f.gradientEntries - 1u));
    const uint i = min(uint(x), frame.f.gradientEntries - 2u);
    gradientFactor = max(mix(frame.f.gradientOpacity.v[i], frame.f.gradientOpacity.v[i + 1u], x - float(i)), 0.0);
  }
}

// Composites the ray from point a to point b in one cell (the scalar linear between them, or the cell's).
void compositeWithin(RenderFrameBuffer frame, vec3 direction, inout vec4 colour, RayPoint a, RayPoint b)
{
  shadeAt(frame, a, direction);
  compositeStretch(frame, colour, a.value, CELL_SCALARS ? a.value : b.value, b.t - a.t);
}

// Composites the ray from point a to point b: the scalar linear between them (point data), or each
// cell's value up to the face where it changes (cell data).
void compositeBetween(RenderFrameBuffer frame, vec3 origin, vec3 direction, inout vec4 colour, RayPoint a, RayPoint b,
                      uint salt)
{
  shadeAt(frame, a, direction);
  if (CELL_SCALARS)
  {
    for (int c = 0; c < RQV_RENDER_MAX_WALK && !sameValue(a.value, b.value); ++c)
    {
      const RayPoint next = valueChangeBetween(frame, origin, direction, a, b, salt + 8u * uint(c));
      compositeStretch(frame, colour, a.value, a.value, next.t - a.t);
      a = next;
    }
    compositeStretch(frame, colour, a.value, a.value, b.t - a.t);
  }
  else
    compositeStretch(frame, colour, a.value, b.value, b.t - a.t);
}

void main()
{
  RenderFrameBuffer frame = params.frame;
  const uint slot = pixelIndex(); // where the colour goes
  uint index;                     // the pixel traced: its ray, jitter and depth
  if ((frame.f.flags & RQV_RENDER_PIXEL_LIST) != 0u)
  {
    if (slot >= frame.f.launchCount)
      return;
    index = frame.f.pixelList.v[slot];
  }
  else
  {
    if (slot >= frame.f.width * frame.f.height)
      return;
    index = slot;
  }
  const uint x = index % frame.f.width, y = index / frame.f.width;
  const vec3 target = frame.f.pixel00 + float(x) * frame.f.pixelDx + float(y) * frame.f.pixelDy;
  const bool parallel = (frame.f.flags & RQV_RENDER_PARALLEL) != 0u;
  const vec3 origin = parallel ? target : frame.f.eye;
  const vec3 direction = parallel ? frame.f.viewDirection : normalize(target - frame.f.eye);
  const bool walking = (frame.f.flags & RQV_RENDER_COHERENT) != 0u;

  // The ray's stretch inside the mesh's box, and before the opaque geometry.
  const vec3 inverse = 1.0 / direction;
  const vec2 box = boxSpan(frame.f.boxLo, frame.f.boxHi, origin, inverse);
  const float enter = box.x, boxLeave = box.y;
  float leave = boxLeave;
  if ((frame.f.flags & RQV_RENDER_DEPTH) != 0u)
    leave = min(leave, frame.f.maxDistance.v[index]);
  // The clipping planes cut the ray to one stretch (their half-spaces are convex); where that stretch
  // starts inside the mesh its entry point is located as the first sample, not entered by the shell.
  float enterAt = enter, planeLeave = 3.0e38;
  for (uint c = 0u; CLIPPING && c < frame.f.clipPlaneCount; ++c)
  {
    const vec4 plane = frame.f.clipPlanes[c];
    const float at = dot(plane.xyz, origin) + plane.w, rate = dot(plane.xyz, direction);
    if (rate > 0.0)
      enterAt = max(enterAt, -at / rate);
    else if (rate < 0.0)
      planeLeave = min(planeLeave, -at / rate);
    else if (at < 0.0)
      planeLeave = -1.0; // parallel to the plane, on its clipped side
  }
  const bool clippedExit = CLIPPING && planeLeave < leave; // (spelt so that no planes compile it away)
  leave = min(leave, planeLeave);
  const bool clippedEntry = CLIPPING && enterAt > enter;

  vec4 colour = vec4(0.0);
  const float step = frame.f.sampleDistance;
  // Sample k sits at first + k * step, the same positions whichever path is taken. The lattice box's
  // entry moves continuously from pixel to pixel, and so do the samples; a seed other than 0 jitters them
  // per pixel. Clipping planes and a piece's own box do not move them: a render clipped on either side of
  // a plane, or of a piece of the mesh, samples where the whole render does.
  const float phase = frame.f.seed == 0u ? 0.5 : hashUnit(index * 747796405u + frame.f.seed);
  const float first = boxSpan(frame.f.latticeLo, frame.f.latticeHi, origin, inverse).x + phase * step;
  // The first sample at or past where the ray's stretch starts.
  float kFirst = max(ceil((enterAt - first) / step), 0.0);
  if (first + kFirst * step < enterAt) // rounding
    kFirst += 1.0;
  int cell = -1;
  int tetraCell = -1; // the tet whose barycentric coordinates lambda hold, advancing by lambdaStep a sample
  vec4 lambda = vec4(0.0), lambdaStep = vec4(0.0);
  mat4 tetraScalars = mat4(0.0);
  vec3 previousPc = vec3(0.5);
  float k = kFirst;
  // The last sample inside the mesh (its distance, scalar, cell and coordinates), while the ray is inside;
  // the last point known to be outside (the box entry to begin with) or the shell's entry, otherwise.
  bool inside = false;
  RayPoint last = RayPoint(0.0, -1, vec3(0.0), vec4(0.0));
  // (A step before the box: a mesh face on the box's face is entered at about `enter`, either side of it
  // by rounding.)
  float outsideT = clippedEntry ? enterAt : max(enter - step, 0.0);
#if defined(RQV_RAY_PIPELINE) || defined(RQV_RAY_QUERY)
  const bool shell = walking && (frame.f.flags & RQV_RENDER_SHELL) != 0u;
#else
  const bool shell = false;
#endif
  bool findEntry = shell && !clippedEntry;
  // Gaps: where the walk from the last point inside steps out of the mesh and yet the sample is inside,
  // the shell's ray is asked (probing) whether the ray enters the mesh again before the sample; where it
  // does (reentry), the ray left the mesh in between and the gap is empty, as in VTK's mappers, instead of
  // being interpolated across. Gaps thinner than gapMin are not looked for (nor re-found at their own entry).
  bool probing = false, probed = false;
  float reentry = -1.0;
  const float gapMin = step / 64.0;
  bool ended = false; // the stretch's last point (at `leave`) is composited
  int firstCell = -1; // where the ray first entered the mesh (RQV_RENDER_HITS)
  float firstT = 0.0;
  // An entry pass (entering, at entryT) takes the point where the ray enters the mesh as a sample of its own,
  // located where the samples are (one call site): a shell entry's point on the entered cell, or, for a ray
  // clipped where it may be inside the mesh, the point on the plane. A stretch thinner than a step past
  // either (a silhouette, a thin shell) then runs from where the ray enters to where it leaves instead of
  // falling between samples.
  bool entering = clippedEntry && enterAt <= leave;
  float entryT = enterAt;
  int entryAsk = RQV_LOCATE_SAMPLE;
  // (The shell's entry comes first even where no sample falls before `leave`: the entry is a sample. While
  // inside past the last sample where the ray stops inside the box, one more pass takes the point where it
  // stops, at a clipping plane or the opaque geometry, as the last sample.)
  const bool stopsInBox = leave < boxLeave;
  while ((entering || findEntry || first + k * step <= leave || (inside && !ended && stopsInBox)) && colour.a < 0.99)
  {
    // What the pass composites: the stretch from `from` to `to`, after the bisection for the boundary
    // between `inner` (a point inside) and tOut where the ray enters the mesh (crossing 1: the boundary is
    // `from`) or leaves it (2: `to`). One bisection call site for both (cellAt says why).
    bool composite = false;
    int crossing = 0;
    RayPoint from = last, to = last, inner = last;
    float tOut = leave;
    float t = leave;
    vec3 pc = vec3(0.0);
    int found = -1;
    bool transparentTet = false, gap = false;
    // A clipping plane's split (splitStart or splitEnd) that needs the bisection too, before the crossing's.
    bool splitBisects = false, splitEnd = false;
    Split split = Split(last, 0.0, last);
#if defined(RQV_RAY_PIPELINE) || defined(RQV_RAY_QUERY)
    if (findEntry)
    {
      // From the last point known to be outside (an entry before it was taken already); or, probing, from
      // just past the last point inside to the sample.
      const FaceHit entry = traceShell(origin, direction, probing ? last.t + gapMin : outsideT,
        probing ? min(first + k * step, leave) : leave);
      findEntry = false;
      if (probing)
      {
        probing = false;
        probed = true;
        reentry = entry.primitive >= 0 ? entry.t : -1.0;
        continue; // the same sample again, with the answer
      }
      if (entry.primitive < 0)
        break;
      // The first sample at or past the entry; the entered cell starts the walk.
      k = max(k, ceil((entry.t - first) / step));
      cell = frame.f.shellCells.v[entry.primitive];
      previousPc = parametricCentre(cellPointCount(uint(cell)));
      outsideT = entry.t;
      entering = true; // the entry itself is the next sample
      entryT = entry.t;
      entryAsk = RQV_LOCATE_SHELL_ENTRY;
      continue;
    }
#endif
    // Past the last sample (inside): the point where the ray stops is the last sample.
    const bool atEnd = !entering && first + k * step > leave;
    t = entering ? entryT : atEnd ? leave : first + k * step;
    const vec3 p = origin + t * direction;
    bool cachedScalar = false;
    bool leftMesh = false; // the walk from the last sample's cell stepped out through a boundary face
    if (atEnd)
      tetraCell = -1; // not a step along: the general walk locates it
    if (walking && HAS_TETRA && !entering && tetraCell >= 0 && tetraCell == cell)
    {
      // Still in the tet of the previous sample, or across its faces into neighbouring tets.
      lambda += lambdaStep;
      for (int hop = 0; hop <= RQV_RENDER_MAX_WALK; ++hop)
      {
        if (min(min(lambda.x, lambda.y), min(lambda.z, lambda.w)) >= -RQV_INSIDE_TOLERANCE)
        {
          found = tetraCell;
          pc = lambda.yzw;
          cachedScalar = hop == 0;
          break;
        }
        bool atFace = false;
        uint face = tetraExitFace(lambda);
        if (inside && last.cell == tetraCell && last.t < t)
        {
          // The ray leaves this tet before p: the stretch up to its face, where the field (linear in the
          // tet) has its kink along the ray, exactly.
          const float u = (t - last.t) / step;
          const vec4 atLast = lambda - u * lambdaStep;
          // ... and on across that face (the first the ray reaches, which the most negative coordinate at
          // p need not be).
          const uint faceOpposite[4] = uint[4](1u, 2u, 0u, 3u);
          float e = u;
          for (int c = 0; c < 4; ++c)
            if (lambdaStep[c] < 0.0 && max(atLast[c], 0.0) / -lambdaStep[c] < e)
            {
              e = max(atLast[c], 0.0) / -lambdaStep[c];
              face = faceOpposite[c];
            }
          const vec4 atExit = atLast + e * lambdaStep;
          const RayPoint exitPoint = RayPoint(last.t + e * step, tetraCell, atExit.yzw, tetValue(atExit, tetraScalars));
          compositeWithin(frame, direction, colour, last, exitPoint);
          last = exitPoint;
          atFace = true;
        }
        const int next = frame.f.neighbours.v[uint(tetraCell) * frame.f.neighbourStride + face];
        if (next < 0 || hop == RQV_RENDER_MAX_WALK || cellPointCount(uint(next)) != 4)
        {
          leftMesh = next < 0;
          cell = next; // a boundary, a far jump or another cell type: the general walk takes over
          tetraCell = -1;
          break;
        }
        tetraCell = next;
        tetraEnter(frame, uint(next), p, step * direction, lambda, lambdaStep);
        tetraScalars = tetScalars(frame, uint(next));
        if (atFace)
        {
          // On from the face, in the next tet (its own value, for cell data).
          last.cell = next;
          last.value = CELL_SCALARS ? tetraScalars[0] : last.value;
        }
      }
    }
    if (found < 0)
    {
      // On from the last sample's cell; or entering the mesh, or lost by the walk.
      int walked;
      found = cellAt(frame, cell, previousPc, p, entering ? entryAsk : RQV_LOCATE_SAMPLE,
        index * 4096u + (entering ? 4095u : uint(k)), pc, walked);
      leftMesh = leftMesh || (walking && cell >= 0 && walked == -1);
    }
    if (walking && HAS_TETRA && !entering && found >= 0 && !cachedScalar && cellPointCount(uint(found)) == 4)
    {
      // A tet reached another way (or a new one of the hops above): its state and scalars.
      if (found != tetraCell)
        tetraEnter(frame, uint(found), p, step * direction, lambda, lambdaStep);
      tetraCell = found;
      tetraScalars = tetScalars(frame, uint(found));
      cachedScalar = true;
      const vec4 lo = min(min(tetraScalars[0], tetraScalars[1]), min(tetraScalars[2], tetraScalars[3]));
      const vec4 hi = max(max(tetraScalars[0], tetraScalars[1]), max(tetraScalars[2], tetraScalars[3]));
      transparentTet = BLEND == RQV_BLEND_COMPOSITE && transparentRange(frame, lo, hi);
    }
    const vec4 value = found < 0 ? vec4(0.0)
      : cachedScalar ? tetValue(lambda, tetraScalars) : sampleValue(uint(found), pc);
    const bool sampled = found >= 0 && !noValue(value);
    if (entering)
    {
      entering = false;
      if (sampled)
      {
        inside = true;
        last = RayPoint(t, found, pc, value);
        cell = found;
        previousPc = pc;
        if (firstCell < 0)
        {
          firstCell = found;
          firstT = t;
        }
      }
      else if (entryAsk == RQV_LOCATE_SAMPLE)
        findEntry = shell; // outside the mesh at the plane: the shell's ray finds where the ray enters it
      continue;
    }
    if (sampled && inside && leftMesh && shell && !probed && t > last.t + gapMin)
    {
      probing = true; // is this a gap? the shell's ray answers, then this sample is taken again
      findEntry = true;
      continue;
    }
    gap = sampled && inside && reentry >= 0.0; // out at a boundary face, in again at reentry
    const uint salt = index * 4096u + uint(k);
    if (sampled && !gap)
    {
      RayPoint here = RayPoint(t, found, pc, value);
      // At a clipping plane, the value there as the unclipped ray has it (splitValue): the stretch's end
      // where the plane stops the ray, or its start from a clipped entry to the first sample, so that a
      // render clipped on the plane's other side adds up. (The two exclude each other: one call site.)
      from = last;
      splitEnd = atEnd && clippedExit && !CELL_SCALARS;
      const bool splitStart = inside && clippedEntry && k == kFirst && last.t == enterAt && !CELL_SCALARS && !atEnd;
      if (splitEnd || splitStart)
      {
        split = splitEnd ? Split(last, first + k * step, here) : Split(here, t - step, last);
        vec4 v;
        splitBisects = !splitAtOther(frame, origin, direction, split, salt + 96u, v);
        if (splitEnd)
          here.value = v;
        else
          from.value = v;
      }
      // Entering where the shell's ray gave no entry sample: from the boundary, found by bisection back
      // towards the last point outside.
      if (!inside)
      {
        crossing = 1;
        inner = here;
        tOut = outsideT;
      }
      to = here;
      composite = true;
      inside = true;
      last = here;
      ended = atEnd;
    }
    else
    {
      outsideT = t;
      if (inside)
      {
        // Leaving: the stretch up to the boundary, found by bisection (before the gap's far side, where
        // there is a gap); the shell's next entry is looked for from there (a ray through a folded shell
        // may enter again before this sample).
        crossing = 2;
        from = inner = last;
        tOut = gap ? reentry : t;
        composite = true;
      }
      inside = false;
      findEntry = shell; // out of the mesh: one ray to where it enters again
      if (gap)
      {
        found = -1;
        k -= 1.0; // this sample again, from the gap's far side
      }
    }
    // The split's bisection (round 0), then the crossing's (1), at one call site.
    [[dont_unroll]] for (int round = splitBisects ? 0 : 1; round < (crossing != 0 ? 2 : 1); ++round)
    {
      const bool splitting = round == 0;
      const RayPoint boundary = boundaryBetween(frame, origin, direction, splitting ? split.known : inner,
        splitting ? split.tOther : tOut, splitting ? salt + 97u : salt);
      if (round == 0)
      {
        // The split's value (at the stretch's end: the sample just taken, which the crossing may start from).
        const vec4 v = splitAcross(split, boundary);
        if (splitEnd)
          to.value = last.value = inner.value = v;
        else
          from.value = v;
      }
      else if (crossing == 1)
      {
        from = boundary;
        if (firstCell < 0)
        {
          firstCell = boundary.cell;
          firstT = boundary.t;
        }
      }
      else
      {
        to = boundary;
        outsideT = gap ? min(boundary.t, reentry) : boundary.t;
      }
    }
    if (composite)
      compositeBetween(frame, origin, direction, colour, from, to, salt + (crossing != 0 ? 64u : 0u));
    if (transparentTet && found >= 0)
    {
      // Empty space: a tet whose values all map to zero opacity holds nothing to see; its later samples
      // are skipped up to the last one still inside it (the coordinates tell which that is), and that one
      // becomes the last sample.
      float ahead = 1e30; // samples ahead that stay in the tet
      for (int c = 0; c < 4; ++c)
        if (lambdaStep[c] < 0.0)
          ahead = min(ahead, floor((lambda[c] + RQV_INSIDE_TOLERANCE) / -lambdaStep[c]));
      const float skip = min(ahead, max(0.0, floor((leave - t) / step)));
      if (skip >= 1.0)
      {
        k += skip;
        lambda += skip * lambdaStep;
        pc = lambda.yzw;
        last = RayPoint(first + k * step, found, pc, tetValue(lambda, tetraScalars));
      }
    }
    if (found < 0)
      tetraCell = -1;
    cell = found;
    previousPc = pc;
    k += 1.0;
    probed = false; // (a probe's answer is for its sample only)
    reentry = -1.0;
  }
  if (inside && !ended && colour.a < 0.99)
  {
    // Inside at the box's far side: the mesh's boundary before it, by bisection (outside the loop: a pass of
    // the loop for it, which would leave the bisection one call site, measured slower).
    const uint salt = index * 4096u + 4000u;
    const RayPoint exit = boundaryBetween(frame, origin, direction, last, leave, salt);
    compositeBetween(frame, origin, direction, colour, last, exit, salt + 64u);
  }
  if (BLEND == RQV_BLEND_MAXIMUM || BLEND == RQV_BLEND_MINIMUM)
  {
    // VTK's image mappers: the extreme's colour and its opacity (not per unit length), premultiplied.
    const vec4 c = componentTransfer(frame, 0u, blendExtreme);
    const float a = blendAny ? clamp(c.a * frame.f.opacityUnit, 0.0, 1.0) : 0.0;
    colour = vec4(c.rgb * a, a);
  }
  else if (BLEND == RQV_BLEND_AVERAGE)
  {
    const float g = blendLength > 0.0 ? clamp(blendSum / blendLength, 0.0, 1.0) : 0.0;
    colour = blendLength > 0.0 ? vec4(g, g, g, 1.0) : vec4(0.0);
  }
  else if (BLEND == RQV_BLEND_ADDITIVE)
  {
    const float g = clamp(blendSum, 0.0, 1.0);
    colour = blendAny ? vec4(g, g, g, 1.0) : vec4(0.0);
  }
  frame.f.image.v[slot] = packUnorm4x8(colour);
  if ((frame.f.flags & RQV_RENDER_HITS) != 0u)
  {
    frame.f.hits.v[2u * slot] = uint(firstCell + 1);
    frame.f.hits.v[2u * slot + 1u] = floatBitsToUint(firstT);
  }
}
