// Acceleration structures: one BLAS per group of at most 2^20 primitives under one TLAS (the paper's
// pre-splitting, which bounds the build's scratch memory), each BLAS compacted after its build.
// Callers pass primitives already in spatial order (lavapipe's builder splits by input order).
#pragma once

#include "Kernels/Bvh.h"
#include "Kernels/Device.h"

#include <string>
#include <vector>

namespace rqv
{

class AccelerationStructure
{
public:
  AccelerationStructure() = default;
  ~AccelerationStructure();
  AccelerationStructure(AccelerationStructure&& other) noexcept;
  AccelerationStructure& operator=(AccelerationStructure&& other) noexcept;

  // Procedural boxes (rt-bvh): primitive i of the whole list is box i.
  // `presplit` false builds one BLAS for everything (measurements of what pre-splitting saves).
  static AccelerationStructure fromBoxes(
    Device& device, MemoryTracker* owner, const std::vector<Box>& boxes, bool presplit = true);
  // Triangles (face methods): 3 point ids each into `vertices` (float xyz, vertexStride bytes apart);
  // primitive i is triangle i.
  static AccelerationStructure fromTriangles(Device& device, MemoryTracker* owner, const Buffer& vertices,
    std::uint32_t vertexCount, const std::vector<std::uint32_t>& triangleIndices, bool presplit = true,
    std::uint32_t vertexStride = 3 * sizeof(float));

  explicit operator bool() const { return tlas_ != VK_NULL_HANDLE; }
  VkAccelerationStructureKHR tlas() const { return tlas_; }
  std::size_t groupCount() const { return blas_.size(); }

private:
  struct Level
  {
    VkAccelerationStructureKHR handle = VK_NULL_HANDLE;
    Buffer storage;
  };
  void release();
  void buildTopLevel(MemoryTracker* owner);

  Device* device_ = nullptr;
  std::vector<Level> blas_;
  VkAccelerationStructureKHR tlas_ = VK_NULL_HANDLE;
  Buffer tlasStorage_;
};

} // namespace rqv
