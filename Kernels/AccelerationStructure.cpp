#include "Kernels/AccelerationStructure.h"

#include "Kernels/shaders/shared.h"

#include <algorithm>
#include <cstring>
#include <functional>

namespace rqv
{
namespace
{

constexpr VkBufferUsageFlags kBuildInput =
  VK_BUFFER_USAGE_ACCELERATION_STRUCTURE_BUILD_INPUT_READ_ONLY_BIT_KHR | VK_BUFFER_USAGE_STORAGE_BUFFER_BIT;

VkAccelerationStructureKHR createStructure(Device& device, const Buffer& storage, VkAccelerationStructureTypeKHR type)
{
  VkAccelerationStructureCreateInfoKHR info{ VK_STRUCTURE_TYPE_ACCELERATION_STRUCTURE_CREATE_INFO_KHR };
  info.buffer = storage.handle();
  info.size = storage.size();
  info.type = type;
  VkAccelerationStructureKHR handle;
  checkVk(device.rt().createAccelerationStructure(device.handle(), &info, nullptr, &handle),
    "create acceleration structure");
  return handle;
}

VkDeviceAddress structureAddress(Device& device, VkAccelerationStructureKHR handle)
{
  VkAccelerationStructureDeviceAddressInfoKHR info{ VK_STRUCTURE_TYPE_ACCELERATION_STRUCTURE_DEVICE_ADDRESS_INFO_KHR };
  info.accelerationStructure = handle;
  return device.rt().getAddress(device.handle(), &info);
}

VkDeviceAddress alignUp(VkDeviceAddress a, VkDeviceAddress alignment)
{
  return alignment ? (a + alignment - 1) / alignment * alignment : a;
}

void buildBarrier(VkCommandBuffer cmd)
{
  VkMemoryBarrier barrier{ VK_STRUCTURE_TYPE_MEMORY_BARRIER };
  barrier.srcAccessMask = VK_ACCESS_ACCELERATION_STRUCTURE_WRITE_BIT_KHR;
  barrier.dstAccessMask = VK_ACCESS_ACCELERATION_STRUCTURE_READ_BIT_KHR | VK_ACCESS_ACCELERATION_STRUCTURE_WRITE_BIT_KHR;
  vkCmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_ACCELERATION_STRUCTURE_BUILD_BIT_KHR,
    VK_PIPELINE_STAGE_ACCELERATION_STRUCTURE_BUILD_BIT_KHR, 0, 1, &barrier, 0, nullptr, 0, nullptr);
}

// Builds one compacted BLAS for `count` primitives described by `geometry`.
VkAccelerationStructureKHR buildCompactedBlas(Device& device, MemoryTracker* owner,
  const VkAccelerationStructureGeometryKHR& geometry, std::uint32_t count, Buffer& storageOut)
{
  VkAccelerationStructureBuildGeometryInfoKHR build{ VK_STRUCTURE_TYPE_ACCELERATION_STRUCTURE_BUILD_GEOMETRY_INFO_KHR };
  build.type = VK_ACCELERATION_STRUCTURE_TYPE_BOTTOM_LEVEL_KHR;
  build.flags = VK_BUILD_ACCELERATION_STRUCTURE_PREFER_FAST_TRACE_BIT_KHR |
    VK_BUILD_ACCELERATION_STRUCTURE_ALLOW_COMPACTION_BIT_KHR;
  build.mode = VK_BUILD_ACCELERATION_STRUCTURE_MODE_BUILD_KHR;
  build.geometryCount = 1;
  build.pGeometries = &geometry;
  VkAccelerationStructureBuildSizesInfoKHR sizes{ VK_STRUCTURE_TYPE_ACCELERATION_STRUCTURE_BUILD_SIZES_INFO_KHR };
  device.rt().getBuildSizes(device.handle(), VK_ACCELERATION_STRUCTURE_BUILD_TYPE_DEVICE_KHR, &build, &count, &sizes);

  Buffer storage(device, "blas (uncompacted)", sizes.accelerationStructureSize,
    VK_BUFFER_USAGE_ACCELERATION_STRUCTURE_STORAGE_BIT_KHR, MemoryUse::Device, owner);
  const VkDeviceAddress align = device.info().minAccelerationStructureScratchOffsetAlignment;
  Buffer scratch(device, "blas build scratch", sizes.buildScratchSize + align, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT,
    MemoryUse::Device, owner);
  VkAccelerationStructureKHR full = createStructure(device, storage, VK_ACCELERATION_STRUCTURE_TYPE_BOTTOM_LEVEL_KHR);

  VkQueryPoolCreateInfo poolInfo{ VK_STRUCTURE_TYPE_QUERY_POOL_CREATE_INFO };
  poolInfo.queryType = VK_QUERY_TYPE_ACCELERATION_STRUCTURE_COMPACTED_SIZE_KHR;
  poolInfo.queryCount = 1;
  VkQueryPool pool;
  checkVk(vkCreateQueryPool(device.handle(), &poolInfo, nullptr, &pool), "create query pool");

  build.dstAccelerationStructure = full;
  build.scratchData.deviceAddress = alignUp(scratch.address(), align);
  VkAccelerationStructureBuildRangeInfoKHR range{ count, 0, 0, 0 };
  const VkAccelerationStructureBuildRangeInfoKHR* ranges = &range;
  VkDeviceSize compactSize = 0;
  try
  {
    device.submit([&](VkCommandBuffer cmd) {
      vkCmdResetQueryPool(cmd, pool, 0, 1);
      device.rt().cmdBuild(cmd, 1, &build, &ranges);
      buildBarrier(cmd);
      device.rt().cmdWriteProperties(
        cmd, 1, &full, VK_QUERY_TYPE_ACCELERATION_STRUCTURE_COMPACTED_SIZE_KHR, pool, 0);
    });
    checkVk(vkGetQueryPoolResults(device.handle(), pool, 0, 1, sizeof(compactSize), &compactSize,
              sizeof(compactSize), VK_QUERY_RESULT_64_BIT | VK_QUERY_RESULT_WAIT_BIT),
      "read compacted size");
  }
  catch (...)
  {
    vkDestroyQueryPool(device.handle(), pool, nullptr);
    device.rt().destroyAccelerationStructure(device.handle(), full, nullptr);
    throw;
  }
  vkDestroyQueryPool(device.handle(), pool, nullptr);
  scratch.reset();

  storageOut = Buffer(device, "blas", compactSize, VK_BUFFER_USAGE_ACCELERATION_STRUCTURE_STORAGE_BIT_KHR,
    MemoryUse::Device, owner);
  VkAccelerationStructureKHR compact =
    createStructure(device, storageOut, VK_ACCELERATION_STRUCTURE_TYPE_BOTTOM_LEVEL_KHR);
  device.submit([&](VkCommandBuffer cmd) {
    VkCopyAccelerationStructureInfoKHR copy{ VK_STRUCTURE_TYPE_COPY_ACCELERATION_STRUCTURE_INFO_KHR };
    copy.src = full;
    copy.dst = compact;
    copy.mode = VK_COPY_ACCELERATION_STRUCTURE_MODE_COMPACT_KHR;
    device.rt().cmdCopy(cmd, &copy);
  });
  device.rt().destroyAccelerationStructure(device.handle(), full, nullptr);
  return compact;
}

} // namespace

AccelerationStructure::~AccelerationStructure()
{
  release();
}

AccelerationStructure::AccelerationStructure(AccelerationStructure&& other) noexcept
{
  *this = std::move(other);
}

AccelerationStructure& AccelerationStructure::operator=(AccelerationStructure&& other) noexcept
{
  if (this != &other)
  {
    release();
    device_ = other.device_;
    blas_ = std::move(other.blas_);
    tlas_ = other.tlas_;
    tlasStorage_ = std::move(other.tlasStorage_);
    other.tlas_ = VK_NULL_HANDLE;
    other.blas_.clear();
  }
  return *this;
}

void AccelerationStructure::release()
{
  if (!device_)
    return;
  if (tlas_)
    device_->rt().destroyAccelerationStructure(device_->handle(), tlas_, nullptr);
  for (Level& level : blas_)
    if (level.handle)
      device_->rt().destroyAccelerationStructure(device_->handle(), level.handle, nullptr);
  tlas_ = VK_NULL_HANDLE;
  blas_.clear();
  tlasStorage_.reset();
}

AccelerationStructure AccelerationStructure::fromBoxes(
  Device& device, MemoryTracker* owner, const std::vector<Box>& boxes, bool presplit)
{
  // One instance of everything keeps ids right: (0 << RQV_GROUP_BITS) | primitive is the primitive.
  const std::size_t groupSize = presplit ? std::size_t(1) << RQV_GROUP_BITS : std::max<std::size_t>(1, boxes.size());
  static_assert(sizeof(Box) == sizeof(VkAabbPositionsKHR), "Box must be laid out as VkAabbPositionsKHR");
  AccelerationStructure result;
  result.device_ = &device;
  for (std::size_t first = 0; first < boxes.size(); first += groupSize)
  {
    const auto count = static_cast<std::uint32_t>(std::min(groupSize, boxes.size() - first));
    // Only this group's boxes are on the device at a time: the input is build-only data.
    Buffer input(device, "blas input boxes", count * sizeof(Box), kBuildInput, MemoryUse::Device, owner);
    input.upload(boxes.data() + first, count * sizeof(Box));
    VkAccelerationStructureGeometryKHR geometry{ VK_STRUCTURE_TYPE_ACCELERATION_STRUCTURE_GEOMETRY_KHR };
    geometry.geometryType = VK_GEOMETRY_TYPE_AABBS_KHR;
    geometry.flags = VK_GEOMETRY_OPAQUE_BIT_KHR;
    geometry.geometry.aabbs.sType = VK_STRUCTURE_TYPE_ACCELERATION_STRUCTURE_GEOMETRY_AABBS_DATA_KHR;
    geometry.geometry.aabbs.data.deviceAddress = input.address();
    geometry.geometry.aabbs.stride = sizeof(Box);
    Level level;
    level.handle = buildCompactedBlas(device, owner, geometry, count, level.storage);
    result.blas_.push_back(std::move(level));
  }
  result.buildTopLevel(owner);
  return result;
}

AccelerationStructure AccelerationStructure::fromTriangles(Device& device, MemoryTracker* owner,
  const Buffer& vertices, std::uint32_t vertexCount, const std::vector<std::uint32_t>& triangleIndices, bool presplit,
  std::uint32_t vertexStride)
{
  AccelerationStructure result;
  result.device_ = &device;
  const std::size_t triangles = triangleIndices.size() / 3;
  const std::size_t groupSize = presplit ? std::size_t(1) << RQV_GROUP_BITS : std::max<std::size_t>(1, triangles);
  for (std::size_t first = 0; first < triangles; first += groupSize)
  {
    const auto count = static_cast<std::uint32_t>(std::min(groupSize, triangles - first));
    Buffer input(device, "blas input triangles", count * 3 * sizeof(std::uint32_t), kBuildInput, MemoryUse::Device, owner);
    input.upload(triangleIndices.data() + 3 * first, count * 3 * sizeof(std::uint32_t));
    VkAccelerationStructureGeometryKHR geometry{ VK_STRUCTURE_TYPE_ACCELERATION_STRUCTURE_GEOMETRY_KHR };
    geometry.geometryType = VK_GEOMETRY_TYPE_TRIANGLES_KHR;
    geometry.flags = VK_GEOMETRY_OPAQUE_BIT_KHR;
    auto& t = geometry.geometry.triangles;
    t.sType = VK_STRUCTURE_TYPE_ACCELERATION_STRUCTURE_GEOMETRY_TRIANGLES_DATA_KHR;
    t.vertexFormat = VK_FORMAT_R32G32B32_SFLOAT;
    t.vertexData.deviceAddress = vertices.address();
    t.vertexStride = vertexStride;
    t.maxVertex = vertexCount ? vertexCount - 1 : 0;
    t.indexType = VK_INDEX_TYPE_UINT32;
    t.indexData.deviceAddress = input.address();
    Level level;
    level.handle = buildCompactedBlas(device, owner, geometry, count, level.storage);
    result.blas_.push_back(std::move(level));
  }
  result.buildTopLevel(owner);
  return result;
}

void AccelerationStructure::buildTopLevel(MemoryTracker* owner)
{
  Device& device = *device_;
  std::vector<VkAccelerationStructureInstanceKHR> instances(blas_.size());
  for (std::size_t i = 0; i < blas_.size(); ++i)
  {
    VkAccelerationStructureInstanceKHR& instance = instances[i];
    std::memset(&instance, 0, sizeof(instance));
    instance.transform.matrix[0][0] = instance.transform.matrix[1][1] = instance.transform.matrix[2][2] = 1.0f;
    instance.instanceCustomIndex = static_cast<std::uint32_t>(i);
    instance.mask = 0xFF;
    instance.accelerationStructureReference = structureAddress(device, blas_[i].handle);
  }
  Buffer instanceBuffer(device, "tlas input instances",
    std::max<std::size_t>(1, instances.size()) * sizeof(VkAccelerationStructureInstanceKHR), kBuildInput,
    MemoryUse::Device, owner);
  instanceBuffer.upload(instances.data(), instances.size() * sizeof(VkAccelerationStructureInstanceKHR));

  VkAccelerationStructureGeometryKHR geometry{ VK_STRUCTURE_TYPE_ACCELERATION_STRUCTURE_GEOMETRY_KHR };
  geometry.geometryType = VK_GEOMETRY_TYPE_INSTANCES_KHR;
  geometry.geometry.instances.sType = VK_STRUCTURE_TYPE_ACCELERATION_STRUCTURE_GEOMETRY_INSTANCES_DATA_KHR;
  geometry.geometry.instances.data.deviceAddress = instanceBuffer.address();
  VkAccelerationStructureBuildGeometryInfoKHR build{ VK_STRUCTURE_TYPE_ACCELERATION_STRUCTURE_BUILD_GEOMETRY_INFO_KHR };
  build.type = VK_ACCELERATION_STRUCTURE_TYPE_TOP_LEVEL_KHR;
  build.flags = VK_BUILD_ACCELERATION_STRUCTURE_PREFER_FAST_TRACE_BIT_KHR;
  build.mode = VK_BUILD_ACCELERATION_STRUCTURE_MODE_BUILD_KHR;
  build.geometryCount = 1;
  build.pGeometries = &geometry;
  const auto count = static_cast<std::uint32_t>(instances.size());
  VkAccelerationStructureBuildSizesInfoKHR sizes{ VK_STRUCTURE_TYPE_ACCELERATION_STRUCTURE_BUILD_SIZES_INFO_KHR };
  device.rt().getBuildSizes(device.handle(), VK_ACCELERATION_STRUCTURE_BUILD_TYPE_DEVICE_KHR, &build, &count, &sizes);
  tlasStorage_ = Buffer(device, "tlas", sizes.accelerationStructureSize,
    VK_BUFFER_USAGE_ACCELERATION_STRUCTURE_STORAGE_BIT_KHR, MemoryUse::Device, owner);
  const VkDeviceAddress align = device.info().minAccelerationStructureScratchOffsetAlignment;
  Buffer scratch(device, "tlas build scratch", sizes.buildScratchSize + align, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT,
    MemoryUse::Device, owner);
  tlas_ = createStructure(device, tlasStorage_, VK_ACCELERATION_STRUCTURE_TYPE_TOP_LEVEL_KHR);
  build.dstAccelerationStructure = tlas_;
  build.scratchData.deviceAddress = alignUp(scratch.address(), align);
  VkAccelerationStructureBuildRangeInfoKHR range{ count, 0, 0, 0 };
  const VkAccelerationStructureBuildRangeInfoKHR* ranges = &range;
  device.submit([&](VkCommandBuffer cmd) { device.rt().cmdBuild(cmd, 1, &build, &ranges); });
}

} // namespace rqv
