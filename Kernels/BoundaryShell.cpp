#include "Kernels/BoundaryShell.h"

#include <OpenMesh/Core/Mesh/PolyMesh_ArrayKernelT.hh>
#include <OpenMesh/Core/System/omstream.hh>

#include <algorithm>

namespace rqv
{
namespace
{

struct ShellTraits : OpenMesh::DefaultTraits
{
  using Point = OpenMesh::Vec3f;
  VertexAttributes(OpenMesh::Attributes::Status);
  FaceAttributes(OpenMesh::Attributes::Status);
};
using ShellMesh = OpenMesh::PolyMesh_ArrayKernelT<ShellTraits>;

} // namespace

BoundaryShell boundaryShell(const SceneData& data, const FaceSet& faces)
{
  BoundaryShell shell;
  ShellMesh mesh;
  OpenMesh::FPropHandleT<std::int32_t> cellOfFace;
  mesh.add_property(cellOfFace, "cell");
  // Welded ids, so that repeated points (seams in the numbering) do not cut the surface open.
  const std::vector<std::uint32_t> welded = weldedPointIds(data);
  std::vector<ShellMesh::VertexHandle> vertexOf(data.pointCount());
  auto vertex = [&](std::uint32_t id) {
    const std::uint32_t w = welded[id];
    if (!vertexOf[w].is_valid())
    {
      const float* p = data.vertex(w);
      vertexOf[w] = mesh.add_vertex(ShellMesh::Point(p[0], p[1], p[2]));
    }
    return vertexOf[w];
  };
  // Non-manifold spots are counted, not printed: OpenMesh would report each on standard error.
  const bool wasReporting = omerr().is_enabled();
  omerr().disable();
  for (const SharedFace& face : faces.faces)
  {
    if (face.back >= 0)
      continue;
    ++shell.faces;
    // Shared faces are wound to face their (front) cell, inwards: reverse for the outward shell.
    std::uint32_t outward[4];
    for (int k = 0; k < face.size; ++k)
      outward[k] = face.ids[face.size - 1 - k];
    std::vector<ShellMesh::VertexHandle> loop;
    for (int k = 0; k < face.size; ++k)
      loop.push_back(vertex(outward[k]));
    const ShellMesh::FaceHandle handle = mesh.add_face(loop);
    if (handle.is_valid())
      mesh.property(cellOfFace, handle) = face.front;
    else
      ++shell.nonManifoldFaces;
    // The traced triangles come from every boundary face, refused ones too: a ray must still find them.
    if (face.size == 3)
      shell.triangles.insert(shell.triangles.end(), outward, outward + 3);
    else if (std::min(outward[0], outward[2]) < std::min(outward[1], outward[3]))
      shell.triangles.insert(
        shell.triangles.end(), { outward[0], outward[1], outward[2], outward[0], outward[2], outward[3] });
    else
      shell.triangles.insert(
        shell.triangles.end(), { outward[0], outward[1], outward[3], outward[1], outward[2], outward[3] });
    shell.cells.insert(shell.cells.end(), face.size == 3 ? 1 : 2, face.front);
  }
  if (wasReporting)
    omerr().enable();
  for (auto edge : mesh.edges())
    shell.openEdges += mesh.is_boundary(edge) ? 1 : 0;
  return shell;
}

} // namespace rqv
