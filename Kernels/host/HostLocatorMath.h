// HostLocator's private helpers, shared by its construction (HostLocatorBuild.cpp) and its walk
// (HostLocator.cpp): the face-slot layout and the affine frame solve.
#ifndef RQV_HOST_LOCATOR_MATH_H
#define RQV_HOST_LOCATOR_MATH_H

#include "Kernels/Mesh.h"
#include "Kernels/reference/CpuReference.h"

#include <glm/glm.hpp>

#include <cstdint>
#include <limits>

namespace rqv
{
namespace host
{

constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();
constexpr int kFaceSlots = 6;

inline glm::dvec3 point(const double* p)
{
  return { p[0], p[1], p[2] };
}

// The triple product a . (b x c): the determinant of the rows a, b, c.
inline double det3(const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& c)
{
  return glm::dot(a, glm::cross(b, c));
}

// The reference's frame solve (reference::solveInFrame), for a cell's gathered corners or in the mesh.
using reference::solveInFrame;

inline void solveInFrame(const double pts[8][3], const int axes[3], const double p[3], double pcoords[3])
{
  solveInFrame([&](int i) { return pts[i]; }, axes, p, pcoords);
}

inline void solveInFrame(const Mesh& mesh, std::size_t cell, const int axes[3], const double p[3], double pcoords[3])
{
  const std::int64_t* ids = mesh.cellPoints(cell);
  solveInFrame([&](int i) { return &mesh.points[3 * ids[i]]; }, axes, p, pcoords);
}

// The parametric axes of a cell's affine frame: the edges from vertex 0 to these vertices (VTK's order).
inline const int* frameAxes(CellType type)
{
  static const int tet[3] = { 1, 2, 3 }, wedge[3] = { 1, 2, 3 }, hex[3] = { 1, 3, 4 };
  return type == CellType::Hexahedron || type == CellType::Pyramid ? hex : type == CellType::Wedge ? wedge : tet;
}

} // namespace host
} // namespace rqv

#endif
