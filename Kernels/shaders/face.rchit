#version 460
#extension GL_EXT_ray_tracing : require
#extension GL_GOOGLE_include_directive : require
#include "buffers.glsl"
#include "payload.glsl"

layout(location = 0) rayPayloadInEXT RayPayload payload;

void main()
{
  payload.primitive = int(globalPrimitive(gl_InstanceID, gl_PrimitiveID));
  payload.frontFace = gl_HitKindEXT == gl_HitKindFrontFacingTriangleEXT ? 1u : 0u;
  payload.t = gl_HitTEXT;
}
