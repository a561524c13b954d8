// The ray marcher's structures built once per scene: see RenderStructures.h.
#include "Kernels/RenderStructures.h"

#include <glm/glm.hpp>
#include <glm/gtc/type_ptr.hpp>

#include "Kernels/ParallelRanges.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <thread>

namespace rqv
{

// The occupancy grid over the box (state.boxLo to boxHi): about one voxel a cell, at most 256 a side,
// each voxel's bit set where some cell's query box (grown by what the cell tests accept) touches it. A
// sample in an empty voxel is outside every cell: on a concave mesh without a boundary shell (bvh) that
// spares a failing point query for every sample between the mesh's parts, and the image is unchanged.
// Each voxel's seed, the touching cell with the centre nearest the voxel's, starts the walk of a sample
// entering the mesh there, which would otherwise cost a point query.
void buildOccupancy(Device& device, const SceneData& data, Scene::Impl::RenderState& state)
{
  double extent[3], volume = 1;
  int flat = 0;
  for (int a = 0; a < 3; ++a)
  {
    extent[a] = double(state.boxHi[a]) - double(state.boxLo[a]);
    if (extent[a] > 0)
      volume *= extent[a];
    else
      ++flat;
  }
  const double voxels = std::max<double>(1, double(data.cellCount()));
  const double side = flat == 3 ? 1 : std::pow(volume / voxels, 1.0 / (3 - flat)); // a voxel's edge
  BoxGrid& grid = state.occupancyGrid;
  for (int a = 0; a < 3; ++a)
  {
    grid.lo[a] = state.boxLo[a];
    grid.resolution[a] = extent[a] > 0 ? std::uint32_t(std::clamp(std::ceil(extent[a] / side), 1.0, 256.0)) : 1u;
    // The kernel's scale is a float: the host maps with that same value.
    grid.scale[a] = extent[a] > 0 ? double(float(grid.resolution[a] / extent[a])) : 0.0;
  }
  const std::size_t total = grid.voxelCount();
  std::vector<std::uint32_t> bits((total + 31) / 32, 0u);
  std::vector<std::int32_t> seeds(total, -1);
  std::vector<float> seedDistance(total, std::numeric_limits<float>::infinity());
  const std::vector<Box> boxes = data.queryBoxes();
  // In slabs of layers, one a thread (each voxel in one slab, the cells in order within it: what one thread
  // makes). A slab's layers may share a word of `bits` with the next slab's only when a layer is not a
  // whole number of words: such slabs set their bits through an atomic or.
  const bool layersShareWords = (std::size_t(grid.resolution[0]) * grid.resolution[1]) % 32 != 0;
  forEachGridSlab(grid, boxes.size(), [&](std::uint32_t zFirst, std::uint32_t zLast) {
    for (std::size_t c = 0; c < boxes.size(); ++c)
    {
      float centre[3] = { 0, 0, 0 };
      bool centred = false;
      grid.forEachVoxelTouching(
        boxes[c],
        [&](std::size_t bit, const std::uint32_t* at) {
          if (layersShareWords)
            __atomic_fetch_or(&bits[bit >> 5], 1u << (bit & 31u), __ATOMIC_RELAXED);
          else
            bits[bit >> 5] |= 1u << (bit & 31u);
          if (!centred)
          {
            const std::uint32_t first = data.cellFirst(c), n = data.cellSize(c);
            for (std::uint32_t k = 0; k < n; ++k)
              for (int a = 0; a < 3; ++a)
                centre[a] += data.vertex(data.cellIndices[first + k])[a] / float(n);
            centred = true;
          }
          // The seed: the touching cell whose centre is nearest the voxel's.
          float distance = 0;
          for (int a = 0; a < 3; ++a)
          {
            if (!(grid.scale[a] > 0))
              continue;
            const float d = grid.lo[a] + (float(at[a]) + 0.5f) / float(grid.scale[a]) - centre[a];
            distance += d * d;
          }
          if (distance < seedDistance[bit])
          {
            seedDistance[bit] = distance;
            seeds[bit] = static_cast<std::int32_t>(c);
          }
        },
        zFirst, zLast);
    }
  });
  uploadInto(device, state.occupancy, &state.memory, "occupancy grid", bits.data(), bits.size());
  state.occupancyBits = bits;
  uploadInto(device, state.occupancySeeds, &state.memory, "occupancy seeds", seeds.data(), seeds.size());
}

// bvh (RenderFrame::occupancyStarts): per voxel of the occupancy grid, the deepest pair of the tree holding
// every cell whose box touches it, as bvh's start grid for point queries has it (Bvh.h startsPerVoxel).
void buildBvhStarts(Device& device, const SceneData& data, const MethodImpl& bvh, Scene::Impl::RenderState& state)
{
  const std::vector<std::uint32_t> starts = bvh.subtreeStarts(state.occupancyGrid, data.queryBoxes());
  uploadInto(device, state.occupancyStarts, &state.memory, "occupancy bvh starts", starts.data(), starts.size());
}

// The tets' records (shared.h's RenderFrame::tetRecords): per tet the rows of the inverse of its edge
// matrix, computed in double, with v0 in their w, then its scalars; other cells' records stay zero.
void buildTetRecords(Device& device, const SceneData& data, Scene::Impl::RenderState& state)
{
  std::vector<float> records(16 * data.cellCount(), 0.0f);
  const bool cellScalars = data.association == ScalarAssociation::Cells;
  for (std::size_t c = 0; c < data.cellCount(); ++c)
  {
    if (data.cellSize(c) != 4)
      continue;
    const std::uint32_t* ids = data.cellIndices.data() + data.cellFirst(c);
    const glm::dvec3 v0 = glm::make_vec3(data.vertex(ids[0]));
    const glm::dmat3 edges(glm::dvec3(glm::make_vec3(data.vertex(ids[1]))) - v0,
      glm::dvec3(glm::make_vec3(data.vertex(ids[2]))) - v0, glm::dvec3(glm::make_vec3(data.vertex(ids[3]))) - v0); // columns
    const glm::dmat3 rows = glm::transpose(edges);
    const double det = glm::dot(rows[0], glm::cross(rows[1], rows[2]));
    float* r = records.data() + 16 * c;
    if (det != 0 && std::isfinite(det))
    {
      // The inverse's row i: the cross product of the other two columns over the determinant.
      for (int i = 0; i < 3; ++i)
      {
        const glm::dvec3 row = glm::cross(edges[(i + 1) % 3], edges[(i + 2) % 3]) / det;
        for (int j = 0; j < 3; ++j)
          r[4 * i + j] = static_cast<float>(row[j]);
        r[4 * i + 3] = static_cast<float>(v0[i]);
      }
    }
    else
    {
      // A flat tet holds no volume: NaN coordinates, which fail the inside test, so the walk moves on.
      for (int i = 0; i < 3; ++i)
      {
        for (int j = 0; j < 3; ++j)
          r[4 * i + j] = std::numeric_limits<float>::quiet_NaN();
        r[4 * i + 3] = static_cast<float>(v0[i]);
      }
    }
    for (int k = 0; k < 4; ++k)
      r[12 + k] = data.scalars.empty() ? 0.0f : cellScalars ? data.scalars[c] : data.scalars[ids[k]];
  }
  uploadInto(device, state.tetRecords, &state.memory, "tet records", records.data(), records.size());
  state.tetRecordsValid = true;
}

} // namespace rqv
