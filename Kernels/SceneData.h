// Internal: the device-ready copy of a mesh and the lazily uploaded buffers that methods share.
// Not part of the public API (Scene.h is).
#pragma once

#include "Kernels/Bvh.h"
#include "Kernels/Device.h"
#include "Kernels/Mesh.h"
#include "Kernels/Scene.h"

#include <cstdint>
#include <vector>

namespace rqv
{

struct SceneData
{
  double origin[3] = { 0, 0, 0 };
  std::vector<float> vertices;                 // xyz per point, relative to origin
  std::vector<std::uint32_t> cellIndices;      // point ids, cells in Morton order
  std::vector<std::uint32_t> cellOffsets;      // cells + 1 entries; only for mixed meshes
  std::uint32_t cellStride = 0;                // points per cell when uniform, else 0
  std::vector<std::int64_t> sortedToOriginal;  // the mesh's own id of each sorted cell
  std::vector<float> scalars;                  // per point, or per sorted cell: `components` each
  std::uint32_t components = 1;
  ScalarAssociation association = ScalarAssociation::None;
  bool hasType[4] = { false, false, false, false }; // tetra, pyramid, wedge, hexahedron
  float longestEdge = 0;
  SceneStatistics statistics;

  std::size_t cellCount() const { return sortedToOriginal.size(); }
  std::size_t pointCount() const { return vertices.size() / 3; }
  std::uint32_t cellFirst(std::size_t c) const { return cellStride ? std::uint32_t(c * cellStride) : cellOffsets[c]; }
  std::uint32_t cellSize(std::size_t c) const
  {
    return cellStride ? cellStride : cellOffsets[c + 1] - cellOffsets[c];
  }
  const float* vertex(std::uint32_t point) const { return vertices.data() + 3 * std::size_t(point); }
  std::vector<Box> cellBoxes() const;
  // The box of the vertices, recentred (all zero without vertices).
  Box vertexBox() const;
  // cellBoxes() grown by what the point-in-cell tests accept beyond a cell (RQV_INSIDE_TOLERANCE of its
  // size) and by float rounding: every point a test accepts lies in its cell's box (bvh, rt-bvh).
  std::vector<Box> queryBoxes() const;

  static SceneData fromMesh(const Mesh& mesh);
};

// Which shared buffers a method's kernel reads: nothing else is uploaded for it.
struct BufferNeeds
{
  bool vertices = false;
  bool cells = false; // indices, plus offsets for mixed meshes
  bool scalars = false;
  bool tetCorners = false; // each tet's four corners in cell order (BuildOptions::tetCorners)
};

class SharedBuffers
{
public:
  SharedBuffers(Device& device, const SceneData& data)
    : device_(device)
    , data_(data)
  {
  }
  // The points as 16-byte records (x, y, z, 0): a GPU reads each with one aligned 16-byte load, where
  // 12-byte points take three loads and a fifth of them straddle two 32-byte sectors.
  const Buffer& vertices();
  static constexpr std::uint32_t kVertexStride = 4 * sizeof(float);
  const Buffer& cellIndices();
  const Buffer& cellOffsets(); // an empty handle for uniform meshes (the kernel never reads it)
  const Buffer& scalars();
  // A mesh of tets only: each tet's four corners (the points' floats) in cell order, 12 floats a tet,
  // read as three 16-byte loads.
  const Buffer& tetCorners();
  void dropScalars() { scalars_.reset(); }
  // Bytes of the buffers `needs` names, by name.
  void report(const BufferNeeds& needs, MemoryReport& report) const;

private:
  Device& device_;
  const SceneData& data_;
  MemoryTracker memory_;
  Buffer vertices_, cellIndices_, cellOffsets_, scalars_, tetCorners_;
};

} // namespace rqv
