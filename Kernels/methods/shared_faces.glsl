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

int sharedFaceCell(FaceHit hit, vec3 p, vec3 direction)
{
  const int front = params.faceCells.v[2 * hit.primitive];
  const int back = params.faceCells.v[2 * hit.primitive + 1];
#ifdef RQV_BILINEAR_PATCHES
  // Tagged triangles store -(quad + 2) and the side of the patch they lie on.
  if (BILINEAR && front < -1)
  {
    const BilinearQuad quad = params.faceQuads.v[-(front + 2)];
    const int near = back == 0 ? quad.cells.x : quad.cells.y; // the cell beyond this triangle
    const int far = back == 0 ? quad.cells.y : quad.cells.x;
    if (hit.frontFace)
      return near;
    // Crossings anywhere ahead, not only before the hit: the patch lies inside its (convex) bounding
    // tetrahedron, so no crossing can come after the ray leaves it; and a nearly planar quad's tetrahedron
    // is so flat that float rounding may report its far triangle as the nearer one, with the crossing
    // just past the reported hit.
    const int crossings = patchCrossings(p, direction, 3.0e38, meshVertex(quad.ids.x), meshVertex(quad.ids.y),
      meshVertex(quad.ids.z), meshVertex(quad.ids.w));
    return (crossings & 1) != 0 ? far : near;
  }
#endif
  return hit.frontFace ? front : back;
}

int locate(vec3 p, uint query, out vec3 pc)
{
  pc = vec3(0.0);
  const float tmax = rayLengthAt(p);
  if (tmax < 0.0)
    return -1;
  for (uint attempt = 0u; attempt < rayAttempts(); ++attempt)
  {
    const vec3 direction = queryDirection(query, attempt, p);
    const FaceHit hit = traceFaces(p, direction, tmax, false);
    if (hit.primitive < 0)
      continue; // no face within reach: outside, or a ray that slipped along an edge
    int cell = sharedFaceCell(hit, p, direction);
    // A boundary face hit from outside at distance ~0: p lies on the mesh's boundary, in the face's cell
    // (the ray merely started out of the mesh).
    if (cell < 0 && hit.t <= RQV_INSIDE_TOLERANCE * tmax && params.faceCells.v[2 * hit.primitive] >= 0)
      cell = params.faceCells.v[2 * hit.primitive];
    if (cell >= 0 && outputNeedsParametric())
      cellParametric(uint(cell), p, pc);
    return cell;
  }
  return -1;
}
