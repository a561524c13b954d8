// The volume ray marcher on the host: the walk table and the boundary shell it needs (built once per
// scene), the frame's buffers, and the launch of shaders/march.glsl for the chosen method.
#include "Kernels/SceneImpl.h"

#include <cmath>
#include <cstring>

namespace rqv
{
namespace
{

const char* methodStem(Method m)
{
  switch (m)
  {
    case Method::Bvh: return "bvh";
    case Method::RtBvh: return "rt_bvh";
    case Method::RepFaces: return "rep_faces";
    case Method::SharedFaces: return "shared_faces";
    case Method::SharedBilinearFaces: return "shared_bilinear_faces";
  }
  return "";
}

template <typename T>
void uploadInto(Device& device, Buffer& buffer, MemoryTracker* owner, const char* name, const T* data, std::size_t count)
{
  const std::uint64_t bytes = std::max<std::uint64_t>(count * sizeof(T), 16);
  if (!buffer || buffer.size() < bytes)
    buffer = Buffer(device, name, bytes, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, MemoryUse::Device, owner);
  buffer.upload(data, count * sizeof(T));
}

} // namespace

void Scene::render(Method method, const RenderRequest& request, std::uint32_t* rgba)
{
  Impl& impl = *impl_;
  Device& device = *impl.device;
  impl.lastKernelSeconds = 0;
  impl.lastGpuSeconds = -1;
  if (request.width == 0 || request.height == 0)
    return;
  if (!(request.sampleDistance > 0))
    throw std::invalid_argument("render: the sample distance must be positive");
  if (request.transfer.size() < 8 || request.transfer.size() % 4 != 0)
    throw std::invalid_argument("render: the transfer function needs at least two RGBA entries");
  impl.prepare(method, Output::Scalar);
  MethodImpl& methodImpl = impl.methodImpl(method);
  const bool rayTraced = methodImpl.usesRayTracing();
  Impl::RenderState& state = impl.render;

  // The walk reads cell tests, so the points and cells, whatever the method itself reads.
  const Buffer& vertices = impl.buffers.vertices();
  const Buffer& cellIndices = impl.buffers.cellIndices();
  const Buffer& cellOffsets = impl.buffers.cellOffsets();
  if (request.coherent && !state.neighbours)
  {
    const CellNeighbours n = cellNeighbours(impl.data, impl.faceSet());
    state.neighbourStride = n.stride;
    uploadInto(device, state.neighbours, &state.memory, "cell neighbours", n.cells.data(), n.cells.size());
  }
  if (request.coherent && rayTraced && !state.shellBuilt)
  {
    const BoundaryShell shell = boundaryShell(impl.data, impl.faceSet());
    impl.data.statistics.boundaryShellOpenEdges = shell.openEdges;
    impl.data.statistics.boundaryShellNonManifoldFaces = shell.nonManifoldFaces;
    state.shell = AccelerationStructure::fromTriangles(
      device, &state.memory, vertices, static_cast<std::uint32_t>(impl.data.pointCount()), shell.triangles);
    uploadInto(device, state.shellCells, &state.memory, "shell cells", shell.cells.data(), shell.cells.size());
    state.shellBuilt = true;
  }

  auto found = state.kernels.find(method);
  if (found == state.kernels.end())
  {
    KernelShaders shaders;
    const std::string stem = methodStem(method);
    if (!rayTraced)
      shaders.main = "march_bvh";
    else
    {
      shaders = methodImpl.shaders(device.rayPath());
      shaders.main = "march_" + stem + (device.rayPath() == RayPath::Pipeline ? "_rgen" : "_rq");
      shaders.accelerationStructures = 2;
      if (shaders.pipeline)
        shaders.hitGroups.push_back(HitGroup{ "face_rchit", "" }); // the shell's triangles
    }
    const Specialisation s = impl.specialisation(method, Output::Scalar);
    SpecialisationValues values{};
    values[RQV_SC_LOCAL_SIZE] = 64;
    values[RQV_SC_HAS_TETRA] = s.tetra;
    values[RQV_SC_HAS_PYRAMID] = s.pyramid;
    values[RQV_SC_HAS_WEDGE] = s.wedge;
    values[RQV_SC_HAS_HEX] = s.hexahedron;
    values[RQV_SC_CELL_STRIDE] = s.cellStride;
    values[RQV_SC_OUTPUT] = RQV_OUTPUT_SCALAR;
    values[RQV_SC_CELL_SCALARS] = s.cellScalars;
    values[RQV_SC_BILINEAR] = s.bilinear;
    values[RQV_SC_FINAL_TEST] = s.finalTest;
    auto kernel = std::make_unique<Kernel>(device, shaders, values);
    if (rayTraced)
      kernel->bindAccelerationStructure(0, methodImpl.accelerationStructure());
    found = state.kernels.emplace(method, std::move(kernel)).first;
  }
  Kernel& kernel = *found->second;
  if (rayTraced && state.shellBuilt)
    kernel.bindAccelerationStructure(1, state.shell.tlas());
  else if (rayTraced)
    kernel.bindAccelerationStructure(1, methodImpl.accelerationStructure()); // bound, never traced

  // The frame.
  const std::size_t pixels = std::size_t(request.width) * request.height;
  const std::size_t entries = request.transfer.size() / 4;
  uploadInto(device, state.transfer, &state.memory, "transfer function", request.transfer.data(), request.transfer.size());
  // For empty-space skipping: from each entry, the first one ahead that is not fully transparent.
  std::vector<std::uint32_t> opaqueFrom(entries);
  std::uint32_t next = static_cast<std::uint32_t>(entries);
  for (std::size_t i = entries; i-- > 0;)
  {
    if (request.transfer[4 * i + 3] > 0.0f)
      next = static_cast<std::uint32_t>(i);
    opaqueFrom[i] = next;
  }
  uploadInto(device, state.opaqueFrom, &state.memory, "transfer opacity runs", opaqueFrom.data(), opaqueFrom.size());
  if (request.maxDistance)
    uploadInto(device, state.depth, &state.memory, "depth", request.maxDistance, pixels);
  if (!state.image || state.image.size() < pixels * 4)
    state.image = Buffer(device, "image", pixels * 4, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, MemoryUse::Device, &state.memory);

  gpu::RenderFrame frame{};
  frame.transfer = state.transfer.address();
  frame.maxDistance = request.maxDistance ? state.depth.address() : 0;
  frame.image = state.image.address();
  frame.neighbours = state.neighbours ? state.neighbours.address() : 0;
  frame.shellCells = state.shellCells ? state.shellCells.address() : 0;
  const SceneData& data = impl.data;
  for (int a = 0; a < 3; ++a)
  {
    frame.eye[a] = static_cast<float>(request.eye[a] - data.origin[a]);
    frame.pixel00[a] = static_cast<float>(request.pixel00[a] - data.origin[a]);
    frame.pixelDx[a] = static_cast<float>(request.pixelDx[a]);
    frame.pixelDy[a] = static_cast<float>(request.pixelDy[a]);
    frame.viewDirection[a] = static_cast<float>(request.viewDirection[a]);
  }
  const double length = std::sqrt(request.viewDirection[0] * request.viewDirection[0] +
    request.viewDirection[1] * request.viewDirection[1] + request.viewDirection[2] * request.viewDirection[2]);
  for (int a = 0; a < 3 && length > 0; ++a)
    frame.viewDirection[a] = static_cast<float>(request.viewDirection[a] / length);
  // The mesh's box, recentred (slightly grown: float rounding must not clip cells at the box).
  float lo[3] = { 0, 0, 0 }, hi[3] = { 0, 0, 0 };
  for (std::size_t i = 0; i < data.pointCount(); ++i)
    for (int a = 0; a < 3; ++a)
    {
      const float v = data.vertices[3 * i + a];
      lo[a] = i ? std::min(lo[a], v) : v;
      hi[a] = i ? std::max(hi[a], v) : v;
    }
  for (int a = 0; a < 3; ++a)
  {
    const float grow = 1e-4f * (hi[a] - lo[a]) + 1e-30f;
    frame.boxLo[a] = lo[a] - grow;
    frame.boxHi[a] = hi[a] + grow;
  }
  frame.width = request.width;
  frame.height = request.height;
  frame.sampleDistance = static_cast<float>(request.sampleDistance);
  frame.scalarMin = static_cast<float>(request.scalarMin);
  const double range = request.scalarMax - request.scalarMin;
  frame.scalarScale = static_cast<float>(range > 0 ? double(entries - 1) / range : 0.0);
  frame.entries = static_cast<std::uint32_t>(entries);
  frame.flags = (request.parallel ? RQV_RENDER_PARALLEL : 0u) | (request.coherent ? RQV_RENDER_COHERENT : 0u) |
    (request.maxDistance ? RQV_RENDER_DEPTH : 0u) | (state.shellBuilt && request.coherent ? RQV_RENDER_SHELL : 0u);
  frame.neighbourStride = state.neighbourStride;
  frame.seed = request.seed;
  frame.opaqueFrom = state.opaqueFrom.address();
  uploadInto(device, state.frame, &state.memory, "frame", &frame, 1);

  gpu::QueryParams params{};
  params.vertices = vertices.address();
  params.cellIndices = cellIndices.address();
  params.cellOffsets = data.cellStride ? 0 : cellOffsets.address();
  params.scalars = impl.buffers.scalars().address();
  params.rayLength = data.longestEdge;
  methodImpl.fill(params);
  params.frame = state.frame.address();
  params.queryCount = static_cast<std::uint32_t>(pixels);

  if (pixels > kernel.maxLaunch())
    throw std::invalid_argument("render: images above " + std::to_string(kernel.maxLaunch()) + " pixels are not supported");
  const auto start = std::chrono::steady_clock::now();
  device.submit([&](VkCommandBuffer cmd) { kernel.record(cmd, params, static_cast<std::uint32_t>(pixels)); },
    &impl.lastGpuSeconds);
  impl.lastKernelSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  state.image.download(rgba, pixels * 4);
}

MemoryReport Scene::renderMemory()
{
  MemoryReport report;
  report.cells = impl_->data.cellCount();
  for (const auto& [name, bytes] : impl_->render.memory.live())
  {
    report.buffers[name] += bytes;
    report.finalBytes += bytes;
  }
  report.peakBytes = impl_->render.memory.peak();
  return report;
}

} // namespace rqv
