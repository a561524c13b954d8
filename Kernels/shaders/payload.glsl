// What the hit shaders of the ray-tracing-pipeline path hand back to the ray-generation shader.
#ifndef RQV_PAYLOAD_GLSL
#define RQV_PAYLOAD_GLSL

struct RayPayload
{
  int primitive;  // global primitive id ((instance << RQV_GROUP_BITS) | primitive), -1 for a miss
  uint frontFace; // triangles: 1 when the ray hit the front side
  float t;        // triangles: distance along the ray
  vec3 pc;        // cell boxes: parametric coordinates from the point-in-cell test; triangles: x the
                  // hit's smallest barycentric (FaceHit::edge)
};

uint globalPrimitive(uint instance, uint primitive)
{
  return (instance << RQV_GROUP_BITS) | primitive;
}

#endif
