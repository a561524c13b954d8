// Traversal through traceRayEXT from a ray-generation shader, for devices with ray-tracing pipelines
// but no ray queries. Same functions as trace_query.glsl; the hit shaders fill the payload.
#ifndef RQV_TRACE_GLSL
#define RQV_TRACE_GLSL

#extension GL_EXT_ray_tracing : require
#include "payload.glsl"
#include "trace_common.glsl"

layout(set = 0, binding = 0) uniform accelerationStructureEXT sceneStructure;
layout(location = 0) rayPayloadEXT RayPayload payload;

int traceCellBoxes(vec3 p, out vec3 pc)
{
  payload.primitive = -1;
  payload.pc = vec3(0.0);
  // The intersection shader runs the point-in-cell test and reports only a confirmed cell.
  traceRayEXT(sceneStructure, gl_RayFlagsTerminateOnFirstHitEXT, 0xFF, 0, 0, 0, p, 0.0, RQV_POINT_RAY_DIRECTION,
    RQV_POINT_RAY_LENGTH, 0);
  pc = payload.pc;
  return payload.primitive;
}

FaceHit traceFaces(vec3 origin, vec3 direction, float tmax, bool cullBackFaces)
{
  payload.primitive = -1;
  const uint flags = gl_RayFlagsOpaqueEXT | (cullBackFaces ? gl_RayFlagsCullBackFacingTrianglesEXT : 0u);
  traceRayEXT(sceneStructure, flags, 0xFF, 0, 0, 0, origin, 0.0, direction, tmax, 0);
  FaceHit hit;
  hit.primitive = payload.primitive;
  hit.frontFace = payload.frontFace != 0u;
  hit.t = payload.primitive >= 0 ? payload.t : tmax;
  hit.edge = payload.primitive >= 0 ? payload.pc.x : 1.0;
  return hit;
}

#ifdef RQV_MARCHER
layout(set = 0, binding = 1) uniform accelerationStructureEXT shellStructure;

// As in trace_query.glsl. The shell's triangles use the pipeline's second hit group (a triangle group
// whatever the method's own geometry is).
FaceHit traceShell(vec3 origin, vec3 direction, float tmin, float tmax)
{
  payload.primitive = -1;
  traceRayEXT(shellStructure, gl_RayFlagsOpaqueEXT | gl_RayFlagsCullBackFacingTrianglesEXT, 0xFF, 1, 0, 0, origin,
    tmin, direction, tmax, 0);
  FaceHit hit;
  hit.primitive = payload.primitive;
  hit.frontFace = true;
  hit.t = payload.primitive >= 0 ? payload.t : tmax;
  hit.edge = 1.0; // not read by the marcher
  return hit;
}
#endif

#endif
