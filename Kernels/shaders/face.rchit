#version 460
#extension GL_EXT_ray_tracing : require
#extension GL_GOOGLE_include_directive : require
#include "buffers.glsl"
#include "payload.glsl"

layout(location = 0) rayPayloadInEXT RayPayload payload;
hitAttributeEXT vec2 barycentrics;

void main()
{
  payload.primitive = int(globalPrimitive(gl_InstanceID, gl_PrimitiveID));
  payload.frontFace = gl_HitKindEXT == gl_HitKindFrontFacingTriangleEXT ? 1u : 0u;
  payload.t = gl_HitTEXT;
  payload.pc.x = min(min(barycentrics.x, barycentrics.y), 1.0 - barycentrics.x - barycentrics.y);
}
