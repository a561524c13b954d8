// The mesh's boundary shell: its boundary faces as an OpenMesh halfedge surface, tagged with the cell
// behind each face. A closed 2-manifold for a sound mesh; open edges betray cracks, hanging nodes or
// holes; faces OpenMesh refuses are non-manifold spots. The ray marcher traces its triangles (outward
// facing) to find where a ray enters the mesh, and which cell it enters.
// Why OpenMesh here and not for the face sharing itself: the interior faces of a volume mesh are not a
// manifold surface (every interior edge has many faces around it), so the sharing is a sort of face keys;
// the boundary of a sound mesh is a surface, which is what a halfedge structure is for.
#pragma once

#include "Kernels/FaceSharing.h"

#include <cstdint>
#include <vector>

namespace rqv
{

struct BoundaryShell
{
  std::vector<std::uint32_t> triangles; // counter-clockwise seen from outside the mesh; scene point ids
  std::vector<std::int32_t> cells;      // the (sorted) cell behind each triangle
  std::size_t faces = 0;                // boundary faces
  std::size_t nonManifoldFaces = 0;     // faces the halfedge surface could not take
  std::size_t openEdges = 0;            // edges with a boundary face on one side only
  bool closed() const { return nonManifoldFaces == 0 && openEdges == 0; }
};

BoundaryShell boundaryShell(const SceneData& data, const FaceSet& faces);

} // namespace rqv
