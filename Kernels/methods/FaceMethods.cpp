// rep-faces, shared-faces and shared-bilinear-faces on the host: the triangles each method traces, the
// per-triangle cell records the kernels read (methods/rep_faces.glsl, methods/shared_faces.glsl), the
// per-group ray lengths, and the acceleration structure over the triangles.
#include "Kernels/AccelerationStructure.h"
#include "Kernels/BoxGrid.h"
#include "Kernels/FaceSharing.h"
#include "Kernels/Morton.h"
#include "Kernels/methods/Method.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>

namespace rqv
{

namespace
{

constexpr std::size_t kGroupSize = std::size_t(1) << RQV_GROUP_BITS;

// Both cells of a shared quad must cut it along the same diagonal, or the two copies of rep-faces would
// leave gaps and overlaps: the diagonal through the quad's smallest point id.
bool splitThroughFirst(const std::uint32_t q[4])
{
  return std::min(q[0], q[2]) < std::min(q[1], q[3]);
}

void appendQuadTriangles(const std::uint32_t q[4], std::vector<std::uint32_t>& triangles)
{
  if (splitThroughFirst(q))
    triangles.insert(triangles.end(), { q[0], q[1], q[2], q[0], q[2], q[3] });
  else
    triangles.insert(triangles.end(), { q[0], q[1], q[3], q[1], q[2], q[3] });
}

struct CellExtents
{
  std::vector<Box> boxes;
  std::vector<float> diameters;
  std::vector<float> centroids; // xyz per cell: the mean of its points
};

CellExtents cellExtents(const SceneData& data)
{
  CellExtents e;
  e.boxes = data.cellBoxes();
  e.diameters.resize(data.cellCount());
  e.centroids.assign(3 * data.cellCount(), 0.0f);
  for (std::size_t c = 0; c < data.cellCount(); ++c)
  {
    const std::uint32_t first = data.cellFirst(c), n = data.cellSize(c);
    for (std::uint32_t a = 0; a < n; ++a)
      for (int k = 0; k < 3; ++k)
        e.centroids[3 * c + k] += data.vertex(data.cellIndices[first + a])[k] / float(n);
    float longest = 0;
    for (std::uint32_t a = 0; a < n; ++a)
      for (std::uint32_t b = a + 1; b < n; ++b)
      {
        const float* p = data.vertex(data.cellIndices[first + a]);
        const float* q = data.vertex(data.cellIndices[first + b]);
        const float dx = p[0] - q[0], dy = p[1] - q[1], dz = p[2] - q[2];
        longest = std::max(longest, dx * dx + dy * dy + dz * dz);
      }
    // A little longer than the diameter, so float rounding never leaves the far face just out of reach.
    e.diameters[c] = std::sqrt(longest) * 1.0001f;
  }
  return e;
}

// Per BLAS group: the box of the cells behind its triangles and their largest diameter.
std::vector<gpu::FaceGroup> faceGroups(const CellExtents& extents, std::size_t triangleCount,
  const std::function<void(std::size_t triangle, std::int32_t cells[2])>& cellsOf)
{
  std::vector<gpu::FaceGroup> groups;
  const float inf = std::numeric_limits<float>::infinity();
  for (std::size_t first = 0; first < triangleCount; first += kGroupSize)
  {
    gpu::FaceGroup g{ { inf, inf, inf }, 0.0f, { -inf, -inf, -inf }, 0 };
    const std::size_t last = std::min(triangleCount, first + kGroupSize);
    for (std::size_t t = first; t < last; ++t)
    {
      std::int32_t cells[2];
      cellsOf(t, cells);
      for (std::int32_t c : cells)
      {
        if (c < 0)
          continue;
        const Box& b = extents.boxes[std::size_t(c)];
        for (int a = 0; a < 3; ++a)
        {
          g.lo[a] = std::min(g.lo[a], b.lo[a]);
          g.hi[a] = std::max(g.hi[a], b.hi[a]);
        }
        g.rayLength = std::max(g.rayLength, extents.diameters[std::size_t(c)]);
      }
    }
    groups.push_back(g);
  }
  return groups;
}

// What follows the face groups in their buffer (shaders/faces.glsl): the query frame (the mean of the cells'
// centroids, the half extents of the points' box) and the ray-length grid (header, then bins two to an
// entry): per bin, the mean of the centroids of the cells whose boxes overlap it and their largest diameter.
// About two cells a bin, at least 8 bins across each axis, at most 2^18 bins.
void appendQueryFrame(const SceneData& data, const CellExtents& extents, bool grid, std::vector<gpu::FaceGroup>& groups)
{
  const float inf = std::numeric_limits<float>::infinity();
  double mean[3] = { 0, 0, 0 };
  float lo[3] = { inf, inf, inf }, hi[3] = { -inf, -inf, -inf };
  for (std::size_t i = 0; i < data.pointCount(); ++i)
    for (int a = 0; a < 3; ++a)
    {
      lo[a] = std::min(lo[a], data.vertex(std::uint32_t(i))[a]);
      hi[a] = std::max(hi[a], data.vertex(std::uint32_t(i))[a]);
    }
  // The mean of the cells' centroids: a few far points of one long cell would drag the mean of the points
  // out of the mesh.
  for (std::size_t c = 0; c < extents.boxes.size(); ++c)
    for (int a = 0; a < 3; ++a)
      mean[a] += double(extents.centroids[3 * c + a]) / double(extents.boxes.size());
  groups.push_back({ { float(mean[0]), float(mean[1]), float(mean[2]) }, 0.0f,
    { 0.5f * (hi[0] - lo[0]), 0.5f * (hi[1] - lo[1]), 0.5f * (hi[2] - lo[2]) }, 0 });
  gpu::FaceGroup header{ { 0, 0, 0 }, 0.0f, { 0, 0, 0 }, 0 };
  if (!grid || extents.boxes.empty())
  {
    groups.push_back(header);
    return;
  }
  // Cubic bins, but at least 8 across each axis: a long, thin box (one long cell beside the rest) would
  // otherwise be cut only along its length, and every bin across it would reach the long cell.
  const BoxGrid frame = fitBoxGrid(extents.boxes, double(data.cellCount()) / 2, 8, double(1 << 18));
  // x, y, z: the sum (then mean) of the centroids; w: the largest diameter.
  std::vector<std::array<float, 4>> bins(frame.voxelCount(), { 0, 0, 0, 0 });
  std::vector<std::uint32_t> counts(bins.size(), 0);
  for (std::size_t c = 0; c < extents.boxes.size(); ++c)
    frame.forEachVoxelTouching(extents.boxes[c], [&](std::size_t b) {
      for (int a = 0; a < 3; ++a)
        bins[b][a] += extents.centroids[3 * c + a];
      bins[b][3] = std::max(bins[b][3], extents.diameters[c]);
      ++counts[b];
    });
  header = { { frame.lo[0], frame.lo[1], frame.lo[2] }, 0.0f,
    { float(frame.scale[0]), float(frame.scale[1]), float(frame.scale[2]) }, frame.packedResolution() };
  groups.push_back(header);
  const std::size_t first = groups.size();
  for (std::size_t b = 0; b < bins.size(); ++b)
    for (int a = 0; a < 3 && counts[b] > 0; ++a)
      bins[b][a] /= float(counts[b]);
  groups.resize(first + (bins.size() + 1) / 2, gpu::FaceGroup{});
  std::memcpy(static_cast<void*>(groups.data() + first), bins.data(), bins.size() * sizeof(bins[0]));
}

template <typename T>
Buffer uploadBuffer(Device& device, MemoryTracker* owner, const char* name, const std::vector<T>& values)
{
  Buffer b(device, name, std::max<std::size_t>(1, values.size()) * sizeof(T), VK_BUFFER_USAGE_STORAGE_BUFFER_BIT,
    MemoryUse::Device, owner);
  b.upload(values.data(), values.size() * sizeof(T));
  return b;
}

class FaceMethod final : public MethodImpl
{
public:
  FaceMethod(Method method, MethodContext& context)
    : MethodImpl(context)
    , method_(method)
  {
  }

  Method method() const override { return method_; }

  BufferNeeds needs(Output output) const override
  {
    const bool parametric = output == Output::Parametric ||
      (output == Output::Scalar && context_.data.association == ScalarAssociation::Points);
    BufferNeeds n;
    if (method_ == Method::RepFaces)
      n.vertices = n.cells = true; // the final point-in-cell test
    else
    {
      n.cells = parametric;
      n.vertices = parametric || patches_; // the patch test reads the quad's corners
    }
    n.scalars = output == Output::Scalar;
    return n;
  }

  void specialise(Specialisation& s) const override
  {
    s.finalTest = method_ == Method::RepFaces;
    s.bilinear = patches_;
  }

  void build() override
  {
    const SceneData& data = context_.data;
    report(0.0, "collecting faces");
    const CellExtents extents = cellExtents(data);
    std::vector<std::uint32_t> triangles;
    std::vector<std::int32_t> records;
    std::vector<gpu::BilinearQuad> quads;
    std::vector<gpu::FaceGroup> groups;
    if (method_ == Method::RepFaces)
    {
      // Triangles in (Morton-sorted) cell order: spatially coherent, and for uniform meshes the cell of a
      // triangle is its index over the triangles per cell.
      CellFace faces[6];
      const std::uint32_t perCell = data.cellStride == 4 ? 4 : data.cellStride == 5 ? 6 : data.cellStride == 6 ? 8 : 12;
      for (std::size_t c = 0; c < data.cellCount(); ++c)
      {
        const int count = inwardFaces(data, c, faces);
        // A cell of no volume has no faces; a uniform mesh still gives it its share of (degenerate, never
        // hit) triangles, so that a triangle's index names its cell.
        if (count == 0 && data.cellStride != 0)
          triangles.insert(triangles.end(), 3 * perCell, data.cellIndices[data.cellFirst(c)]);
        for (int f = 0; f < count; ++f)
        {
          const std::size_t before = triangles.size();
          if (faces[f].size == 3)
            triangles.insert(triangles.end(), faces[f].ids, faces[f].ids + 3);
          else
            appendQuadTriangles(faces[f].ids, triangles);
          if (data.cellStride == 0)
            records.insert(records.end(), (triangles.size() - before) / 3, std::int32_t(c));
        }
      }
      groups = faceGroups(extents, triangles.size() / 3, [&](std::size_t t, std::int32_t cells[2]) {
        cells[0] = data.cellStride ? std::int32_t(t / perCell) : records[t];
        cells[1] = -1;
      });
    }
    else
    {
      const FaceSet& set = context_.faces();
      const bool bilinear = method_ == Method::SharedBilinearFaces;
      // Faces in Morton order of their centres, for the BLAS builder.
      std::vector<float> centres(3 * set.faces.size());
      for (std::size_t f = 0; f < set.faces.size(); ++f)
        for (int a = 0; a < 3; ++a)
        {
          float sum = 0;
          for (int k = 0; k < set.faces[f].size; ++k)
            sum += data.vertex(set.faces[f].ids[k])[a];
          centres[3 * f + a] = sum / set.faces[f].size;
        }
      const std::vector<std::uint32_t> order = mortonOrder(centres);
      std::vector<std::int32_t> owners; // for the group boxes: the cells behind each triangle
      for (std::uint32_t index : order)
      {
        const SharedFace& face = set.faces[index];
        const std::size_t before = triangles.size();
        if (face.size == 3)
          triangles.insert(triangles.end(), face.ids, face.ids + 3);
        else if (!(bilinear && face.nonPlanar))
          appendQuadTriangles(face.ids, triangles);
        else
        {
          appendBoundingTetrahedron(face, std::int32_t(quads.size()), triangles, records);
          quads.push_back({ { face.ids[0], face.ids[1], face.ids[2], face.ids[3] }, { face.front, face.back } });
          owners.insert(owners.end(), { face.front, face.back, face.front, face.back, face.front, face.back,
                                        face.front, face.back });
          continue;
        }
        for (std::size_t t = before / 3; t < triangles.size() / 3; ++t)
        {
          records.insert(records.end(), { face.front, face.back });
          owners.insert(owners.end(), { face.front, face.back });
        }
      }
      patches_ = !quads.empty();
      groups = faceGroups(extents, triangles.size() / 3, [&](std::size_t t, std::int32_t cells[2]) {
        cells[0] = owners[2 * t];
        cells[1] = owners[2 * t + 1];
      });
    }
    triangleCount_ = triangles.size() / 3;
    report(0.4, "building the acceleration structure");
    {
      // Build input only: the kernels of these methods read point positions only for their own tests,
      // through the scene's shared point buffer; this copy is freed after the build.
      Buffer vertices(context_.device, "blas input points", data.vertices.size() * sizeof(float),
        VK_BUFFER_USAGE_ACCELERATION_STRUCTURE_BUILD_INPUT_READ_ONLY_BIT_KHR | VK_BUFFER_USAGE_STORAGE_BUFFER_BIT,
        MemoryUse::Device, &memory_);
      vertices.upload(data.vertices.data(), data.vertices.size() * sizeof(float));
      structure_ = AccelerationStructure::fromTriangles(
        context_.device, &memory_, vertices, static_cast<std::uint32_t>(data.pointCount()), triangles, context_.build.presplit);
    }
    triangles.clear();
    triangles.shrink_to_fit();
    if (!records.empty())
      faceCells_ = uploadBuffer(context_.device, &memory_, method_ == Method::RepFaces ? "triangle cells" : "triangle sides", records);
    if (!quads.empty())
      faceQuads_ = uploadBuffer(context_.device, &memory_, "bilinear quads", quads);
    groupCount_ = static_cast<std::uint32_t>(groups.size());
    appendQueryFrame(data, extents, context_.build.localRayLength, groups);
    faceGroups_ = uploadBuffer(context_.device, &memory_, "face groups", groups);
    report(1.0, "built");
  }

  void fill(gpu::QueryParams& params) const override
  {
    params.faceCells = faceCells_ ? faceCells_.address() : 0;
    params.faceQuads = faceQuads_ ? faceQuads_.address() : 0;
    params.faceGroups = faceGroups_.address();
    params.faceGroupCount = groupCount_;
    params.flags |= RQV_FLAG_RETRY;
  }

  VkAccelerationStructureKHR accelerationStructure() const override { return structure_.tlas(); }

  KernelShaders shaders(RayPath path) const override
  {
    const char* stem = method_ == Method::RepFaces ? "rep_faces"
      : method_ == Method::SharedFaces              ? "shared_faces"
                                                    : "shared_bilinear_faces";
    return rayTracedShaders(stem, path, false);
  }

  std::size_t triangleCount() const { return triangleCount_; }

private:
  // A non-planar quad becomes its bounding tetrahedron (the convex hull of its corners, which holds the
  // patch): its two triangulations lie on either side of the patch; each triangle faces away from the
  // patch and records the quad and its side, so a back-face hit says "inside the tetrahedron".
  void appendBoundingTetrahedron(const SharedFace& face, std::int32_t quad, std::vector<std::uint32_t>& triangles,
    std::vector<std::int32_t>& records) const;

  void report(double fraction, const char* stage) const
  {
    if (context_.progress)
      context_.progress(fraction, stage);
  }

  Method method_;
  bool patches_ = false;
  std::size_t triangleCount_ = 0;
  AccelerationStructure structure_;
  Buffer faceCells_, faceQuads_, faceGroups_;
  std::uint32_t groupCount_ = 0;
};

void FaceMethod::appendBoundingTetrahedron(const SharedFace& face, std::int32_t quad, std::vector<std::uint32_t>& triangles,
  std::vector<std::int32_t>& records) const
{
  const SceneData& data = context_.data;
  const std::uint32_t a = face.ids[0], b = face.ids[1], c = face.ids[2], d = face.ids[3];
  auto at = [&](std::uint32_t i) {
    const float* v = data.vertex(i);
    return std::array<double, 3>{ v[0], v[1], v[2] };
  };
  const auto pa = at(a), pb = at(b), pc = at(c), pd = at(d);
  // The patch normal at its centre points into the front cell (the quad is wound to face it).
  std::array<double, 3> ac, bd, n, offset;
  for (int k = 0; k < 3; ++k)
  {
    ac[k] = pc[k] - pa[k];
    bd[k] = pd[k] - pb[k];
    // (a + c)/2 - centre, with centre = (a + b + c + d)/4
    offset[k] = 0.25 * (pa[k] + pc[k] - pb[k] - pd[k]);
  }
  n = { ac[1] * bd[2] - ac[2] * bd[1], ac[2] * bd[0] - ac[0] * bd[2], ac[0] * bd[1] - ac[1] * bd[0] };
  const bool acOnFrontSide = offset[0] * n[0] + offset[1] * n[1] + offset[2] * n[2] > 0;
  // Counter-clockwise seen from the front cell (facing it), or the reverse.
  const std::uint32_t frontSide[2][3] = { { a, b, c }, { a, c, d } };
  const std::uint32_t frontSideOther[2][3] = { { a, b, d }, { b, c, d } };
  const auto& towardFront = acOnFrontSide ? frontSide : frontSideOther;
  const auto& towardBack = acOnFrontSide ? frontSideOther : frontSide;
  for (const auto& t : towardFront)
  {
    triangles.insert(triangles.end(), { t[0], t[1], t[2] });
    records.insert(records.end(), { -(quad + 2), 0 });
  }
  for (const auto& t : towardBack)
  {
    triangles.insert(triangles.end(), { t[0], t[2], t[1] });
    records.insert(records.end(), { -(quad + 2), 1 });
  }
}

} // namespace

std::unique_ptr<MethodImpl> createFaceMethod(Method method, MethodContext& context)
{
  return std::make_unique<FaceMethod>(method, context);
}

} // namespace rqv
