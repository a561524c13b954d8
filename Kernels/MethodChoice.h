// The rule behind method "auto".
#pragma once

#include "Kernels/Scene.h"

#include <string>

namespace rqv
{

// Below this |volume| / longest edge^3 a cell is thinner than float resolves along a ray: the face methods
// cannot tell its faces apart (STABILITY.md: slivers of 1e-9, pyramids 1e-7 high).
constexpr double kFaceMethodsThinnestCell = 1e-7;

// What "auto" chooses for: point queries (the locator, the probe filter) or frames (the volume mapper).
enum class MethodUse
{
  Queries,
  Frames
};

// Picks a method for the scene and what it is for; documented in README.md (bvh, as measured on every
// device and mesh so far).
Method chooseMethod(const Scene& scene, MethodUse use = MethodUse::Queries);

// Why `method` cannot be exact on this scene (STABILITY.md), or "" where it can: the face methods on a face
// of more than two cells, an unresolved non-conforming interface or a cell thinner than float resolves
// along a ray; rep-faces and shared-faces also near non-planar quads. Shares the scene's faces if that was
// not done yet.
std::string whyInexact(Scene& scene, Method method);

} // namespace rqv
