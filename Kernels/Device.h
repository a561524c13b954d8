// One Vulkan instance and device, chosen at run time from what the hardware reports, and the device
// memory it hands out (every allocation named and counted, so each method's memory can be reported).
#pragma once

#include <vulkan/vulkan.h>

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <vector>

namespace rqv
{

class VulkanError : public std::runtime_error
{
public:
  using std::runtime_error::runtime_error;
};

// No usable Vulkan device (no loader, no driver, or none of the kind asked for).
class NoDevice : public VulkanError
{
public:
  using VulkanError::VulkanError;
};

// The device lacks what a method needs; the message says what is missing.
class Unsupported : public VulkanError
{
public:
  using VulkanError::VulkanError;
};

void checkVk(VkResult result, const char* what);

// How ray-traced methods reach the acceleration structures: compute shaders with ray queries where the
// device has them (lavapipe does), ray-generation shaders of a ray-tracing pipeline where it has only
// those (as NVIDIA's driver on an H100 may), or neither (then only the software `bvh` method runs).
enum class RayPath
{
  None,
  RayQuery,
  Pipeline
};
const char* rayPathName(RayPath path);

struct DeviceInfo
{
  std::string name;
  std::string driver;
  std::uint32_t apiVersion = 0;
  bool isCpu = false;
  // Features as the driver reports them (not just extension names).
  bool bufferDeviceAddress = false;
  bool scalarBlockLayout = false;
  bool accelerationStructure = false;
  bool rayQuery = false;
  bool rayTracingPipeline = false;
  std::uint32_t subgroupSize = 0;
  std::uint32_t maxComputeWorkGroupCount = 0;
  std::uint32_t maxComputeSharedMemorySize = 0; // bytes a workgroup
  std::uint32_t maxRayDispatchInvocations = 0;
  std::uint32_t shaderGroupHandleSize = 0;
  std::uint32_t shaderGroupHandleAlignment = 0;
  std::uint32_t shaderGroupBaseAlignment = 0;
  std::uint32_t minAccelerationStructureScratchOffsetAlignment = 0;
  std::uint64_t deviceLocalBytes = 0;
  std::string missing; // human-readable list of missing features, empty if all present
  std::string describe() const;
};

struct DeviceOptions
{
  enum class Kind
  {
    Cpu, // lavapipe (the default: runs everywhere)
    Gpu,
    Auto // a GPU if one has ray tracing, else the CPU
  };
  Kind kind = Kind::Cpu;
  RayPath forcePath = RayPath::None; // None: choose from the features
  // Reads RQV_DEVICE=cpu|gpu|auto and RQV_DISPATCH=query|pipeline.
  static DeviceOptions fromEnvironment();
};

// Tracks live device allocations by name; peak is the high-water mark since the last resetPeak().
class MemoryTracker
{
public:
  void add(const std::string& name, std::uint64_t bytes);
  void remove(const std::string& name, std::uint64_t bytes);
  std::uint64_t current() const;
  std::uint64_t peak() const;
  void resetPeak();
  std::map<std::string, std::uint64_t> live() const;

private:
  mutable std::mutex mutex_;
  std::map<std::string, std::uint64_t> live_;
  std::uint64_t current_ = 0;
  std::uint64_t peak_ = 0;
};

class Device;

enum class MemoryUse
{
  Device,   // the kernels read it; host-visible too where the device offers that (lavapipe, ReBAR)
  Upload,   // staging, host writes
  Readback  // staging, host reads
};

// A buffer with its own memory; movable, freed (and uncounted) on destruction.
class Buffer
{
public:
  Buffer() = default;
  // `owner`, when given, counts this buffer too (a method's own tracker, for its memory report).
  Buffer(Device& device, std::string name, std::uint64_t size, VkBufferUsageFlags usage, MemoryUse use,
    MemoryTracker* owner = nullptr);
  ~Buffer();
  Buffer(Buffer&& other) noexcept;
  Buffer& operator=(Buffer&& other) noexcept;
  Buffer(const Buffer&) = delete;
  Buffer& operator=(const Buffer&) = delete;

  explicit operator bool() const { return buffer_ != VK_NULL_HANDLE; }
  VkBuffer handle() const { return buffer_; }
  std::uint64_t size() const { return size_; }
  std::uint64_t allocated() const { return allocated_; } // what the driver allocated
  VkDeviceAddress address() const { return address_; }
  void* mapped() const { return mapped_; }
  const std::string& name() const { return name_; }

  void upload(const void* data, std::uint64_t bytes, std::uint64_t offset = 0);
  void download(void* data, std::uint64_t bytes, std::uint64_t offset = 0) const;
  void reset();

private:
  Device* device_ = nullptr;
  MemoryTracker* owner_ = nullptr;
  std::string name_;
  VkBuffer buffer_ = VK_NULL_HANDLE;
  VkDeviceMemory memory_ = VK_NULL_HANDLE;
  std::uint64_t size_ = 0;      // what the caller asked for
  std::uint64_t allocated_ = 0; // what the driver allocated (counted by the tracker)
  VkDeviceAddress address_ = 0;
  void* mapped_ = nullptr;
};

// Extension entry points, loaded once per device.
struct RayTracingFunctions
{
  PFN_vkCreateAccelerationStructureKHR createAccelerationStructure = nullptr;
  PFN_vkDestroyAccelerationStructureKHR destroyAccelerationStructure = nullptr;
  PFN_vkGetAccelerationStructureBuildSizesKHR getBuildSizes = nullptr;
  PFN_vkCmdBuildAccelerationStructuresKHR cmdBuild = nullptr;
  PFN_vkCmdCopyAccelerationStructureKHR cmdCopy = nullptr;
  PFN_vkCmdWriteAccelerationStructuresPropertiesKHR cmdWriteProperties = nullptr;
  PFN_vkGetAccelerationStructureDeviceAddressKHR getAddress = nullptr;
  PFN_vkCreateRayTracingPipelinesKHR createRayTracingPipelines = nullptr;
  PFN_vkGetRayTracingShaderGroupHandlesKHR getShaderGroupHandles = nullptr;
  PFN_vkCmdTraceRaysKHR cmdTraceRays = nullptr;
};

class Device
{
public:
  explicit Device(const DeviceOptions& options = DeviceOptions::fromEnvironment());
  ~Device();
  Device(const Device&) = delete;
  Device& operator=(const Device&) = delete;

  // A process-wide device for callers that do not manage their own (the VTK layer).
  static std::shared_ptr<Device> shared();

  const DeviceInfo& info() const { return info_; }
  RayPath rayPath() const { return rayPath_; }
  // Throws Unsupported, naming what is missing, when no ray path exists.
  void requireRayPath(const char* method) const;

  VkDevice handle() const { return device_; }
  VkPhysicalDevice physical() const { return physical_; }
  const RayTracingFunctions& rt() const { return rt_; }
  MemoryTracker& memory() { return memory_; }

  // Records commands with `record`, submits them and waits. Serialised: one submission at a time.
  // gpuSeconds (may be null): the device's own time from the start to the end of those commands, from
  // timestamps, which leaves out recording, submission and the wait's wake-up; -1 where the queue has no
  // timestamps.
  void submit(const std::function<void(VkCommandBuffer)>& record, double* gpuSeconds = nullptr);

  std::uint32_t memoryType(std::uint32_t typeBits, MemoryUse use, bool* hostVisible) const;

  // Diagnostics::pipelineStatistics (and pipelineIrFolder): pipelines are created to capture them, and
  // printStatistics writes them out (DeviceDiagnostics.cpp).
  bool capturesPipelineStatistics() const { return pipelineStatistics_; }
  bool capturesPipelineIr() const { return !pipelineIrFolder_.empty(); }
  void printStatistics(VkPipeline pipeline, const std::string& name) const;

  // Diagnostics::gpuMarks: mark() inside a timed submission's recording writes a timestamp once the
  // commands before it have finished, and the submission then prints to stderr a line of each mark's
  // milliseconds since the one before (the first since the start). Without it, or untimed, or past
  // kMaxMarks, mark() does nothing.
  void mark(VkCommandBuffer cmd, const char* label);
  static constexpr std::uint32_t kMaxMarks = 14;

private:
  void pickPhysicalDevice(const DeviceOptions& options);
  void printMarks(std::uint64_t startTick, std::uint64_t endTick) const;
  // The timestamp pool's size: a submission's start and end, then room for the marks where wanted.
  std::uint32_t timestampSlots() const { return 2 + (marksWanted_ ? kMaxMarks : 0); }
  void createLogicalDevice();

  VkInstance instance_ = VK_NULL_HANDLE;
  VkPhysicalDevice physical_ = VK_NULL_HANDLE;
  VkDevice device_ = VK_NULL_HANDLE;
  VkQueue queue_ = VK_NULL_HANDLE;
  std::uint32_t queueFamily_ = 0;
  VkCommandPool commandPool_ = VK_NULL_HANDLE;
  VkFence fence_ = VK_NULL_HANDLE;
  VkQueryPool timestamps_ = VK_NULL_HANDLE; // two: before and after a timed submission's commands; then the marks
  bool marksWanted_ = false;                // Diagnostics::gpuMarks
  bool marking_ = false;                    // a timed submission is recording
  std::vector<const char*> markLabels_;     // this submission's marks (string literals)
  double timestampPeriod_ = 0;              // nanoseconds a tick
  std::uint64_t timestampMask_ = 0;         // the queue's valid timestamp bits
  std::mutex submitMutex_;
  DeviceInfo info_;
  RayPath rayPath_ = RayPath::None;
  bool pipelineStatistics_ = false;
  std::string pipelineIrFolder_; // Diagnostics::pipelineIrFolder, where the device offers internal representations
  PFN_vkGetPipelineExecutableInternalRepresentationsKHR getExecutableIr_ = nullptr;
  PFN_vkGetPipelineExecutablePropertiesKHR getExecutableProperties_ = nullptr;
  PFN_vkGetPipelineExecutableStatisticsKHR getExecutableStatistics_ = nullptr;
  RayTracingFunctions rt_;
  MemoryTracker memory_;
  VkPhysicalDeviceMemoryProperties memoryProperties_{};
};

} // namespace rqv
