// A query kernel on the device: a compute pipeline (software bvh, or ray queries) or a ray-tracing
// pipeline (ray generation + miss + one hit group), specialised to the scene by constants.
#pragma once

#include "Kernels/Device.h"
#include "Kernels/shaders/shared.h"

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace rqv
{

// The SPIR-V compiled at build time from Kernels/shaders and Kernels/methods; throws for unknown names.
const std::vector<std::uint32_t>& spirv(const std::string& name);

using SpecialisationValues = std::array<std::uint32_t, RQV_SC_COUNT>;


struct HitGroup
{
  std::string closestHit;
  std::string intersection; // procedural boxes only
};

struct KernelShaders
{
  std::string main;               // compute shader, or ray-generation shader on the pipeline path
  std::string miss;               // pipeline path only
  std::vector<HitGroup> hitGroups; // pipeline path: group i answers traces with sbtRecordOffset i
  bool pipeline = false;
  std::uint32_t accelerationStructures = 0; // bound at set 0, bindings 0 .. n - 1
  std::uint32_t pushConstantBytes = 0;      // 0: gpu::QueryParams (the query and march kernels)
};

class Kernel
{
public:
  Kernel(Device& device, const KernelShaders& shaders, const SpecialisationValues& values);
  ~Kernel();
  Kernel(const Kernel&) = delete;
  Kernel& operator=(const Kernel&) = delete;

  void bindAccelerationStructure(std::uint32_t binding, VkAccelerationStructureKHR structure);
  // Records one launch of `count` invocations (count <= maxLaunch()).
  void record(VkCommandBuffer cmd, const gpu::QueryParams& params, std::uint32_t count) const;
  // A compute kernel's launch of `count` invocations with push constants of its own layout
  // (KernelShaders::pushConstantBytes of them).
  void dispatch(VkCommandBuffer cmd, const void* pushConstants, std::uint32_t count) const;
  std::uint32_t maxLaunch() const;
  std::uint32_t localSize() const { return localSize_; }

private:
  VkShaderModule module(const std::string& name);

  Device& device_;
  KernelShaders shaders_;
  std::uint32_t localSize_ = 64;
  std::uint32_t pushBytes_ = sizeof(gpu::QueryParams);
  std::vector<VkShaderModule> modules_;
  VkDescriptorSetLayout setLayout_ = VK_NULL_HANDLE;
  VkDescriptorPool pool_ = VK_NULL_HANDLE;
  VkDescriptorSet set_ = VK_NULL_HANDLE;
  VkPipelineLayout layout_ = VK_NULL_HANDLE;
  VkPipeline pipeline_ = VK_NULL_HANDLE;
  Buffer shaderBindingTable_;
  VkStridedDeviceAddressRegionKHR raygenRegion_{}, missRegion_{}, hitRegion_{}, callableRegion_{};
};

} // namespace rqv
