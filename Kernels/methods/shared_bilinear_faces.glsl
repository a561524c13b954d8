// shared-bilinear-faces (§7): shared-faces plus the exact bilinear-patch test inside bounding tetrahedra.
#define RQV_BILINEAR_PATCHES
#include "shared_faces.glsl"
