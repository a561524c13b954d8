#include "Kernels/Scene.h"

#include "Kernels/FaceSharing.h"
#include "Kernels/Kernel.h"
#include "Kernels/Morton.h"
#include "Kernels/SceneData.h"
#include "Kernels/SceneImpl.h"
#include "Kernels/methods/Method.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace rqv
{

// ---- names ----

const char* methodName(Method method)
{
  switch (method)
  {
    case Method::Bvh: return "bvh";
    case Method::RtBvh: return "rt-bvh";
    case Method::RepFaces: return "rep-faces";
    case Method::SharedFaces: return "shared-faces";
    case Method::SharedBilinearFaces: return "shared-bilinear-faces";
  }
  return "?";
}

Method parseMethod(const std::string& name)
{
  for (Method m : kAllMethods)
    if (name == methodName(m))
      return m;
  std::string list;
  for (Method m : kAllMethods)
    list += std::string(list.empty() ? "" : ", ") + methodName(m);
  throw std::invalid_argument("unknown method '" + name + "'; methods are " + list);
}

std::string Specialisation::describe() const
{
  std::ostringstream s;
  s << "cells:" << (tetra ? " tetra" : "") << (pyramid ? " pyramid" : "") << (wedge ? " wedge" : "")
    << (hexahedron ? " hexahedron" : "") << "; layout: " << (cellStride ? "uniform stride " : "offsets");
  if (cellStride)
    s << cellStride;
  s << "; output: "
    << (output == Output::CellId ? "cell id" : output == Output::Scalar ? "scalar" : "cell id + parametric");
  if (output == Output::Scalar)
    s << (cellScalars ? " (per cell)" : " (interpolated)");
  s << "; newton: " << (newton() ? "yes" : "no") << "; bilinear: " << (bilinear ? "yes" : "no")
    << "; final test: " << (finalTest ? "yes" : "no");
  if (bvhWidth != 2)
    s << "; bvh width: " << bvhWidth;
  if (tetCorners)
    s << "; tet corners";
  return s.str();
}

std::string MemoryReport::describe() const
{
  std::ostringstream s;
  s << "final " << finalBytes << " B (" << bytesPerCell() << " B/cell), peak " << peakBytes << " B:";
  for (const auto& [name, bytes] : buffers)
    s << " " << name << "=" << bytes;
  return s.str();
}

// ---- SceneData ----

namespace
{

// Every pair of a cell's points: the longest is the cell's diameter. A ray leaving a convex cell from
// inside travels at most that far; the longest edge alone (the paper's bound) misses a hex's diagonal.
double cellDiameter(const Mesh& mesh, std::size_t cell)
{
  const std::int64_t* ids = mesh.cellPoints(cell);
  const std::int64_t n = mesh.cellSize(cell);
  double longest = 0;
  for (std::int64_t a = 0; a < n; ++a)
    for (std::int64_t b = a + 1; b < n; ++b)
    {
      double d2 = 0;
      for (int k = 0; k < 3; ++k)
      {
        const double d = mesh.points[3 * ids[a] + k] - mesh.points[3 * ids[b] + k];
        d2 += d * d;
      }
      longest = std::max(longest, d2);
    }
  return std::sqrt(longest);
}

int typeSlot(std::int64_t pointCount)
{
  return pointCount == 4 ? 0 : pointCount == 5 ? 1 : pointCount == 6 ? 2 : 3;
}

} // namespace

SceneData SceneData::fromMesh(const Mesh& mesh)
{
  mesh.validate();
  const Bounds bounds = meshBounds(mesh);
  // The device's float vertices, relative to the box centre; 1e18: a squared distance still fits.
  checkRepresentable(mesh, bounds, 24, 1e18, "the device's float");
  SceneData d;
  for (int a = 0; a < 3; ++a)
    d.origin[a] = d.statistics.origin[a] = bounds.center(a);
  const std::size_t nPoints = mesh.pointCount(), nCells = mesh.cellCount();
  // Recentre in double, then convert: float keeps 24 bits relative to the mesh's extent, not its offset.
  d.vertices.resize(3 * nPoints);
  for (std::size_t i = 0; i < nPoints; ++i)
    for (int a = 0; a < 3; ++a)
      d.vertices[3 * i + a] = static_cast<float>(mesh.points[3 * i + a] - d.origin[a]);

  std::vector<float> centres(3 * nCells);
  std::int64_t firstSize = mesh.cellSize(0);
  bool uniform = true;
  double longest = 0;
  for (std::size_t c = 0; c < nCells; ++c)
  {
    const std::int64_t n = mesh.cellSize(c);
    uniform = uniform && n == firstSize;
    d.hasType[typeSlot(n)] = true;
    ++d.statistics.cellsByType[typeSlot(n)];
    const std::int64_t* ids = mesh.cellPoints(c);
    for (int a = 0; a < 3; ++a)
    {
      double sum = 0;
      for (std::int64_t k = 0; k < n; ++k)
        sum += d.vertices[3 * ids[k] + a];
      centres[3 * c + a] = static_cast<float>(sum / double(n));
    }
    longest = std::max(longest, cellDiameter(mesh, c));
  }
  d.longestEdge = static_cast<float>(longest);
  d.statistics.longestEdge = longest;
  d.statistics.cells = nCells;
  d.statistics.points = nPoints;
  d.cellStride = uniform ? static_cast<std::uint32_t>(firstSize) : 0;

  const std::vector<std::uint32_t> order = mortonOrder(centres);
  d.sortedToOriginal.resize(nCells);
  d.cellIndices.reserve(mesh.connectivity.size());
  if (!uniform)
    d.cellOffsets.reserve(nCells + 1);
  for (std::size_t s = 0; s < nCells; ++s)
  {
    const std::uint32_t c = order[s];
    d.sortedToOriginal[s] = c;
    if (!uniform)
      d.cellOffsets.push_back(static_cast<std::uint32_t>(d.cellIndices.size()));
    const std::int64_t* ids = mesh.cellPoints(c);
    for (std::int64_t k = 0; k < mesh.cellSize(c); ++k)
      d.cellIndices.push_back(static_cast<std::uint32_t>(ids[k]));
  }
  if (!uniform)
    d.cellOffsets.push_back(static_cast<std::uint32_t>(d.cellIndices.size()));
  if (d.cellIndices.size() > std::numeric_limits<std::uint32_t>::max())
    throw InvalidMesh("mesh: more than 2^32 connectivity entries");

  d.association = mesh.association;
  if (mesh.association == ScalarAssociation::Cells)
  {
    d.scalars.resize(nCells);
    for (std::size_t s = 0; s < nCells; ++s)
      d.scalars[s] = mesh.scalars[order[s]];
  }
  else if (mesh.association == ScalarAssociation::Points)
    d.scalars = mesh.scalars;
  return d;
}

Box SceneData::vertexBox() const
{
  Box box{ { 0, 0, 0 }, { 0, 0, 0 } };
  for (std::size_t i = 0; i < pointCount(); ++i)
    for (int a = 0; a < 3; ++a)
    {
      const float v = vertices[3 * i + a];
      box.lo[a] = i ? std::min(box.lo[a], v) : v;
      box.hi[a] = i ? std::max(box.hi[a], v) : v;
    }
  return box;
}

std::vector<Box> SceneData::cellBoxes() const
{
  const float inf = std::numeric_limits<float>::infinity();
  std::vector<Box> boxes(cellCount());
  for (std::size_t c = 0; c < cellCount(); ++c)
  {
    Box b{ { inf, inf, inf }, { -inf, -inf, -inf } };
    const std::uint32_t first = cellFirst(c), n = cellSize(c);
    for (std::uint32_t k = 0; k < n; ++k)
    {
      const float* v = vertex(cellIndices[first + k]);
      for (int a = 0; a < 3; ++a)
      {
        b.lo[a] = std::min(b.lo[a], v[a]);
        b.hi[a] = std::max(b.hi[a], v[a]);
      }
    }
    boxes[c] = b;
  }
  return boxes;
}

std::vector<Box> SceneData::queryBoxes() const
{
  std::vector<Box> boxes = cellBoxes();
  for (Box& b : boxes)
  {
    float size = 0, magnitude = 0;
    for (int a = 0; a < 3; ++a)
    {
      size = std::max(size, b.hi[a] - b.lo[a]);
      magnitude = std::max({ magnitude, std::abs(b.lo[a]), std::abs(b.hi[a]) });
    }
    const float grow = 2 * RQV_INSIDE_TOLERANCE * size + 4 * std::numeric_limits<float>::epsilon() * magnitude;
    for (int a = 0; a < 3; ++a)
    {
      b.lo[a] -= grow;
      b.hi[a] += grow;
    }
  }
  return boxes;
}

// ---- SharedBuffers ----

namespace
{

VkBufferUsageFlags sharedUsage(const Device& device)
{
  VkBufferUsageFlags usage = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT;
  if (device.info().accelerationStructure) // the point buffer is also the face methods' BLAS vertex input
    usage |= VK_BUFFER_USAGE_ACCELERATION_STRUCTURE_BUILD_INPUT_READ_ONLY_BIT_KHR;
  return usage;
}

template <typename T>
const Buffer& uploadOnce(Buffer& buffer, Device& device, MemoryTracker& tracker, const char* name,
  const std::vector<T>& values)
{
  if (!buffer && !values.empty())
  {
    buffer = Buffer(device, name, values.size() * sizeof(T), sharedUsage(device), MemoryUse::Device, &tracker);
    buffer.upload(values.data(), values.size() * sizeof(T));
  }
  return buffer;
}

} // namespace

const Buffer& SharedBuffers::vertices()
{
  if (!vertices_ && !data_.vertices.empty())
  {
    std::vector<float> padded(4 * data_.pointCount(), 0.0f);
    for (std::size_t i = 0; i < data_.pointCount(); ++i)
      for (int a = 0; a < 3; ++a)
        padded[4 * i + a] = data_.vertices[3 * i + a];
    uploadOnce(vertices_, device_, memory_, "points", padded);
  }
  return vertices_;
}

const Buffer& SharedBuffers::cellIndices()
{
  return uploadOnce(cellIndices_, device_, memory_, "cell point ids", data_.cellIndices);
}

const Buffer& SharedBuffers::cellOffsets()
{
  return uploadOnce(cellOffsets_, device_, memory_, "cell offsets", data_.cellOffsets);
}

const Buffer& SharedBuffers::tetCorners()
{
  if (!tetCorners_ && data_.cellStride == 4 && data_.cellCount() > 0)
  {
    std::vector<float> corners(12 * data_.cellCount());
    for (std::size_t c = 0; c < data_.cellCount(); ++c)
      for (int k = 0; k < 4; ++k)
        for (int a = 0; a < 3; ++a)
          corners[12 * c + 3 * k + a] = data_.vertices[3 * std::size_t(data_.cellIndices[4 * c + k]) + a];
    uploadOnce(tetCorners_, device_, memory_, "tet corners", corners);
  }
  return tetCorners_;
}

const Buffer& SharedBuffers::scalars()
{
  const char* name = data_.association == ScalarAssociation::Cells ? "cell scalars" : "point scalars";
  return uploadOnce(scalars_, device_, memory_, name, data_.scalars);
}

void SharedBuffers::report(const BufferNeeds& needs, MemoryReport& report) const
{
  auto add = [&](const Buffer& b) {
    if (b)
    {
      report.buffers[b.name()] += b.allocated();
      report.finalBytes += b.allocated();
    }
  };
  if (needs.vertices)
    add(vertices_);
  if (needs.cells)
  {
    add(cellIndices_);
    add(cellOffsets_);
  }
  if (needs.scalars)
    add(scalars_);
  if (needs.tetCorners)
    add(tetCorners_);
}

// ---- Scene ----

Scene::Scene(std::shared_ptr<Device> device, const Mesh& mesh, const BuildOptions& build)
  : impl_(std::make_unique<Impl>(std::move(device), mesh, build))
{
}

Scene::Scene(std::shared_ptr<Device> device, const Mesh& mesh)
  : Scene(device, mesh, BuildOptions::forDevice(*device))
{
}

BuildOptions BuildOptions::forDevice(const Device& device)
{
  BuildOptions options;
  if (!device.info().isCpu)
  {
    options.presplit = false;
    options.bvhLeafSize = 2;
    options.bvhWidth = 2;
  }
  return options;
}

void SceneTuning::setQueryOptions(Scene& scene, const QueryOptions& options)
{
  const unsigned w = options.workgroupSize;
  if (w < 32 || w > 1024 || (w & (w - 1)) != 0)
    throw std::invalid_argument("QueryOptions::workgroupSize must be a power of two from 32 to 1024, not " + std::to_string(w));
  if (options.launches < 1 || options.launches > 1000)
    throw std::invalid_argument("QueryOptions::launches must be from 1 to 1000, not " + std::to_string(options.launches));
  scene.impl_->queryOptions = options;
}

void SceneTuning::setGenericKernels(Scene& scene, bool generic)
{
  Scene::Impl& impl = *scene.impl_;
  if (generic != impl.genericKernels)
  {
    impl.kernels.clear();
    impl.render.kernels.clear();
  }
  impl.genericKernels = generic;
}

const QueryOptions& SceneTuning::queryOptions(const Scene& scene)
{
  return scene.impl_->queryOptions;
}

void SceneTuning::setRenderTuning(Scene& scene, const RenderTuning& tuning)
{
  scene.impl_->renderTuning = tuning;
}

Scene::~Scene() = default;

void Scene::setScalars(std::vector<float> scalars, ScalarAssociation association, std::uint32_t components)
{
  SceneData& d = impl_->data;
  if (components < 1 || components > 4)
    throw std::invalid_argument("scene: " + std::to_string(components) + " components a tuple (1 to 4 render)");
  const std::size_t expected = components * (association == ScalarAssociation::Points ? d.pointCount()
    : association == ScalarAssociation::Cells                                         ? d.cellCount()
                                                                                      : 0);
  if (scalars.size() != expected)
    throw InvalidMesh("scene: " + std::to_string(scalars.size()) + " scalars for " + std::to_string(expected) +
      (association == ScalarAssociation::Points ? " point" : " cell") + " values");
  if (association == ScalarAssociation::Cells)
  {
    d.scalars.resize(scalars.size());
    for (std::size_t s = 0; s < d.cellCount(); ++s)
      for (std::uint32_t c = 0; c < components; ++c)
        d.scalars[s * components + c] = scalars[std::size_t(d.sortedToOriginal[s]) * components + c];
  }
  else
    d.scalars = std::move(scalars);
  // Kernels specialised on the old association or tuple size are stale; structures are not.
  if (association != d.association || components != d.components)
  {
    impl_->kernels.clear();
    impl_->render.kernels.clear();
  }
  d.association = association;
  d.components = components;
  impl_->render.tetRecordsValid = false; // they hold the scalars
  impl_->buffers.dropScalars();
}

void Scene::prepare(Method method, Output output)
{
  impl_->prepare(method, output);
  impl_->kernel(method, output);
}

void Scene::locate(Method method, const double* xyz, std::size_t n, std::int64_t* cells)
{
  impl_->run(method, Output::CellId, xyz, n, cells, nullptr, nullptr);
}

void Scene::sample(Method method, const double* xyz, std::size_t n, float* values)
{
  if (impl_->data.components != 1)
    throw std::invalid_argument("sample: the scene's scalars have " + std::to_string(impl_->data.components) +
      " components; queries sample one");
  impl_->run(method, Output::Scalar, xyz, n, nullptr, values, nullptr);
}

void Scene::locateParametric(Method method, const double* xyz, std::size_t n, std::int64_t* cells, double* pcoords)
{
  impl_->run(method, Output::Parametric, xyz, n, cells, nullptr, pcoords);
}

MemoryReport Scene::memory(Method method, Output output)
{
  impl_->prepare(method, output);
  MethodImpl& impl = impl_->methodImpl(method);
  MemoryReport report;
  report.cells = impl_->data.cellCount();
  impl_->buffers.report(impl.needs(output), report);
  const std::uint64_t shared = report.finalBytes;
  for (const auto& [name, bytes] : impl.memory().live())
  {
    report.buffers[name] += bytes;
    report.finalBytes += bytes;
  }
  report.peakBytes = shared + impl.memory().peak();
  return report;
}

Specialisation Scene::specialisation(Method method, Output output)
{
  impl_->prepare(method, output); // what the face methods specialise to is known after their preprocess
  return impl_->specialisation(method, output);
}

const SceneStatistics& Scene::statistics() const
{
  return impl_->data.statistics;
}

const SceneStatistics& Scene::faceStatistics()
{
  impl_->faceSet();
  return impl_->data.statistics;
}

Device& Scene::device()
{
  return *impl_->device;
}

double Scene::lastKernelSeconds() const
{
  return impl_->lastKernelSeconds;
}

double Scene::lastGpuSeconds() const
{
  return impl_->lastGpuSeconds;
}

bool SceneTuning::lastQueriesOrdered(const Scene& scene)
{
  return scene.impl_->lastOrdered;
}

void Scene::setProgress(Progress progress)
{
  impl_->progress = std::move(progress);
}

} // namespace rqv
