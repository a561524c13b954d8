// Internal: the scene's state, shared by Scene.cpp (queries) and Render.cpp (the ray marcher).
#pragma once

#include "Kernels/BoundaryShell.h"
#include "Kernels/BoxGrid.h"
#include "Kernels/AccelerationStructure.h"
#include "Kernels/FaceSharing.h"
#include "Kernels/Kernel.h"
#include "Kernels/ParallelRanges.h"
#include "Kernels/QueryOrder.h"
#include "Kernels/SceneTuning.h"
#include "Kernels/SceneData.h"
#include "Kernels/Stopwatch.h"
#include "Kernels/methods/Method.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <map>
#include <tuple>
#include <memory>

namespace rqv
{

struct Scene::Impl
{
  BuildOptions buildOptions;
  QueryOptions queryOptions;
  RenderTuning renderTuning;
  bool genericKernels = false;
  std::shared_ptr<Device> device;
  SceneData data;
  SharedBuffers buffers;
  Progress progress;
  MethodContext context;
  std::map<Method, std::unique_ptr<MethodImpl>> methods;
  std::map<std::tuple<Method, Output, QueryOptions::Stage, unsigned>, std::unique_ptr<Kernel>> kernels;
  double lastKernelSeconds = 0;
  double lastGpuSeconds = -1; // the device's timestamps around the same kernels; -1 without timestamps
  bool lastOrdered = false;   // some batch of the last call ran in the query order

  // The ray marcher's own state (Render.cpp): walk table, boundary shell, per-frame buffers, kernels.
  struct RenderState
  {
    MemoryTracker memory;
    Buffer neighbours;
    std::uint32_t neighbourStride = 0;
    AccelerationStructure shell;
    Buffer shellCells;
    bool shellBuilt = false;
    Buffer frame, transfer, opaqueFrom, depth, image;
    Buffer pixelList; // adaptive sampling: the pixels its second launch traces
    Buffer gradientOpacity; // RenderRequest::gradientOpacity's table
    Buffer hits;      // adaptive sampling: each traced ray's first cell and entry distance (RenderFrame::hits)
    std::vector<std::uint32_t> occupancyBits; // the occupancy grid on the host (adaptive sampling's footprint)
    Buffer occupancy; // one bit a voxel: some cell's box touches it
    Buffer occupancySeeds; // int a voxel: the touching cell with the nearest centre, or -1
    Buffer occupancyStarts; // bvh, uint a voxel: the deepest pair holding every touching cell
    Buffer tetRecords; // four vec4 a cell, for its tets (shared.h's RenderFrame::tetRecords)
    bool tetRecordsValid = false; // false again when the scalars change
    BoxGrid occupancyGrid; // from boxLo, as the marcher maps a sample (RenderFrame::occupancyDims, occupancyScale)
    float boxLo[3] = { 0, 0, 0 }, boxHi[3] = { 0, 0, 0 };
    bool boxKnown = false;
    std::size_t lastRays = 0; // rays the last frame traced
    bool lastCompiled = false; // the last frame made a new kernel
    // (method, bvh with the shell, blend mode with shading and gradient opacity, clipping planes or none)
    std::map<std::tuple<Method, bool, std::uint32_t, std::uint32_t>, std::unique_ptr<Kernel>> kernels;
  } render;

  Impl(std::shared_ptr<Device> d, const Mesh& mesh, const BuildOptions& build)
    : buildOptions(build)
    , device(std::move(d))
    , data(SceneData::fromMesh(mesh))
    , buffers(*device, data)
    , context{ *device, data, buffers, progress, [this]() -> const FaceSet& { return faceSet(); }, buildOptions }
  {
  }

  std::unique_ptr<FaceSet> faces;
  const FaceSet& faceSet()
  {
    if (!faces)
    {
      if (progress)
        progress(0.0, "sharing faces");
      faces = std::make_unique<FaceSet>(shareFaces(data));
      data.statistics.boundaryFaces = faces->boundary;
      data.statistics.interiorFaces = faces->interior;
      data.statistics.nonPlanarQuads = faces->nonPlanarQuads;
      data.statistics.worstQuadWarp = faces->worstWarp;
      data.statistics.stitchedFaces = faces->stitched;
      data.statistics.unresolvedInterfaceFaces = faces->unresolved;
      data.statistics.thinnestCell = faces->thinnestCell;
    }
    return *faces;
  }

  MethodImpl& methodImpl(Method m)
  {
    auto it = methods.find(m);
    if (it != methods.end())
      return *it->second;
    std::unique_ptr<MethodImpl> impl;
    switch (m)
    {
      case Method::Bvh: impl = createBvhMethod(context); break;
      case Method::RtBvh: impl = createRtBvhMethod(context); break;
      default: impl = createFaceMethod(m, context); break;
    }
    return *methods.emplace(m, std::move(impl)).first->second;
  }

  Specialisation specialisation(Method m, Output output)
  {
    Specialisation s;
    s.tetra = data.hasType[0];
    s.pyramid = data.hasType[1];
    s.wedge = data.hasType[2];
    s.hexahedron = data.hasType[3];
    s.cellStride = data.cellStride;
    s.output = output;
    s.cellScalars = output == Output::Scalar && data.association == ScalarAssociation::Cells;
    s.components = data.components;
    s.bilinear = false;
    s.finalTest = true;
    methodImpl(m).specialise(s);
    if (genericKernels)
    {
      // Everything on; the layout stays (offsets exist only for mixed meshes), the association too.
      s.tetra = s.pyramid = s.wedge = s.hexahedron = true;
      s.bilinear = s.bilinear || m == Method::SharedBilinearFaces;
    }
    return s;
  }

  void prepare(Method m, Output output)
  {
    if (output == Output::Scalar && data.association == ScalarAssociation::None)
      throw std::invalid_argument("scalar queries on a scene without scalars");
    MethodImpl& impl = methodImpl(m);
    if (impl.usesRayTracing())
      device->requireRayPath(methodName(m));
    if (!impl.built)
    {
      impl.memory().resetPeak();
      impl.build();
      impl.built = true;
    }
    // After the build: what a face method reads depends on what its preprocess found (non-planar quads).
    const BufferNeeds needs = impl.needs(output);
    if (needs.vertices)
      buffers.vertices();
    if (needs.cells)
    {
      buffers.cellIndices();
      buffers.cellOffsets();
    }
    if (needs.scalars)
      buffers.scalars();
    if (needs.tetCorners)
      buffers.tetCorners();
  }

  // The constants of a kernel specialised to `s` with workgroups of `localSize` (compute kernels) and
  // stopped after `stage`: the query kernels' and the marcher's alike.
  static SpecialisationValues specialisationValues(const Device& device, const Specialisation& s,
    std::uint32_t localSize, QueryOptions::Stage stage = QueryOptions::Stage::Full)
  {
    SpecialisationValues values{};
    values[RQV_SC_LOCAL_SIZE] = localSize;
    values[RQV_SC_HAS_TETRA] = s.tetra;
    values[RQV_SC_HAS_PYRAMID] = s.pyramid;
    values[RQV_SC_HAS_WEDGE] = s.wedge;
    values[RQV_SC_HAS_HEX] = s.hexahedron;
    values[RQV_SC_CELL_STRIDE] = s.cellStride;
    values[RQV_SC_OUTPUT] = s.output == Output::CellId ? RQV_OUTPUT_CELL_ID
      : s.output == Output::Scalar                     ? RQV_OUTPUT_SCALAR
                                                       : RQV_OUTPUT_PARAMETRIC;
    values[RQV_SC_CELL_SCALARS] = s.cellScalars;
    values[RQV_SC_BILINEAR] = s.bilinear;
    values[RQV_SC_FINAL_TEST] = s.finalTest;
    values[RQV_SC_STAGE] = static_cast<std::uint32_t>(stage);
    values[RQV_SC_BVH_WIDTH] = s.bvhWidth;
    values[RQV_SC_TET_CORNERS] = s.tetCorners;
    values[RQV_SC_COMPONENTS] = s.components;
    static_assert(std::uint32_t(QueryOptions::Stage::Boxes) == RQV_STAGE_BOXES, "Stage follows RQV_STAGE_*");
    return values;
  }

  Kernel& kernel(Method m, Output output)
  {
    auto key = std::make_tuple(m, output, queryOptions.stage, queryOptions.workgroupSize);
    auto it = kernels.find(key);
    if (it != kernels.end())
      return *it->second;
    MethodImpl& impl = methodImpl(m);
    const SpecialisationValues values =
      specialisationValues(*device, specialisation(m, output), queryOptions.workgroupSize, queryOptions.stage);
    auto k = std::make_unique<Kernel>(*device, impl.shaders(impl.usesRayTracing() ? device->rayPath() : RayPath::None), values);
    if (impl.accelerationStructure())
      k->bindAccelerationStructure(0, impl.accelerationStructure());
    return *kernels.emplace(key, std::move(k)).first->second;
  }

  // Query input/output buffers, grown on demand and kept between calls (not part of any method's memory).
  struct IoBuffer
  {
    Buffer buffer;
    std::size_t capacity = 0;
  };
  IoBuffer ioQueries, ioCells, ioValues, ioParametric;
  // Where the query buffers are not mapped (a discrete GPU's device memory): the points are written into
  // ioUpload and the answers read from ioReadback, both kept from call to call (a fresh staging buffer
  // each call costs its allocation and pinning).
  IoBuffer ioUpload, ioReadback;
  // A diagnostic's (Diagnostics::stagedIo): the discrete GPU's staged path on a device whose buffers map.
  const bool forceStagedIo = Diagnostics::current().stagedIo;
  std::unique_ptr<QueryOrder> order; // made on the first ordered batch

  QueryOrder& queryOrder()
  {
    if (!order)
    {
      // The bins cover the mesh's box: points outside it are outside every cell and go to its border bins.
      const Box box = data.vertexBox();
      order = std::make_unique<QueryOrder>(*device, box.lo, box.hi);
    }
    return *order;
  }

  // `io` with room for at least `bytes`, grown as needed (its capacity in bytes): the query buffers
  // (MemoryUse::Device) and their staging (Upload, Readback) alike.
  Buffer& grown(IoBuffer& io, std::size_t bytes, MemoryUse use, const char* name)
  {
    if (bytes > io.capacity)
    {
      // (Staging is only copied from and to: every buffer can be, Buffer adds the transfer usages.)
      const VkBufferUsageFlags usage = use == MemoryUse::Device ? VK_BUFFER_USAGE_STORAGE_BUFFER_BIT : 0;
      io.buffer = Buffer(*device, name, bytes, usage, use);
      io.capacity = bytes;
    }
    return io.buffer;
  }

  // Host-visible staging of at least `bytes` (MemoryUse Upload or Readback), mapped.
  void* stagingFor(IoBuffer& io, std::size_t bytes, MemoryUse use, const char* name)
  {
    return grown(io, bytes, use, name).mapped();
  }

  void copyBuffer(const Buffer& from, const Buffer& to, std::size_t bytes)
  {
    device->submit([&](VkCommandBuffer cmd) {
      const VkBufferCopy copy{ 0, 0, bytes };
      vkCmdCopyBuffer(cmd, from.handle(), to.handle(), 1, &copy);
    });
  }

  // Where a batch's answers are, `bytes` of them, read back from `io` (mapped, or through ioReadback).
  const void* answers(const IoBuffer& io, std::size_t bytes, bool staged)
  {
    if (!staged)
      return io.buffer.mapped();
    void* at = stagingFor(ioReadback, bytes, MemoryUse::Readback, "query answers staging");
    copyBuffer(io.buffer, ioReadback.buffer, bytes);
    return at;
  }

  std::uint64_t ioAddress(IoBuffer& io, std::size_t n, std::size_t bytesEach, const char* name)
  {
    return grown(io, n * bytesEach, MemoryUse::Device, name).address();
  }

  // The shared buffers a kernel reads (`needs`), by address in its push constants, and the mesh's longest
  // cell: the query kernels and the ray marcher fill them alike, before the method's own (MethodImpl::fill).
  void fillSharedAddresses(gpu::QueryParams& params, const BufferNeeds& needs)
  {
    if (needs.vertices)
      params.vertices = buffers.vertices().address();
    if (needs.cells)
    {
      params.cellIndices = buffers.cellIndices().address();
      params.cellOffsets = data.cellStride ? 0 : buffers.cellOffsets().address();
    }
    if (needs.scalars)
      params.scalars = buffers.scalars().address();
    if (needs.tetCorners)
      params.faceCells = buffers.tetCorners().address(); // the slot is free in bvh and rt-bvh (shared.h)
    params.rayLength = data.longestEdge;
  }

  // A point query of n points (SceneQuery.cpp): cells (mesh ids, -1 outside), values or pcoords as the output
  // asks, in batches of one launch each.
  void run(Method m, Output output, const double* xyz, std::size_t n, std::int64_t* cells, float* values,
    double* pcoords);
  // Its parts: the batches' parameters; one batch's points converted into the query buffer (and whether they
  // want the query order: the order, or null); its launches; its answers read back.
  gpu::QueryParams queryParams(MethodImpl& impl, Output output, std::size_t chunk);
  QueryOrder* uploadBatch(const double* xyz, std::size_t count, bool staged);
  void submitBatch(Kernel& k, const gpu::QueryParams& params, QueryOrder* sorter);
  void readAnswers(Output output, std::size_t first, std::size_t count, bool staged, std::int64_t* cells, float* values,
    double* pcoords);
  bool gpuTimedAll = true; // every batch of the current call had timestamps

};


} // namespace rqv
