// The rule behind method "auto".
#pragma once

#include "Kernels/Scene.h"

namespace rqv
{

// Picks a method from what the scene holds and what the device offers; documented in README.md.
Method chooseMethod(Scene& scene);

} // namespace rqv
