// The rule behind method "auto".
#pragma once

#include "Kernels/Scene.h"

#include <string>

namespace rqv
{

// Below this |volume| / longest edge^3 a cell is thinner than float resolves along a ray: the face methods
// cannot tell its faces apart (STABILITY.md: slivers of 1e-9, pyramids 1e-7 high).
constexpr double kFaceMethodsThinnestCell = 1e-7;

// What "auto" runs, for point queries and frames alike, on every device and mesh (README, "The five
// methods"): bvh needs no acceleration structures or face sharing, is exact on every mesh, and measured
// fastest everywhere (BENCHMARKS.md); the face methods cannot be exact on some scenes (whyInexact).
constexpr Method kAutoMethod = Method::Bvh;

// Why `method` cannot be exact on this scene (STABILITY.md), or "" where it can: the face methods on a face
// of more than two cells, an unresolved non-conforming interface or a cell thinner than float resolves
// along a ray; rep-faces and shared-faces also near non-planar quads. Shares the scene's faces if that was
// not done yet.
std::string whyInexact(Scene& scene, Method method);

} // namespace rqv
