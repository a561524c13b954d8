// Traversal through ray queries from a compute shader (the path lavapipe offers).
// The methods call traceCellBoxes / traceFaces and never see which path they run on.
#ifndef RQV_TRACE_GLSL
#define RQV_TRACE_GLSL

#extension GL_EXT_ray_query : require
#include "payload.glsl"
#include "trace_common.glsl"

layout(set = 0, binding = 0) uniform accelerationStructureEXT sceneStructure;

// The cell whose box holds p and whose point-in-cell test accepts p (-1 when none): the paper's
// vanishingly short ray, one software test per candidate box.
int traceCellBoxes(vec3 p, out vec3 pc)
{
  rayQueryEXT query;
  rayQueryInitializeEXT(query, sceneStructure, gl_RayFlagsNoneEXT, 0xFF, p, 0.0, RQV_POINT_RAY_DIRECTION,
    RQV_POINT_RAY_LENGTH);
  int found = -1;
  pc = vec3(0.0);
  while (rayQueryProceedEXT(query))
  {
    if (rayQueryGetIntersectionTypeEXT(query, false) != gl_RayQueryCandidateIntersectionAABBEXT)
      continue;
    const uint cell = globalPrimitive(rayQueryGetIntersectionInstanceIdEXT(query, false),
      rayQueryGetIntersectionPrimitiveIndexEXT(query, false));
    vec3 candidate;
    if (pointInCell(cell, p, candidate))
    {
      found = int(cell);
      pc = candidate;
      rayQueryTerminateEXT(query);
    }
  }
  return found;
}

// The closest triangle along the ray, all in the traversal unit: no software test in between.
FaceHit traceFaces(vec3 origin, vec3 direction, float tmax, bool cullBackFaces)
{
  rayQueryEXT query;
  const uint flags = gl_RayFlagsOpaqueEXT | (cullBackFaces ? gl_RayFlagsCullBackFacingTrianglesEXT : 0u);
  rayQueryInitializeEXT(query, sceneStructure, flags, 0xFF, origin, 0.0, direction, tmax);
  while (rayQueryProceedEXT(query))
  {
  }
  FaceHit hit;
  hit.primitive = -1;
  hit.frontFace = false;
  hit.t = tmax;
  hit.edge = 1.0;
  if (rayQueryGetIntersectionTypeEXT(query, true) == gl_RayQueryCommittedIntersectionTriangleEXT)
  {
    hit.primitive = int(globalPrimitive(rayQueryGetIntersectionInstanceIdEXT(query, true),
      rayQueryGetIntersectionPrimitiveIndexEXT(query, true)));
    hit.frontFace = rayQueryGetIntersectionFrontFaceEXT(query, true);
    hit.t = rayQueryGetIntersectionTEXT(query, true);
    const vec2 barycentrics = rayQueryGetIntersectionBarycentricsEXT(query, true);
    hit.edge = min(min(barycentrics.x, barycentrics.y), 1.0 - barycentrics.x - barycentrics.y);
  }
  return hit;
}

#ifdef RQV_MARCHER
layout(set = 0, binding = 1) uniform accelerationStructureEXT shellStructure;

// The next place, within (tmin, tmax), where the ray enters the mesh: the shell's triangles face
// outwards, so only front faces (entries) count.
FaceHit traceShell(vec3 origin, vec3 direction, float tmin, float tmax)
{
  rayQueryEXT query;
  rayQueryInitializeEXT(query, shellStructure, gl_RayFlagsOpaqueEXT | gl_RayFlagsCullBackFacingTrianglesEXT, 0xFF,
    origin, tmin, direction, tmax);
  while (rayQueryProceedEXT(query))
  {
  }
  FaceHit hit;
  hit.primitive = -1;
  hit.frontFace = true;
  hit.t = tmax;
  hit.edge = 1.0; // not read by the marcher
  if (rayQueryGetIntersectionTypeEXT(query, true) == gl_RayQueryCommittedIntersectionTriangleEXT)
  {
    hit.primitive = int(globalPrimitive(rayQueryGetIntersectionInstanceIdEXT(query, true),
      rayQueryGetIntersectionPrimitiveIndexEXT(query, true)));
    hit.t = rayQueryGetIntersectionTEXT(query, true);
  }
  return hit;
}
#endif

#endif
