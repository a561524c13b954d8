// rep-faces (§6.1): every cell's faces as inward-facing triangles, traced with back-face culling so that a
// neighbour's coplanar copy is never hit; the closest face names the cell; one final point-in-cell test
// removes the false positives of points outside the mesh (whose rays pass into a cell unseen).
#include "../shaders/faces.glsl"

uint trianglesPerCell(uint points)
{
  return points == 4u ? 4u : points == 5u ? 6u : points == 6u ? 8u : 12u;
}

int repFaceCell(int triangle)
{
  // Uniform meshes emit a fixed number of triangles per cell, in cell order: no table is needed.
  return CELL_STRIDE != 0u ? int(uint(triangle) / trianglesPerCell(CELL_STRIDE)) : params.faceCells.v[triangle];
}

int locate(vec3 p, uint query, out vec3 pc)
{
  pc = vec3(0.0);
  float tmax, backoff;
  vec3 centre;
  if (!faceRayRange(p, tmax, centre, backoff))
    return -1;
  for (uint attempt = 0u; attempt < attemptsWithProbe(); ++attempt)
  {
    // The probe (faces.glsl) sees every cell's copy of the faces at p, culling none.
    const bool probe = isProbe(attempt);
    const vec3 direction = queryDirection(query, probe ? 3u : attempt, p, centre);
    const FaceHit hit = traceFaces(p - backoff * direction, direction, probe ? 2.0 * backoff : tmax + backoff, !probe);
    if (hit.primitive < 0)
      continue;
    const int cell = repFaceCell(hit.primitive);
    if (!FINAL_TEST || pointNearCell(uint(cell), p, pc))
      return cell;
  }
  return -1;
}
