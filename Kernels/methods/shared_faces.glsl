// shared-faces (§6.2): each face once, wound to face its front cell, with the cells in front and behind;
// the side the ray hits names the cell, no software test in between. Non-planar quads are two triangles
// (the paper's approximation: wrong answers are confined to their bounding tetrahedra).
// shared-bilinear-faces (§7) includes this file with RQV_BILINEAR_PATCHES: a non-planar quad is then its
// bounding tetrahedron, triangles facing away from the patch and tagged; a back-face hit of a tagged
// triangle means p is inside that tetrahedron, and one ray/patch test picks the side.
#include "../shaders/faces.glsl"
#ifdef RQV_BILINEAR_PATCHES
#include "../shaders/garp.glsl"
#endif

#ifdef RQV_BILINEAR_PATCHES
float segmentDistance(vec3 p, vec3 a, vec3 b)
{
  const vec3 ab = b - a;
  const float along = clamp(dot(p - a, ab) / max(dot(ab, ab), 1e-37), 0.0, 1.0);
  return length(p - (a + along * ab));
}
#endif

// The cell the hit names. When that is -1 (the ray came from outside the mesh into the face's cell), `inside`
// gets that cell and `away` how far p is from the face it may lie on (the face; for a bounding tetrahedron's
// triangle the patch, by its nearest crossing of the ray's line).
int sharedFaceCell(FaceHit hit, vec3 p, vec3 direction, out int inside, out float away)
{
  const int front = params.faceCells.v[2 * hit.primitive];
  const int back = params.faceCells.v[2 * hit.primitive + 1];
  inside = front;
  away = hit.t;
#ifdef RQV_BILINEAR_PATCHES
  // Tagged triangles store -(quad + 2) and the side of the patch they lie on.
  if (BILINEAR && front < -1)
  {
    const BilinearQuad quad = params.faceQuads.v[-(front + 2)];
    const int near = back == 0 ? quad.cells.x : quad.cells.y; // the cell beyond this triangle
    const int far = back == 0 ? quad.cells.y : quad.cells.x;
    // Crossings anywhere ahead, not only before the hit: the patch lies inside its (convex) bounding
    // tetrahedron, so no crossing can come after the ray leaves it; and a nearly planar quad's tetrahedron
    // is so flat that float rounding may report its far triangle as the nearer one, with the crossing
    // just past the reported hit.
    const vec3 q00 = meshVertex(quad.ids.x), q10 = meshVertex(quad.ids.y), q11 = meshVertex(quad.ids.z),
               q01 = meshVertex(quad.ids.w);
    const int crossings = patchCrossings(p, direction, 3.0e38, q00, q10, q11, q01, away);
    // Near the patch's edges is near the patch (a ray through an edge may be tangent to it there).
    away = min(away, min(min(segmentDistance(p, q00, q10), segmentDistance(p, q10, q11)),
                       min(segmentDistance(p, q11, q01), segmentDistance(p, q01, q00))));
    inside = max(near, far);
    if (hit.frontFace)
      return near;
    return (crossings & 1) != 0 ? far : near;
  }
#endif
  return hit.frontFace ? front : back;
}

// A ray that names a cell proves p is inside it: from outside, the first face any ray meets is the one it
// enters the mesh by, seen from behind. A ray that says "outside" proves nothing near the boundary: p may lie
// on it, rounded out of the mesh by an ulp, and a ray from there can leave and enter the mesh again (a
// non-convex boundary). So every ray is tried before -1; if none names a cell, a point within float
// resolution of a face it passed is in that face's cell. (Only points near the mesh cast rays at all: the
// ray-length grid answers -1 at once elsewhere.)
int locate(vec3 p, uint query, out vec3 pc)
{
  pc = vec3(0.0);
  float tmax, backoff;
  vec3 centre;
  if (!faceRayRange(p, tmax, centre, backoff))
    return -1;
  // Rays start a float resolution behind p (faces.glsl); within twice that of a face counts as on it.
  int boundary = -1;
  float boundaryDistance = 3.0e38;
  for (uint attempt = 0u; attempt < attemptsWithProbe(); ++attempt)
  {
    const bool probe = isProbe(attempt);
    if (probe && boundaryDistance <= 2.0 * backoff)
      break; // a ray already passed a face at p
    const vec3 direction = queryDirection(query, probe ? 3u : attempt, p, centre);
    const vec3 origin = p - backoff * direction;
    const FaceHit hit = traceFaces(origin, direction, probe ? 2.0 * backoff : tmax + backoff, false);
    if (hit.primitive < 0)
      continue; // no face within reach: outside, or a ray that slipped along an edge
    if (probe)
    {
      // A face within float resolution of p (faces.glsl): p is in a cell on either side of it. (A bounding
      // tetrahedron's triangle is not the patch: its quad's own proximity test decided above.)
      const int front = params.faceCells.v[2 * hit.primitive], back = params.faceCells.v[2 * hit.primitive + 1];
      if (front >= 0 || (front == -1 && back >= 0))
      {
        boundary = front >= 0 ? front : back;
        boundaryDistance = 0.0;
      }
      break;
    }
    int inside;
    float away;
    const int cell = sharedFaceCell(hit, origin, direction, inside, away);
    if (cell >= 0)
    {
      boundary = cell;
      boundaryDistance = 0.0;
      // A hit at an edge may name a neighbour around it (faces.glsl): the next ray decides, while one is
      // left; this answer stands if none names a cell.
      if (hit.edge < RQV_EDGE_AMBIGUITY && attempt + 2u < attemptsWithProbe())
        continue;
      break;
    }
    if (inside >= 0 && away < boundaryDistance)
    {
      boundaryDistance = away;
      boundary = inside;
    }
  }
  if (boundaryDistance > 2.0 * backoff)
    return -1;
  // One call site: lavapipe compiles every inlined copy of Newton when it creates a kernel.
  if (outputNeedsParametric())
    cellParametric(uint(boundary), p, pc);
  return boundary;
}
