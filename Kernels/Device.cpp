#include "Kernels/Device.h"

#include "Kernels/SceneTuning.h"

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <sstream>

namespace rqv
{

void checkVk(VkResult result, const char* what)
{
  if (result != VK_SUCCESS)
  {
    std::ostringstream s;
    s << "Vulkan: " << what << " failed (VkResult " << result << ")";
    if (result == VK_ERROR_OUT_OF_DEVICE_MEMORY || result == VK_ERROR_OUT_OF_HOST_MEMORY)
      s << ": out of memory";
    throw VulkanError(s.str());
  }
}

const char* rayPathName(RayPath path)
{
  switch (path)
  {
    case RayPath::RayQuery: return "ray-query";
    case RayPath::Pipeline: return "ray-tracing-pipeline";
    default: return "none";
  }
}

std::string DeviceInfo::describe() const
{
  std::ostringstream s;
  s << name << " (" << driver << "; Vulkan " << VK_API_VERSION_MAJOR(apiVersion) << "."
    << VK_API_VERSION_MINOR(apiVersion) << "." << VK_API_VERSION_PATCH(apiVersion) << ")";
  return s.str();
}

DeviceOptions DeviceOptions::fromEnvironment()
{
  DeviceOptions options;
  if (const char* kind = std::getenv("RQV_DEVICE"))
  {
    const std::string k = kind;
    if (k == "gpu")
      options.kind = Kind::Gpu;
    else if (k == "auto")
      options.kind = Kind::Auto;
    else if (k == "cpu" || k.empty())
      options.kind = Kind::Cpu;
    else
      throw NoDevice("RQV_DEVICE=" + k + ": expected cpu, gpu or auto");
  }
  if (const char* path = std::getenv("RQV_DISPATCH"))
  {
    const std::string p = path;
    if (p == "query")
      options.forcePath = RayPath::RayQuery;
    else if (p == "pipeline")
      options.forcePath = RayPath::Pipeline;
    else if (!p.empty() && p != "auto")
      throw NoDevice("RQV_DISPATCH=" + p + ": expected query, pipeline or auto");
  }
  return options;
}

// ---- MemoryTracker ----

void MemoryTracker::add(const std::string& name, std::uint64_t bytes)
{
  std::lock_guard<std::mutex> lock(mutex_);
  live_[name] += bytes;
  current_ += bytes;
  peak_ = std::max(peak_, current_);
}

void MemoryTracker::remove(const std::string& name, std::uint64_t bytes)
{
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = live_.find(name);
  if (it != live_.end())
  {
    it->second -= std::min(it->second, bytes);
    if (it->second == 0)
      live_.erase(it);
  }
  current_ -= std::min(current_, bytes);
}

std::uint64_t MemoryTracker::current() const
{
  std::lock_guard<std::mutex> lock(mutex_);
  return current_;
}

std::uint64_t MemoryTracker::peak() const
{
  std::lock_guard<std::mutex> lock(mutex_);
  return peak_;
}

void MemoryTracker::resetPeak()
{
  std::lock_guard<std::mutex> lock(mutex_);
  peak_ = current_;
}

std::map<std::string, std::uint64_t> MemoryTracker::live() const
{
  std::lock_guard<std::mutex> lock(mutex_);
  return live_;
}

// ---- Buffer ----

Buffer::Buffer(Device& device, std::string name, std::uint64_t size, VkBufferUsageFlags usage, MemoryUse use,
  MemoryTracker* owner)
  : device_(&device)
  , owner_(owner)
  , name_(std::move(name))
  , size_(std::max<std::uint64_t>(size, 4))
{
  VkBufferCreateInfo info{ VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO };
  info.size = size_;
  info.usage = usage | VK_BUFFER_USAGE_SHADER_DEVICE_ADDRESS_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT |
    VK_BUFFER_USAGE_TRANSFER_SRC_BIT;
  info.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
  checkVk(vkCreateBuffer(device.handle(), &info, nullptr, &buffer_), ("create buffer " + name_).c_str());

  VkMemoryRequirements req;
  vkGetBufferMemoryRequirements(device.handle(), buffer_, &req);
  bool hostVisible = false;
  VkMemoryAllocateFlagsInfo flags{ VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_FLAGS_INFO };
  flags.flags = VK_MEMORY_ALLOCATE_DEVICE_ADDRESS_BIT;
  VkMemoryAllocateInfo alloc{ VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO, &flags };
  alloc.allocationSize = req.size;
  alloc.memoryTypeIndex = device.memoryType(req.memoryTypeBits, use, &hostVisible);
  VkResult result = vkAllocateMemory(device.handle(), &alloc, nullptr, &memory_);
  if (result != VK_SUCCESS)
  {
    vkDestroyBuffer(device.handle(), buffer_, nullptr);
    buffer_ = VK_NULL_HANDLE;
    std::ostringstream s;
    s << "allocate " << req.size << " bytes for " << name_;
    checkVk(result, s.str().c_str());
  }
  checkVk(vkBindBufferMemory(device.handle(), buffer_, memory_, 0), "bind buffer memory");
  if (hostVisible)
    checkVk(vkMapMemory(device.handle(), memory_, 0, VK_WHOLE_SIZE, 0, &mapped_), "map memory");
  VkBufferDeviceAddressInfo addressInfo{ VK_STRUCTURE_TYPE_BUFFER_DEVICE_ADDRESS_INFO };
  addressInfo.buffer = buffer_;
  address_ = vkGetBufferDeviceAddress(device.handle(), &addressInfo);
  allocated_ = req.size;
  device.memory().add(name_, allocated_);
  if (owner_)
    owner_->add(name_, allocated_);
}

Buffer::~Buffer()
{
  reset();
}

void Buffer::reset()
{
  if (!device_ || buffer_ == VK_NULL_HANDLE)
    return;
  if (mapped_)
    vkUnmapMemory(device_->handle(), memory_);
  vkDestroyBuffer(device_->handle(), buffer_, nullptr);
  vkFreeMemory(device_->handle(), memory_, nullptr);
  device_->memory().remove(name_, allocated_);
  if (owner_)
    owner_->remove(name_, allocated_);
  buffer_ = VK_NULL_HANDLE;
  memory_ = VK_NULL_HANDLE;
  mapped_ = nullptr;
  address_ = 0;
  size_ = allocated_ = 0;
}

Buffer::Buffer(Buffer&& other) noexcept
{
  *this = std::move(other);
}

Buffer& Buffer::operator=(Buffer&& other) noexcept
{
  if (this != &other)
  {
    reset();
    device_ = other.device_;
    owner_ = other.owner_;
    name_ = std::move(other.name_);
    buffer_ = other.buffer_;
    memory_ = other.memory_;
    size_ = other.size_;
    allocated_ = other.allocated_;
    address_ = other.address_;
    mapped_ = other.mapped_;
    other.buffer_ = VK_NULL_HANDLE;
    other.memory_ = VK_NULL_HANDLE;
    other.mapped_ = nullptr;
    other.size_ = other.allocated_ = 0;
  }
  return *this;
}

// Large transfers go through a bounded staging buffer so that a 10 M-cell upload never doubles memory.
static constexpr std::uint64_t kStagingChunk = 64ull << 20;

void Buffer::upload(const void* data, std::uint64_t bytes, std::uint64_t offset)
{
  if (bytes == 0)
    return;
  if (offset + bytes > size_)
    throw VulkanError("upload past the end of " + name_);
  if (mapped_)
  {
    std::memcpy(static_cast<char*>(mapped_) + offset, data, bytes);
    return;
  }
  const std::uint64_t chunk = std::min(bytes, kStagingChunk);
  Buffer staging(*device_, "staging", chunk, VK_BUFFER_USAGE_TRANSFER_SRC_BIT, MemoryUse::Upload);
  for (std::uint64_t done = 0; done < bytes; done += chunk)
  {
    const std::uint64_t n = std::min(chunk, bytes - done);
    std::memcpy(staging.mapped(), static_cast<const char*>(data) + done, n);
    device_->submit([&](VkCommandBuffer cmd) {
      VkBufferCopy copy{ 0, offset + done, n };
      vkCmdCopyBuffer(cmd, staging.handle(), buffer_, 1, &copy);
    });
  }
}

void Buffer::download(void* data, std::uint64_t bytes, std::uint64_t offset) const
{
  if (bytes == 0)
    return;
  if (offset + bytes > size_)
    throw VulkanError("download past the end of " + name_);
  if (mapped_)
  {
    std::memcpy(data, static_cast<const char*>(mapped_) + offset, bytes);
    return;
  }
  const std::uint64_t chunk = std::min(bytes, kStagingChunk);
  Buffer staging(*device_, "staging", chunk, VK_BUFFER_USAGE_TRANSFER_DST_BIT, MemoryUse::Readback);
  for (std::uint64_t done = 0; done < bytes; done += chunk)
  {
    const std::uint64_t n = std::min(chunk, bytes - done);
    device_->submit([&](VkCommandBuffer cmd) {
      VkBufferCopy copy{ offset + done, 0, n };
      vkCmdCopyBuffer(cmd, buffer_, staging.handle(), 1, &copy);
    });
    std::memcpy(static_cast<char*>(data) + done, staging.mapped(), n);
  }
}

// ---- Device ----

static bool hasExtension(const std::vector<VkExtensionProperties>& list, const char* name)
{
  return std::any_of(list.begin(), list.end(),
    [&](const VkExtensionProperties& e) { return std::strcmp(e.extensionName, name) == 0; });
}

Device::Device(const DeviceOptions& options)
{
  VkApplicationInfo app{ VK_STRUCTURE_TYPE_APPLICATION_INFO };
  app.pApplicationName = "RayQueryVolume";
  app.apiVersion = VK_API_VERSION_1_2;
  VkInstanceCreateInfo info{ VK_STRUCTURE_TYPE_INSTANCE_CREATE_INFO };
  info.pApplicationInfo = &app;
  VkResult result = vkCreateInstance(&info, nullptr, &instance_);
  if (result != VK_SUCCESS)
    throw NoDevice("Vulkan: no instance could be created (VkResult " + std::to_string(result) +
      "): is a Vulkan loader and driver installed? On Debian 12: mesa-vulkan-drivers from bookworm-backports");
  try
  {
    pickPhysicalDevice(options);
    createLogicalDevice();
  }
  catch (...)
  {
    if (device_)
      vkDestroyDevice(device_, nullptr);
    vkDestroyInstance(instance_, nullptr);
    throw;
  }
}

Device::~Device()
{
  if (device_)
  {
    vkDeviceWaitIdle(device_);
    vkDestroyFence(device_, fence_, nullptr);
    if (timestamps_)
      vkDestroyQueryPool(device_, timestamps_, nullptr);
    vkDestroyCommandPool(device_, commandPool_, nullptr);
    vkDestroyDevice(device_, nullptr);
  }
  if (instance_)
    vkDestroyInstance(instance_, nullptr);
}

std::shared_ptr<Device> Device::shared()
{
  static std::mutex mutex;
  static std::weak_ptr<Device> instance;
  std::lock_guard<std::mutex> lock(mutex);
  auto device = instance.lock();
  if (!device)
  {
    device = std::make_shared<Device>(DeviceOptions::fromEnvironment());
    instance = device;
  }
  return device;
}

struct FeatureChain
{
  VkPhysicalDeviceFeatures2 base{ VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_FEATURES_2 };
  VkPhysicalDeviceVulkan12Features v12{ VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_2_FEATURES };
  VkPhysicalDeviceAccelerationStructureFeaturesKHR as{
    VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_ACCELERATION_STRUCTURE_FEATURES_KHR
  };
  VkPhysicalDeviceRayQueryFeaturesKHR rq{ VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_RAY_QUERY_FEATURES_KHR };
  VkPhysicalDeviceRayTracingPipelineFeaturesKHR rt{
    VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_RAY_TRACING_PIPELINE_FEATURES_KHR
  };
  // Links only the structs whose extensions exist, so drivers never see unknown structures.
  void link(bool withAs, bool withRq, bool withRt)
  {
    void** next = &base.pNext;
    *next = &v12;
    next = &v12.pNext;
    if (withAs)
    {
      *next = &as;
      next = &as.pNext;
    }
    if (withRq)
    {
      *next = &rq;
      next = &rq.pNext;
    }
    if (withRt)
    {
      *next = &rt;
      next = &rt.pNext;
    }
    *next = nullptr;
  }
};

void Device::pickPhysicalDevice(const DeviceOptions& options)
{
  std::uint32_t count = 0;
  vkEnumeratePhysicalDevices(instance_, &count, nullptr);
  std::vector<VkPhysicalDevice> devices(count);
  if (count)
    vkEnumeratePhysicalDevices(instance_, &count, devices.data());
  if (devices.empty())
    throw NoDevice("Vulkan: no physical device found (install mesa-vulkan-drivers for lavapipe)");

  struct Candidate
  {
    VkPhysicalDevice device;
    DeviceInfo info;
    int score;
  };
  std::vector<Candidate> candidates;
  std::ostringstream seen;
  for (VkPhysicalDevice pd : devices)
  {
    VkPhysicalDeviceDriverProperties driver{ VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_DRIVER_PROPERTIES };
    VkPhysicalDeviceProperties2 props{ VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_PROPERTIES_2, &driver };
    vkGetPhysicalDeviceProperties2(pd, &props);
    if (props.properties.apiVersion < VK_API_VERSION_1_2)
      continue;
    std::uint32_t n = 0;
    vkEnumerateDeviceExtensionProperties(pd, nullptr, &n, nullptr);
    std::vector<VkExtensionProperties> exts(n);
    vkEnumerateDeviceExtensionProperties(pd, nullptr, &n, exts.data());
    const bool hasAs = hasExtension(exts, VK_KHR_ACCELERATION_STRUCTURE_EXTENSION_NAME) &&
      hasExtension(exts, VK_KHR_DEFERRED_HOST_OPERATIONS_EXTENSION_NAME);
    const bool hasRq = hasAs && hasExtension(exts, VK_KHR_RAY_QUERY_EXTENSION_NAME);
    const bool hasRt = hasAs && hasExtension(exts, VK_KHR_RAY_TRACING_PIPELINE_EXTENSION_NAME);
    FeatureChain chain;
    chain.link(hasAs, hasRq, hasRt);
    vkGetPhysicalDeviceFeatures2(pd, &chain.base);

    DeviceInfo info;
    info.name = props.properties.deviceName;
    info.driver = std::string(driver.driverName) + " " + driver.driverInfo;
    info.apiVersion = props.properties.apiVersion;
    info.isCpu = props.properties.deviceType == VK_PHYSICAL_DEVICE_TYPE_CPU;
    info.bufferDeviceAddress = chain.v12.bufferDeviceAddress;
    info.scalarBlockLayout = chain.v12.scalarBlockLayout;
    info.accelerationStructure = hasAs && chain.as.accelerationStructure;
    info.rayQuery = hasRq && chain.rq.rayQuery;
    info.rayTracingPipeline = hasRt && chain.rt.rayTracingPipeline;
    info.maxComputeWorkGroupCount = props.properties.limits.maxComputeWorkGroupCount[0];
    info.maxComputeSharedMemorySize = props.properties.limits.maxComputeSharedMemorySize;
    std::ostringstream missing;
    if (!info.bufferDeviceAddress)
      missing << " bufferDeviceAddress";
    if (!info.scalarBlockLayout)
      missing << " scalarBlockLayout";
    if (!info.accelerationStructure)
      missing << " accelerationStructure";
    if (!info.rayQuery)
      missing << " rayQuery";
    if (!info.rayTracingPipeline)
      missing << " rayTracingPipeline";
    info.missing = missing.str();
    seen << "\n  " << info.name << (info.isCpu ? " [cpu]" : " [gpu]")
         << (info.missing.empty() ? "" : ", missing:" + info.missing);
    if (!info.bufferDeviceAddress || !info.scalarBlockLayout)
      continue; // every kernel, the software BVH too, reads buffers by address
    const bool wantCpu = options.kind == DeviceOptions::Kind::Cpu;
    const bool wantGpu = options.kind == DeviceOptions::Kind::Gpu;
    if ((wantCpu && !info.isCpu) || (wantGpu && info.isCpu))
      continue;
    int score = 0;
    if (!info.isCpu)
      score += 100;
    if (props.properties.deviceType == VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU)
      score += 50;
    if (info.accelerationStructure && (info.rayQuery || info.rayTracingPipeline))
      score += 200;
    candidates.push_back({ pd, info, score });
  }
  if (candidates.empty())
  {
    const char* kind = options.kind == DeviceOptions::Kind::Cpu ? "CPU (lavapipe)"
      : options.kind == DeviceOptions::Kind::Gpu               ? "GPU"
                                                               : "";
    throw NoDevice(std::string("Vulkan: no ") + kind +
      " device with bufferDeviceAddress and scalarBlockLayout; devices seen:" + seen.str());
  }
  const auto best = std::max_element(candidates.begin(), candidates.end(),
    [](const Candidate& a, const Candidate& b) { return a.score < b.score; });
  physical_ = best->device;
  info_ = best->info;

  const bool canQuery = info_.accelerationStructure && info_.rayQuery;
  const bool canPipeline = info_.accelerationStructure && info_.rayTracingPipeline;
  if (options.forcePath == RayPath::RayQuery)
  {
    if (!canQuery)
      throw Unsupported("RQV_DISPATCH=query, but " + info_.name + " lacks:" + info_.missing);
    rayPath_ = RayPath::RayQuery;
  }
  else if (options.forcePath == RayPath::Pipeline)
  {
    if (!canPipeline)
      throw Unsupported("RQV_DISPATCH=pipeline, but " + info_.name + " lacks:" + info_.missing);
    rayPath_ = RayPath::Pipeline;
  }
  else
    rayPath_ = canQuery ? RayPath::RayQuery : canPipeline ? RayPath::Pipeline : RayPath::None;

  VkPhysicalDeviceSubgroupProperties subgroup{ VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_SUBGROUP_PROPERTIES };
  VkPhysicalDeviceRayTracingPipelinePropertiesKHR rtProps{
    VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_RAY_TRACING_PIPELINE_PROPERTIES_KHR
  };
  VkPhysicalDeviceAccelerationStructurePropertiesKHR asProps{
    VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_ACCELERATION_STRUCTURE_PROPERTIES_KHR
  };
  subgroup.pNext = info_.rayTracingPipeline ? &rtProps : nullptr;
  if (info_.accelerationStructure)
  {
    asProps.pNext = subgroup.pNext;
    subgroup.pNext = &asProps;
  }
  VkPhysicalDeviceProperties2 props{ VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_PROPERTIES_2, &subgroup };
  vkGetPhysicalDeviceProperties2(physical_, &props);
  info_.subgroupSize = subgroup.subgroupSize;
  info_.maxRayDispatchInvocations = rtProps.maxRayDispatchInvocationCount;
  info_.shaderGroupHandleSize = rtProps.shaderGroupHandleSize;
  info_.shaderGroupHandleAlignment = rtProps.shaderGroupHandleAlignment;
  info_.shaderGroupBaseAlignment = rtProps.shaderGroupBaseAlignment;
  info_.minAccelerationStructureScratchOffsetAlignment = asProps.minAccelerationStructureScratchOffsetAlignment;

  vkGetPhysicalDeviceMemoryProperties(physical_, &memoryProperties_);
  for (std::uint32_t h = 0; h < memoryProperties_.memoryHeapCount; ++h)
    if (memoryProperties_.memoryHeaps[h].flags & VK_MEMORY_HEAP_DEVICE_LOCAL_BIT)
      info_.deviceLocalBytes = std::max<std::uint64_t>(info_.deviceLocalBytes, memoryProperties_.memoryHeaps[h].size);
}

void Device::createLogicalDevice()
{
  std::uint32_t n = 0;
  vkGetPhysicalDeviceQueueFamilyProperties(physical_, &n, nullptr);
  std::vector<VkQueueFamilyProperties> families(n);
  vkGetPhysicalDeviceQueueFamilyProperties(physical_, &n, families.data());
  bool found = false;
  for (std::uint32_t i = 0; i < n && !found; ++i)
    if (families[i].queueFlags & VK_QUEUE_COMPUTE_BIT)
    {
      queueFamily_ = i;
      found = true;
    }
  if (!found)
    throw NoDevice("Vulkan: " + info_.name + " has no compute queue");

  const float priority = 1.0f;
  VkDeviceQueueCreateInfo queueInfo{ VK_STRUCTURE_TYPE_DEVICE_QUEUE_CREATE_INFO };
  queueInfo.queueFamilyIndex = queueFamily_;
  queueInfo.queueCount = 1;
  queueInfo.pQueuePriorities = &priority;

  std::vector<const char*> extensions;
  if (info_.accelerationStructure)
  {
    extensions.push_back(VK_KHR_ACCELERATION_STRUCTURE_EXTENSION_NAME);
    extensions.push_back(VK_KHR_DEFERRED_HOST_OPERATIONS_EXTENSION_NAME);
  }
  if (info_.rayQuery)
    extensions.push_back(VK_KHR_RAY_QUERY_EXTENSION_NAME);
  if (info_.rayTracingPipeline)
    extensions.push_back(VK_KHR_RAY_TRACING_PIPELINE_EXTENSION_NAME);
  {
    std::uint32_t count = 0;
    vkEnumerateDeviceExtensionProperties(physical_, nullptr, &count, nullptr);
    std::vector<VkExtensionProperties> available(count);
    vkEnumerateDeviceExtensionProperties(physical_, nullptr, &count, available.data());
    const bool wanted = Diagnostics::current().pipelineStatistics;
    pipelineStatistics_ = wanted && hasExtension(available, VK_KHR_PIPELINE_EXECUTABLE_PROPERTIES_EXTENSION_NAME);
    if (wanted && !pipelineStatistics_)
      std::fprintf(stderr, "rqv: pipeline statistics: %s has no %s\n", info_.name.c_str(),
        VK_KHR_PIPELINE_EXECUTABLE_PROPERTIES_EXTENSION_NAME);
    if (pipelineStatistics_)
      extensions.push_back(VK_KHR_PIPELINE_EXECUTABLE_PROPERTIES_EXTENSION_NAME);
  }

  FeatureChain chain;
  chain.link(info_.accelerationStructure, info_.rayQuery, info_.rayTracingPipeline);
  chain.v12.bufferDeviceAddress = VK_TRUE;
  chain.v12.scalarBlockLayout = VK_TRUE;
  chain.as.accelerationStructure = info_.accelerationStructure;
  chain.rq.rayQuery = info_.rayQuery;
  chain.rt.rayTracingPipeline = info_.rayTracingPipeline;
  VkPhysicalDeviceFeatures supported;
  vkGetPhysicalDeviceFeatures(physical_, &supported);
  chain.base.features.shaderInt64 = supported.shaderInt64;
  VkPhysicalDevicePipelineExecutablePropertiesFeaturesKHR executables{
    VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_PIPELINE_EXECUTABLE_PROPERTIES_FEATURES_KHR
  };
  if (pipelineStatistics_)
  {
    const std::string& irFolder = Diagnostics::current().pipelineIrFolder;
    if (!irFolder.empty())
    {
      VkPhysicalDevicePipelineExecutablePropertiesFeaturesKHR offered{
        VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_PIPELINE_EXECUTABLE_PROPERTIES_FEATURES_KHR
      };
      VkPhysicalDeviceFeatures2 query{ VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_FEATURES_2, &offered };
      vkGetPhysicalDeviceFeatures2(physical_, &query);
      if (offered.pipelineExecutableInfo)
        pipelineIrFolder_ = irFolder;
      else
        std::fprintf(stderr, "rqv: pipeline IR: %s offers no pipeline executable info\n", info_.name.c_str());
    }
    executables.pipelineExecutableInfo = VK_TRUE;
    executables.pNext = chain.base.pNext;
    chain.base.pNext = &executables;
  }

  VkDeviceCreateInfo info{ VK_STRUCTURE_TYPE_DEVICE_CREATE_INFO, &chain.base };
  info.queueCreateInfoCount = 1;
  info.pQueueCreateInfos = &queueInfo;
  info.enabledExtensionCount = static_cast<std::uint32_t>(extensions.size());
  info.ppEnabledExtensionNames = extensions.data();
  checkVk(vkCreateDevice(physical_, &info, nullptr, &device_), "create device");
  vkGetDeviceQueue(device_, queueFamily_, 0, &queue_);

  VkCommandPoolCreateInfo poolInfo{ VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO };
  poolInfo.flags = VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT;
  poolInfo.queueFamilyIndex = queueFamily_;
  checkVk(vkCreateCommandPool(device_, &poolInfo, nullptr, &commandPool_), "create command pool");
  VkFenceCreateInfo fenceInfo{ VK_STRUCTURE_TYPE_FENCE_CREATE_INFO };
  checkVk(vkCreateFence(device_, &fenceInfo, nullptr, &fence_), "create fence");
  {
    VkPhysicalDeviceProperties properties;
    vkGetPhysicalDeviceProperties(physical_, &properties);
    const std::uint32_t bits = families[queueFamily_].timestampValidBits;
    if (bits > 0 && properties.limits.timestampPeriod > 0)
    {
      VkQueryPoolCreateInfo queryInfo{ VK_STRUCTURE_TYPE_QUERY_POOL_CREATE_INFO };
      queryInfo.queryType = VK_QUERY_TYPE_TIMESTAMP;
      marksWanted_ = Diagnostics::current().gpuMarks;
      queryInfo.queryCount = timestampSlots();
      if (vkCreateQueryPool(device_, &queryInfo, nullptr, &timestamps_) == VK_SUCCESS)
      {
        timestampPeriod_ = properties.limits.timestampPeriod;
        timestampMask_ = bits >= 64 ? ~std::uint64_t(0) : (std::uint64_t(1) << bits) - 1;
      }
      else
        timestamps_ = VK_NULL_HANDLE;
    }
  }

  auto load = [&](const char* name) {
    auto f = vkGetDeviceProcAddr(device_, name);
    if (!f)
      throw Unsupported(std::string("Vulkan: ") + info_.name + " reports no entry point " + name);
    return f;
  };
  if (info_.accelerationStructure)
  {
    rt_.createAccelerationStructure =
      reinterpret_cast<PFN_vkCreateAccelerationStructureKHR>(load("vkCreateAccelerationStructureKHR"));
    rt_.destroyAccelerationStructure =
      reinterpret_cast<PFN_vkDestroyAccelerationStructureKHR>(load("vkDestroyAccelerationStructureKHR"));
    rt_.getBuildSizes =
      reinterpret_cast<PFN_vkGetAccelerationStructureBuildSizesKHR>(load("vkGetAccelerationStructureBuildSizesKHR"));
    rt_.cmdBuild =
      reinterpret_cast<PFN_vkCmdBuildAccelerationStructuresKHR>(load("vkCmdBuildAccelerationStructuresKHR"));
    rt_.cmdCopy = reinterpret_cast<PFN_vkCmdCopyAccelerationStructureKHR>(load("vkCmdCopyAccelerationStructureKHR"));
    rt_.cmdWriteProperties = reinterpret_cast<PFN_vkCmdWriteAccelerationStructuresPropertiesKHR>(
      load("vkCmdWriteAccelerationStructuresPropertiesKHR"));
    rt_.getAddress = reinterpret_cast<PFN_vkGetAccelerationStructureDeviceAddressKHR>(
      load("vkGetAccelerationStructureDeviceAddressKHR"));
  }
  if (pipelineStatistics_)
  {
    getExecutableProperties_ =
      reinterpret_cast<PFN_vkGetPipelineExecutablePropertiesKHR>(load("vkGetPipelineExecutablePropertiesKHR"));
    getExecutableStatistics_ =
      reinterpret_cast<PFN_vkGetPipelineExecutableStatisticsKHR>(load("vkGetPipelineExecutableStatisticsKHR"));
    if (!pipelineIrFolder_.empty())
      getExecutableIr_ = reinterpret_cast<PFN_vkGetPipelineExecutableInternalRepresentationsKHR>(
        load("vkGetPipelineExecutableInternalRepresentationsKHR"));
  }
  if (info_.rayTracingPipeline)
  {
    rt_.createRayTracingPipelines =
      reinterpret_cast<PFN_vkCreateRayTracingPipelinesKHR>(load("vkCreateRayTracingPipelinesKHR"));
    rt_.getShaderGroupHandles =
      reinterpret_cast<PFN_vkGetRayTracingShaderGroupHandlesKHR>(load("vkGetRayTracingShaderGroupHandlesKHR"));
    rt_.cmdTraceRays = reinterpret_cast<PFN_vkCmdTraceRaysKHR>(load("vkCmdTraceRaysKHR"));
  }
}

void Device::requireRayPath(const char* method) const
{
  if (rayPath_ == RayPath::None)
    throw Unsupported(std::string("method ") + method + " needs acceleration structures with ray queries or " +
      "ray-tracing pipelines; " + info_.name + " lacks:" + info_.missing + " (the software 'bvh' method runs here)");
}

std::uint32_t Device::memoryType(std::uint32_t typeBits, MemoryUse use, bool* hostVisible) const
{
  auto find = [&](VkMemoryPropertyFlags want) -> int {
    for (std::uint32_t i = 0; i < memoryProperties_.memoryTypeCount; ++i)
      if ((typeBits & (1u << i)) && (memoryProperties_.memoryTypes[i].propertyFlags & want) == want)
        return static_cast<int>(i);
    return -1;
  };
  const VkMemoryPropertyFlags hostCoherent = VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT;
  int type = -1;
  if (use == MemoryUse::Device)
  {
    // On a CPU device all memory is the host's: map it and skip staging copies. On a GPU, device-local
    // memory the host can also see is a small BAR window: leave it, use plain device-local memory.
    if (info_.isCpu)
      type = find(VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT | hostCoherent);
    if (type < 0)
      type = find(VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT);
  }
  else if (use == MemoryUse::Readback)
    type = find(hostCoherent | VK_MEMORY_PROPERTY_HOST_CACHED_BIT);
  if (type < 0 && use != MemoryUse::Device)
    type = find(hostCoherent);
  if (type < 0)
    type = find(0);
  if (type < 0)
    throw VulkanError("Vulkan: no memory type fits");
  *hostVisible = (memoryProperties_.memoryTypes[type].propertyFlags & VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT) != 0;
  return static_cast<std::uint32_t>(type);
}

void Device::submit(const std::function<void(VkCommandBuffer)>& record, double* gpuSeconds)
{
  const bool timed = gpuSeconds && timestamps_;
  if (gpuSeconds)
    *gpuSeconds = -1;
  std::lock_guard<std::mutex> lock(submitMutex_);
  VkCommandBufferAllocateInfo alloc{ VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO };
  alloc.commandPool = commandPool_;
  alloc.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
  alloc.commandBufferCount = 1;
  VkCommandBuffer cmd;
  checkVk(vkAllocateCommandBuffers(device_, &alloc, &cmd), "allocate command buffer");
  VkCommandBufferBeginInfo begin{ VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO };
  begin.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
  vkBeginCommandBuffer(cmd, &begin);
  if (timed)
  {
    vkCmdResetQueryPool(cmd, timestamps_, 0, timestampSlots());
    vkCmdWriteTimestamp(cmd, VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, timestamps_, 0);
  }
  markLabels_.clear();
  marking_ = timed && marksWanted_;
  try
  {
    record(cmd);
    marking_ = false;
  }
  catch (...)
  {
    marking_ = false;
    vkEndCommandBuffer(cmd);
    vkFreeCommandBuffers(device_, commandPool_, 1, &cmd);
    throw;
  }
  if (timed)
    vkCmdWriteTimestamp(cmd, VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT, timestamps_, 1);
  checkVk(vkEndCommandBuffer(cmd), "end command buffer");
  VkSubmitInfo submit{ VK_STRUCTURE_TYPE_SUBMIT_INFO };
  submit.commandBufferCount = 1;
  submit.pCommandBuffers = &cmd;
  VkResult result = vkQueueSubmit(queue_, 1, &submit, fence_);
  if (result == VK_SUCCESS)
    result = vkWaitForFences(device_, 1, &fence_, VK_TRUE, UINT64_MAX);
  vkResetFences(device_, 1, &fence_);
  vkFreeCommandBuffers(device_, commandPool_, 1, &cmd);
  checkVk(result, "queue submit");
  std::uint64_t ticks[2];
  if (timed && vkGetQueryPoolResults(device_, timestamps_, 0, 2, sizeof(ticks), ticks, sizeof(ticks[0]),
                 VK_QUERY_RESULT_64_BIT | VK_QUERY_RESULT_WAIT_BIT) == VK_SUCCESS)
    *gpuSeconds = double((ticks[1] - ticks[0]) & timestampMask_) * timestampPeriod_ * 1e-9;
  if (timed && !markLabels_.empty())
    printMarks(ticks[0], ticks[1]);
}

} // namespace rqv
