// The device's diagnostics for measuring runs (Diagnostics in SceneTuning.h): the kernels' compiler
// statistics and internal representations, and timestamps between a submission's passes.
#include "Kernels/Device.h"
#include "Kernels/SceneTuning.h"

#include <cctype>
#include <cstdio>
#include <string>
#include <vector>

namespace rqv
{

Diagnostics& Diagnostics::current()
{
  static Diagnostics diagnostics;
  return diagnostics;
}

void Device::printStatistics(VkPipeline pipeline, const std::string& name) const
{
  if (!pipelineStatistics_)
    return;
  VkPipelineInfoKHR info{ VK_STRUCTURE_TYPE_PIPELINE_INFO_KHR };
  info.pipeline = pipeline;
  std::uint32_t count = 0;
  if (getExecutableProperties_(device_, &info, &count, nullptr) != VK_SUCCESS)
  {
    std::fprintf(stderr, "rqv pipeline statistics: %s: none reported\n", name.c_str());
    return;
  }
  std::vector<VkPipelineExecutablePropertiesKHR> executables(count, { VK_STRUCTURE_TYPE_PIPELINE_EXECUTABLE_PROPERTIES_KHR });
  getExecutableProperties_(device_, &info, &count, executables.data());
  for (std::uint32_t e = 0; e < count; ++e)
  {
    VkPipelineExecutableInfoKHR which{ VK_STRUCTURE_TYPE_PIPELINE_EXECUTABLE_INFO_KHR };
    which.pipeline = pipeline;
    which.executableIndex = e;
    std::uint32_t n = 0;
    getExecutableStatistics_(device_, &which, &n, nullptr);
    std::vector<VkPipelineExecutableStatisticKHR> stats(n, { VK_STRUCTURE_TYPE_PIPELINE_EXECUTABLE_STATISTIC_KHR });
    getExecutableStatistics_(device_, &which, &n, stats.data());
    std::string line = "rqv pipeline statistics: " + name + " [" + executables[e].name + ", subgroup " +
      std::to_string(executables[e].subgroupSize) + "]";
    for (std::uint32_t k = 0; k < n; ++k)
    {
      const VkPipelineExecutableStatisticKHR& s = stats[k];
      std::string value;
      switch (s.format)
      {
      case VK_PIPELINE_EXECUTABLE_STATISTIC_FORMAT_BOOL32_KHR: value = s.value.b32 ? "true" : "false"; break;
      case VK_PIPELINE_EXECUTABLE_STATISTIC_FORMAT_INT64_KHR: value = std::to_string(s.value.i64); break;
      case VK_PIPELINE_EXECUTABLE_STATISTIC_FORMAT_UINT64_KHR: value = std::to_string(s.value.u64); break;
      default: value = std::to_string(s.value.f64); break;
      }
      line += std::string("; ") + s.name + " = " + value;
    }
    std::fprintf(stderr, "%s\n", line.c_str());
    if (!getExecutableIr_)
      continue;
    std::uint32_t irs = 0;
    getExecutableIr_(device_, &which, &irs, nullptr);
    std::vector<VkPipelineExecutableInternalRepresentationKHR> ir(irs, { VK_STRUCTURE_TYPE_PIPELINE_EXECUTABLE_INTERNAL_REPRESENTATION_KHR });
    getExecutableIr_(device_, &which, &irs, ir.data()); // sizes first
    std::vector<std::vector<char>> data(irs);
    for (std::uint32_t k = 0; k < irs; ++k)
    {
      data[k].resize(ir[k].dataSize);
      ir[k].pData = data[k].data();
    }
    getExecutableIr_(device_, &which, &irs, ir.data());
    for (std::uint32_t k = 0; k < irs; ++k)
    {
      std::string stem = name + "_" + std::to_string(e) + "_" + std::to_string(k);
      for (char& c : stem)
        if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_' && c != '-')
          c = '_';
      const std::string file = pipelineIrFolder_ + "/" + stem + (ir[k].isText ? ".txt" : ".bin");
      if (FILE* out = std::fopen(file.c_str(), "wb"))
      {
        std::fwrite(data[k].data(), 1, data[k].size(), out);
        std::fclose(out);
      }
      std::fprintf(stderr, "rqv pipeline ir: %s [%s] %s: %zu bytes -> %s\n", name.c_str(), executables[e].name, ir[k].name,
        data[k].size(), file.c_str());
    }
  }
}

void Device::mark(VkCommandBuffer cmd, const char* label)
{
  if (!marking_ || markLabels_.size() >= kMaxMarks)
    return;
  vkCmdWriteTimestamp(cmd, VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT, timestamps_, 2 + std::uint32_t(markLabels_.size()));
  markLabels_.push_back(label);
}

void Device::printMarks(std::uint64_t startTick, std::uint64_t endTick) const
{
  std::vector<std::uint64_t> ticks(markLabels_.size());
  if (vkGetQueryPoolResults(device_, timestamps_, 2, std::uint32_t(ticks.size()), ticks.size() * sizeof(ticks[0]), ticks.data(),
        sizeof(ticks[0]), VK_QUERY_RESULT_64_BIT | VK_QUERY_RESULT_WAIT_BIT) != VK_SUCCESS)
    return;
  const auto ms = [&](std::uint64_t from, std::uint64_t to) { return double((to - from) & timestampMask_) * timestampPeriod_ * 1e-6; };
  std::string line = "rqv gpu marks (ms):";
  std::uint64_t before = startTick;
  char field[96];
  for (std::size_t k = 0; k < ticks.size(); ++k)
  {
    std::snprintf(field, sizeof(field), " %s %.4f;", markLabels_[k], ms(before, ticks[k]));
    line += field;
    before = ticks[k];
  }
  std::snprintf(field, sizeof(field), " rest %.4f; total %.4f", ms(before, endTick), ms(startTick, endTick));
  std::fprintf(stderr, "%s\n", (line + field).c_str());
}

} // namespace rqv
