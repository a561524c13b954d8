// The rule behind method "auto".
#pragma once

#include "Kernels/Scene.h"

namespace rqv
{

// Below this |volume| / longest edge^3 a cell is thinner than float resolves along a ray: the face methods
// cannot tell its faces apart (STABILITY.md: slivers of 1e-9, pyramids 1e-7 high).
constexpr double kFaceMethodsThinnestCell = 1e-7;

// Whether the face methods answer exactly on a scene whose faces have been shared (STABILITY.md): no
// non-conforming interface left unshared and no cell too thin for float along a ray. (Faces shared by
// more than two cells make the sharing itself fail.)
bool faceMethodsAreExact(const SceneStatistics& statistics);

// Picks a method from what the scene holds and what the device offers; documented in README.md.
Method chooseMethod(Scene& scene);

// The same rule for a device described by these flags (what chooseMethod reads from the scene's device),
// so that the GPU branch can be tested on any machine.
Method chooseMethod(Scene& scene, bool rayTracing, bool cpu);

} // namespace rqv
