// The ray marcher's structures built once per scene (RenderStructures.cpp) and kept in its render state:
// the occupancy grid with its seeds, bvh's start pairs per voxel, the tets' records.
#pragma once

#include "Kernels/SceneImpl.h"

#include <algorithm>

namespace rqv
{

template <typename T>
void uploadInto(Device& device, Buffer& buffer, MemoryTracker* owner, const char* name, const T* data, std::size_t count)
{
  const std::uint64_t bytes = std::max<std::uint64_t>(count * sizeof(T), 16);
  if (!buffer || buffer.size() < bytes)
    buffer = Buffer(device, name, bytes, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, MemoryUse::Device, owner);
  buffer.upload(data, count * sizeof(T));
}

void buildOccupancy(Device& device, const SceneData& data, Scene::Impl::RenderState& state);
void buildBvhStarts(Device& device, const SceneData& data, const MethodImpl& bvh, Scene::Impl::RenderState& state);
void buildTetRecords(Device& device, const SceneData& data, Scene::Impl::RenderState& state);

} // namespace rqv
