// The scene's point queries on the device: the points converted (recentred, float) into the query buffer,
// optionally put in the query order, located by the method's kernel in batches of one launch, and the
// answers renumbered to the mesh's cells.
#include "Kernels/SceneImpl.h"

#include <cmath>
#include <cstring>
#include <stdexcept>
#include <vector>

namespace rqv
{

void Scene::Impl::run(Method m, Output output, const double* xyz, std::size_t n, std::int64_t* cells, float* values,
  double* pcoords)
{
  lastKernelSeconds = 0;
  lastGpuSeconds = -1;
  lastOrdered = false;
  gpuTimedAll = true;
  if (queryOptions.stage != QueryOptions::Stage::Full &&
    (output != Output::CellId || (queryOptions.stage != QueryOptions::Stage::ReadPoint && m != Method::Bvh)))
    throw std::invalid_argument("a query stage other than Full is for cell-id queries, and Start and Boxes for bvh");
  if (n == 0)
    return;
  prepare(m, output);
  MethodImpl& impl = methodImpl(m);
  Kernel& k = kernel(m, output);
  // As many points a submission as one launch takes (2^24): each submission's wait costs wall time.
  const std::size_t chunk = std::min<std::size_t>(n, k.maxLaunch());
  gpu::QueryParams params = queryParams(impl, output, chunk);
  // The points go straight into the query buffer where it is mapped, else into the kept staging.
  const bool staged = forceStagedIo || !ioQueries.buffer.mapped();
  for (std::size_t first = 0; first < n; first += chunk)
  {
    const std::size_t count = std::min(chunk, n - first);
    QueryOrder* sorter = uploadBatch(xyz + 3 * first, count, staged);
    params.queryCount = static_cast<std::uint32_t>(count);
    params.queryBase = static_cast<std::uint32_t>(first);
    submitBatch(k, params, sorter);
    readAnswers(output, first, count, staged, cells, values, pcoords);
  }
}

gpu::QueryParams Scene::Impl::queryParams(MethodImpl& impl, Output output, std::size_t chunk)
{
  gpu::QueryParams params{};
  // 16 bytes a point: the points, then room for their indices in the query order.
  params.queries = ioAddress(ioQueries, chunk, 16, "query points");
  if (output == Output::Scalar)
    params.outValues = ioAddress(ioValues, chunk, 4, "query values");
  else
    params.outCells = ioAddress(ioCells, chunk, 4, "query cells");
  if (output == Output::Parametric)
    params.outParametric = ioAddress(ioParametric, chunk, 12, "query parametric");
  fillSharedAddresses(params, impl.needs(output));
  impl.fill(params);
  if (!queryOptions.secondRay)
    params.flags &= ~RQV_FLAG_RETRY;
  if (queryOptions.direction != QueryOptions::Direction::Random)
    params.flags |= RQV_FLAG_FIXED_DIRECTION |
      (std::uint32_t(queryOptions.direction) - std::uint32_t(QueryOptions::Direction::Diagonal))
        << RQV_FIXED_DIRECTION_SHIFT;
  return params;
}

QueryOrder* Scene::Impl::uploadBatch(const double* p, std::size_t count, bool staged)
{
  QueryOrder* sorter = queryOptions.spatialOrder != QueryOptions::SpatialOrder::Off && count >= QueryOrder::minimumBatch
    ? &queryOrder()
    : nullptr;
  // Auto: beside the conversion, how far apart consecutive points are; a batch that already runs
  // through space (cell centres in cell order, a ray's samples) gains nothing from the order.
  const bool judge = sorter && queryOptions.spatialOrder == QueryOptions::SpatialOrder::Auto;
  float* points = static_cast<float*>(
    staged ? stagingFor(ioUpload, count * 12, MemoryUse::Upload, "query points staging") : ioQueries.buffer.mapped());
  const unsigned threads = threadsFor(count);
  std::vector<double> rangeSteps(threads, 0.0);
  parallelRanges(count, threads, [&](unsigned t, std::size_t begin, std::size_t end) {
    double steps = 0;
    for (std::size_t i = begin; i < end; ++i)
    {
      float step = 0;
      for (int a = 0; a < 3; ++a)
      {
        const float x = static_cast<float>(p[3 * i + a] - data.origin[a]);
        points[3 * i + a] = x;
        // The previous point converted again rather than read back: it may be another range's, and
        // an upload buffer is slow to read.
        if (judge && i > 0)
          step = std::max(step, std::abs(x - static_cast<float>(p[3 * i + a - 3] - data.origin[a])));
      }
      steps += std::isfinite(step) ? step : 0.0f;
    }
    rangeSteps[t] = steps;
  });
  double steps = 0;
  for (double s : rangeSteps)
    steps += s;
  if (judge && steps * sorter->spacingsPerUnit(std::uint32_t(count)) < QueryOrder::coherentSpacings * double(count - 1))
    sorter = nullptr;
  if (staged)
    copyBuffer(ioUpload.buffer, ioQueries.buffer, count * 12);
  lastOrdered = lastOrdered || sorter;
  return sorter;
}

void Scene::Impl::submitBatch(Kernel& k, const gpu::QueryParams& params, QueryOrder* sorter)
{
  // The order's passes run in the same submission: their time is the queries' time.
  gpu::QueryParams launch = params;
  std::uint64_t ordered = 0;
  if (sorter)
  {
    ordered = params.queries + 12 * std::uint64_t(params.queryCount); // the indices follow the batch's points
    launch.flags |= RQV_FLAG_ORDERED_QUERIES;
  }
  const Stopwatch watch;
  double gpu = -1;
  const unsigned launches = queryOptions.launches;
  device->submit(
    [&](VkCommandBuffer cmd) {
      for (unsigned r = 0; r < launches; ++r)
      {
        if (r > 0)
        {
          // The repeat reads what the last one read and writes what it wrote: after it.
          VkMemoryBarrier barrier{ VK_STRUCTURE_TYPE_MEMORY_BARRIER };
          barrier.srcAccessMask = VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_SHADER_READ_BIT;
          barrier.dstAccessMask = VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_SHADER_READ_BIT;
          vkCmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_ALL_COMMANDS_BIT, VK_PIPELINE_STAGE_ALL_COMMANDS_BIT, 0, 1,
            &barrier, 0, nullptr, 0, nullptr);
        }
        if (sorter)
          sorter->record(cmd, params.queries, ordered, params.queryCount);
        k.record(cmd, launch, params.queryCount);
      }
      device->mark(cmd, "query kernel");
    },
    &gpu);
  lastKernelSeconds += watch.seconds() / launches;
  gpuTimedAll = gpuTimedAll && gpu >= 0;
  lastGpuSeconds = gpuTimedAll ? std::max(lastGpuSeconds, 0.0) + gpu / launches : -1;
}

void Scene::Impl::readAnswers(Output output, std::size_t first, std::size_t count, bool staged, std::int64_t* cells,
  float* values, double* pcoords)
{
  if (output == Output::Scalar)
  {
    std::memcpy(values + first, answers(ioValues, count * 4, staged), count * 4);
    return;
  }
  const unsigned threads = threadsFor(count);
  const std::int32_t* ids = static_cast<const std::int32_t*>(answers(ioCells, count * 4, staged));
  parallelRanges(count, threads, [&](unsigned, std::size_t begin, std::size_t end) {
    for (std::size_t i = begin; i < end; ++i)
      cells[first + i] = ids[i] < 0 ? -1 : data.sortedToOriginal[std::size_t(ids[i])];
  });
  if (output == Output::Parametric)
  {
    // (After the ids: both may come through the one readback staging.)
    const float* parametric = static_cast<const float*>(answers(ioParametric, count * 12, staged));
    parallelRanges(3 * count, threads, [&](unsigned, std::size_t begin, std::size_t end) {
      for (std::size_t i = begin; i < end; ++i)
        pcoords[3 * first + i] = parametric[i];
    });
  }
}

} // namespace rqv
