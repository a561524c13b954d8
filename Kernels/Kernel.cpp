#include "Kernels/Kernel.h"

#include <algorithm>
#include <cstring>

namespace rqv
{
namespace
{

constexpr VkShaderStageFlags kAllStages = VK_SHADER_STAGE_COMPUTE_BIT | VK_SHADER_STAGE_RAYGEN_BIT_KHR |
  VK_SHADER_STAGE_MISS_BIT_KHR | VK_SHADER_STAGE_CLOSEST_HIT_BIT_KHR | VK_SHADER_STAGE_INTERSECTION_BIT_KHR;

std::uint32_t alignUp(std::uint32_t v, std::uint32_t a)
{
  return a ? (v + a - 1) / a * a : v;
}

} // namespace

Kernel::Kernel(Device& device, const KernelShaders& shaders, const SpecialisationValues& values)
  : device_(device)
  , shaders_(shaders)
  , localSize_(values[RQV_SC_LOCAL_SIZE])
  , pushBytes_(shaders.pushConstantBytes ? shaders.pushConstantBytes : std::uint32_t(sizeof(gpu::QueryParams)))
{
  if (shaders.pipeline && !device.info().rayTracingPipeline)
    throw Unsupported("ray-tracing pipeline kernel on a device without rayTracingPipeline");

  const VkShaderStageFlags stages = shaders.pipeline
    ? (kAllStages & ~VK_SHADER_STAGE_COMPUTE_BIT)
    : VK_SHADER_STAGE_COMPUTE_BIT;
  if (shaders.accelerationStructures > 0)
  {
    std::vector<VkDescriptorSetLayoutBinding> bindings(shaders.accelerationStructures);
    for (std::uint32_t b = 0; b < shaders.accelerationStructures; ++b)
    {
      bindings[b] = {};
      bindings[b].binding = b;
      bindings[b].descriptorType = VK_DESCRIPTOR_TYPE_ACCELERATION_STRUCTURE_KHR;
      bindings[b].descriptorCount = 1;
      bindings[b].stageFlags = stages;
    }
    VkDescriptorSetLayoutCreateInfo info{ VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO };
    info.bindingCount = shaders.accelerationStructures;
    info.pBindings = bindings.data();
    checkVk(vkCreateDescriptorSetLayout(device.handle(), &info, nullptr, &setLayout_), "create set layout");
    VkDescriptorPoolSize size{ VK_DESCRIPTOR_TYPE_ACCELERATION_STRUCTURE_KHR, shaders.accelerationStructures };
    VkDescriptorPoolCreateInfo poolInfo{ VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO };
    poolInfo.maxSets = 1;
    poolInfo.poolSizeCount = 1;
    poolInfo.pPoolSizes = &size;
    checkVk(vkCreateDescriptorPool(device.handle(), &poolInfo, nullptr, &pool_), "create descriptor pool");
    VkDescriptorSetAllocateInfo alloc{ VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO };
    alloc.descriptorPool = pool_;
    alloc.descriptorSetCount = 1;
    alloc.pSetLayouts = &setLayout_;
    checkVk(vkAllocateDescriptorSets(device.handle(), &alloc, &set_), "allocate descriptor set");
  }
  VkPushConstantRange push{ stages, 0, pushBytes_ };
  VkPipelineLayoutCreateInfo layoutInfo{ VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO };
  layoutInfo.setLayoutCount = setLayout_ ? 1 : 0;
  layoutInfo.pSetLayouts = &setLayout_;
  layoutInfo.pushConstantRangeCount = 1;
  layoutInfo.pPushConstantRanges = &push;
  checkVk(vkCreatePipelineLayout(device.handle(), &layoutInfo, nullptr, &layout_), "create pipeline layout");

  // The kernel's name in its compiler statistics (Diagnostics::pipelineStatistics): the shader and its
  // specialisation constants in RQV_SC_* order, as one kernel is built for several.
  std::string label;
  if (device.capturesPipelineStatistics())
  {
    label = shaders.main + " [constants";
    for (std::uint32_t v : values)
      label += " " + std::to_string(v);
    label += "]";
  }

  std::array<VkSpecializationMapEntry, RQV_SC_COUNT> entries;
  for (std::uint32_t i = 0; i < RQV_SC_COUNT; ++i)
    entries[i] = { i, i * 4u, 4u };
  VkSpecializationInfo specialisation{ RQV_SC_COUNT, entries.data(), sizeof(values), values.data() };

  if (!shaders.pipeline)
  {
    VkComputePipelineCreateInfo info{ VK_STRUCTURE_TYPE_COMPUTE_PIPELINE_CREATE_INFO };
    info.stage = { VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO };
    info.stage.stage = VK_SHADER_STAGE_COMPUTE_BIT;
    info.stage.module = module(shaders.main);
    info.stage.pName = "main";
    info.stage.pSpecializationInfo = &specialisation;
    info.layout = layout_;
    if (device.capturesPipelineStatistics())
      info.flags |= VK_PIPELINE_CREATE_CAPTURE_STATISTICS_BIT_KHR;
    if (device.capturesPipelineIr())
      info.flags |= VK_PIPELINE_CREATE_CAPTURE_INTERNAL_REPRESENTATIONS_BIT_KHR;
    checkVk(vkCreateComputePipelines(device.handle(), VK_NULL_HANDLE, 1, &info, nullptr, &pipeline_),
      ("create compute pipeline " + shaders.main).c_str());
    device.printStatistics(pipeline_, label);
    return;
  }

  // Ray-tracing pipeline: raygen, miss, then one hit group per entry of hitGroups.
  std::vector<VkPipelineShaderStageCreateInfo> stageInfos;
  auto addStage = [&](VkShaderStageFlagBits stage, const std::string& name) {
    VkPipelineShaderStageCreateInfo s{ VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO };
    s.stage = stage;
    s.module = module(name);
    s.pName = "main";
    s.pSpecializationInfo = &specialisation;
    stageInfos.push_back(s);
    return static_cast<std::uint32_t>(stageInfos.size() - 1);
  };
  auto group = [](VkRayTracingShaderGroupTypeKHR type) {
    VkRayTracingShaderGroupCreateInfoKHR g{ VK_STRUCTURE_TYPE_RAY_TRACING_SHADER_GROUP_CREATE_INFO_KHR };
    g.type = type;
    g.generalShader = g.closestHitShader = g.anyHitShader = g.intersectionShader = VK_SHADER_UNUSED_KHR;
    return g;
  };
  std::vector<VkRayTracingShaderGroupCreateInfoKHR> groups{ group(VK_RAY_TRACING_SHADER_GROUP_TYPE_GENERAL_KHR),
    group(VK_RAY_TRACING_SHADER_GROUP_TYPE_GENERAL_KHR) };
  groups[0].generalShader = addStage(VK_SHADER_STAGE_RAYGEN_BIT_KHR, shaders.main);
  groups[1].generalShader = addStage(VK_SHADER_STAGE_MISS_BIT_KHR, shaders.miss);
  for (const HitGroup& hitGroup : shaders.hitGroups)
  {
    auto g = group(hitGroup.intersection.empty() ? VK_RAY_TRACING_SHADER_GROUP_TYPE_TRIANGLES_HIT_GROUP_KHR
                                                 : VK_RAY_TRACING_SHADER_GROUP_TYPE_PROCEDURAL_HIT_GROUP_KHR);
    g.closestHitShader = addStage(VK_SHADER_STAGE_CLOSEST_HIT_BIT_KHR, hitGroup.closestHit);
    if (!hitGroup.intersection.empty())
      g.intersectionShader = addStage(VK_SHADER_STAGE_INTERSECTION_BIT_KHR, hitGroup.intersection);
    groups.push_back(g);
  }

  VkRayTracingPipelineCreateInfoKHR info{ VK_STRUCTURE_TYPE_RAY_TRACING_PIPELINE_CREATE_INFO_KHR };
  info.stageCount = static_cast<std::uint32_t>(stageInfos.size());
  info.pStages = stageInfos.data();
  info.groupCount = static_cast<std::uint32_t>(groups.size());
  info.pGroups = groups.data();
  info.maxPipelineRayRecursionDepth = 1;
  info.layout = layout_;
  if (device.capturesPipelineStatistics())
    info.flags |= VK_PIPELINE_CREATE_CAPTURE_STATISTICS_BIT_KHR;
  if (device.capturesPipelineIr())
    info.flags |= VK_PIPELINE_CREATE_CAPTURE_INTERNAL_REPRESENTATIONS_BIT_KHR;
  checkVk(device.rt().createRayTracingPipelines(device.handle(), VK_NULL_HANDLE, VK_NULL_HANDLE, 1, &info, nullptr,
            &pipeline_),
    ("create ray-tracing pipeline " + shaders.main).c_str());
  device.printStatistics(pipeline_, label);

  // Shader binding table: raygen, miss, and the hit groups one after another; no per-record data.
  const DeviceInfo& di = device.info();
  const std::uint32_t handleSize = di.shaderGroupHandleSize;
  const std::uint32_t stride = alignUp(handleSize, di.shaderGroupHandleAlignment);
  const std::uint32_t regionSize = alignUp(stride, di.shaderGroupBaseAlignment);
  const auto hitGroups = static_cast<std::uint32_t>(shaders.hitGroups.size());
  const std::uint32_t hitRegionSize = alignUp(stride * hitGroups, di.shaderGroupBaseAlignment);
  std::vector<std::uint8_t> handles(groups.size() * handleSize);
  checkVk(device.rt().getShaderGroupHandles(device.handle(), pipeline_, 0, static_cast<std::uint32_t>(groups.size()),
            handles.size(), handles.data()),
    "get shader group handles");
  std::vector<std::uint8_t> table(2 * regionSize + hitRegionSize, 0);
  std::memcpy(table.data(), handles.data(), handleSize);
  std::memcpy(table.data() + regionSize, handles.data() + handleSize, handleSize);
  for (std::uint32_t g = 0; g < hitGroups; ++g)
    std::memcpy(table.data() + 2 * regionSize + g * stride, handles.data() + (2 + g) * handleSize, handleSize);
  shaderBindingTable_ = Buffer(device, "shader binding table", table.size() + di.shaderGroupBaseAlignment,
    VK_BUFFER_USAGE_SHADER_BINDING_TABLE_BIT_KHR, MemoryUse::Device);
  const VkDeviceAddress base = (shaderBindingTable_.address() + di.shaderGroupBaseAlignment - 1) /
    di.shaderGroupBaseAlignment * di.shaderGroupBaseAlignment;
  shaderBindingTable_.upload(table.data(), table.size(), base - shaderBindingTable_.address());
  raygenRegion_ = { base, regionSize, regionSize };
  missRegion_ = { base + regionSize, stride, stride };
  hitRegion_ = { base + 2 * regionSize, stride, stride * hitGroups };
}

Kernel::~Kernel()
{
  VkDevice d = device_.handle();
  if (pipeline_)
    vkDestroyPipeline(d, pipeline_, nullptr);
  if (layout_)
    vkDestroyPipelineLayout(d, layout_, nullptr);
  if (pool_)
    vkDestroyDescriptorPool(d, pool_, nullptr);
  if (setLayout_)
    vkDestroyDescriptorSetLayout(d, setLayout_, nullptr);
  for (VkShaderModule m : modules_)
    vkDestroyShaderModule(d, m, nullptr);
}

VkShaderModule Kernel::module(const std::string& name)
{
  const std::vector<std::uint32_t>& code = spirv(name);
  VkShaderModuleCreateInfo info{ VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO };
  info.codeSize = code.size() * sizeof(std::uint32_t);
  info.pCode = code.data();
  VkShaderModule m;
  checkVk(vkCreateShaderModule(device_.handle(), &info, nullptr, &m), ("create shader module " + name).c_str());
  modules_.push_back(m);
  return m;
}

void Kernel::bindAccelerationStructure(std::uint32_t binding, VkAccelerationStructureKHR structure)
{
  if (!set_ || binding >= shaders_.accelerationStructures)
    return;
  VkWriteDescriptorSetAccelerationStructureKHR as{ VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET_ACCELERATION_STRUCTURE_KHR };
  as.accelerationStructureCount = 1;
  as.pAccelerationStructures = &structure;
  VkWriteDescriptorSet write{ VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET, &as };
  write.dstSet = set_;
  write.dstBinding = binding;
  write.descriptorCount = 1;
  write.descriptorType = VK_DESCRIPTOR_TYPE_ACCELERATION_STRUCTURE_KHR;
  vkUpdateDescriptorSets(device_.handle(), 1, &write, 0, nullptr);
}

std::uint32_t Kernel::maxLaunch() const
{
  if (shaders_.pipeline)
    return std::min<std::uint32_t>(device_.info().maxRayDispatchInvocations, 1u << 24);
  return 1u << 24; // the compute index spans a 2D grid of workgroups
}

void Kernel::record(VkCommandBuffer cmd, const gpu::QueryParams& params, std::uint32_t count) const
{
  if (!shaders_.pipeline)
  {
    dispatch(cmd, &params, count);
    return;
  }
  const VkShaderStageFlags stages = kAllStages & ~VK_SHADER_STAGE_COMPUTE_BIT;
  vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_RAY_TRACING_KHR, pipeline_);
  if (set_)
    vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_RAY_TRACING_KHR, layout_, 0, 1, &set_, 0, nullptr);
  vkCmdPushConstants(cmd, layout_, stages, 0, sizeof(params), &params);
  // Two-dimensional launch: the kernel reads its index as y * width + x.
  const std::uint32_t width = std::min<std::uint32_t>(count, 1u << 16);
  const std::uint32_t height = (count + width - 1) / width;
  device_.rt().cmdTraceRays(cmd, &raygenRegion_, &missRegion_, &hitRegion_, &callableRegion_, width, height, 1);
}

void Kernel::dispatch(VkCommandBuffer cmd, const void* pushConstants, std::uint32_t count) const
{
  vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, pipeline_);
  if (set_)
    vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, layout_, 0, 1, &set_, 0, nullptr);
  vkCmdPushConstants(cmd, layout_, VK_SHADER_STAGE_COMPUTE_BIT, 0, pushBytes_, pushConstants);
  // Workgroups on a 2D grid: the kernels read their index as (y * groupsX + x) * localSize + local.
  const std::uint32_t groups = (count + localSize_ - 1) / localSize_;
  const std::uint32_t x = std::min<std::uint32_t>(groups, 65535u);
  const std::uint32_t y = (groups + x - 1) / x;
  vkCmdDispatch(cmd, x, y, 1);
}

} // namespace rqv
