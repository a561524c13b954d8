#include "KernelTestSupport.h"

#include "Kernels/FaceSharing.h"
#include "Kernels/SceneTuning.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <random>

namespace rqv::testing
{

namespace
{

std::map<RayPath, std::shared_ptr<Device>>& testDevices()
{
  static std::map<RayPath, std::shared_ptr<Device>> devices;
  return devices;
}

// The devices go when the tests end, not among the static destructors at exit: by then a GPU driver may
// have torn down its own state (TestMethods ended in a segmentation fault on NVIDIA's driver after its last
// test; lavapipe does not mind).
class ReleaseTestDevices : public ::testing::Environment
{
public:
  void TearDown() override { testDevices().clear(); }
};
// The diagnostics a test run asks for in the environment (RQV_STAGED_IO: TestScene.staged_io), before any
// device or scene is made.
const bool diagnosticsTaken = (Diagnostics::takeFromEnvironment(), true);

const ::testing::Environment* const releaseTestDevices = ::testing::AddGlobalTestEnvironment(new ReleaseTestDevices);

} // namespace

std::shared_ptr<Device> deviceFor(RayPath path)
{
  auto& device = testDevices()[path];
  if (!device)
  {
    DeviceOptions options = DeviceOptions::fromEnvironment();
    options.forcePath = path;
    device = std::make_shared<Device>(options);
  }
  return device;
}

std::shared_ptr<Device> rayTracingDevice()
{
  // The ray-query path where the device has it (lavapipe does), else the ray-tracing pipeline (NVIDIA's
  // driver on an H100 offers no ray queries): what the library itself would choose.
  try
  {
    return deviceFor(RayPath::RayQuery);
  }
  catch (const Unsupported&)
  {
    return deviceFor(RayPath::Pipeline);
  }
}

std::shared_ptr<Device> deviceIfAvailable(RayPath path, std::string* why)
{
  try
  {
    return deviceFor(path);
  }
  catch (const Unsupported& e)
  {
    if (DeviceOptions::fromEnvironment().kind == DeviceOptions::Kind::Cpu)
      ADD_FAILURE() << "lavapipe must have both dispatch paths: " << e.what();
    if (why)
      *why = e.what();
    return nullptr;
  }
}

const std::vector<RayPath>& rayPaths()
{
  static const std::vector<RayPath> paths = { RayPath::RayQuery, RayPath::Pipeline };
  return paths;
}

const std::vector<MeshCase>& meshCases()
{
  namespace p = procedural;
  static const std::vector<MeshCase> cases = {
    { "tetra", [] { return p::singleCell(CellType::Tetra); } },
    { "pyramid", [] { return p::singleCell(CellType::Pyramid); } },
    { "wedge", [] { return p::singleCell(CellType::Wedge); } },
    { "hexahedron", [] { return p::singleCell(CellType::Hexahedron); } },
    { "jittered_tets", [] { return p::tetGrid(6, 0.2, 7); } },
    { "mixed", [] { return p::mixedMesh(6); } },
    { "twisted_hexes", [] { return p::hexGrid(5, 5, 5, 0.8, 0.1, 3); } },
    { "uneven_wedges", [] { return p::wedgeLayers(5, 4, 0.8, 5); } },
  };
  return cases;
}

namespace
{

bool clearlyOutside(const reference::ReferenceLocator& locator, const double p[3], double delta)
{
  if (locator.locate(p).cell >= 0)
    return false;
  for (int axis = 0; axis < 3; ++axis)
    for (double sign : { -1.0, 1.0 })
    {
      double q[3] = { p[0], p[1], p[2] };
      q[axis] += sign * delta;
      if (locator.locate(q).cell >= 0)
        return false;
    }
  return true;
}

} // namespace

Queries makeQueries(const Mesh& mesh, std::size_t insideCount, std::size_t outsideCount, unsigned seed)
{
  Queries q;
  const reference::ReferenceLocator locator(mesh);
  q.inside = procedural::pointsInCells(mesh, insideCount, 1e-4, seed, &q.insideCells);
  for (std::size_t i = 0; i < insideCount; ++i)
  {
    reference::CellLocation where;
    reference::evaluatePosition(mesh, std::size_t(q.insideCells[i]), &q.inside[3 * i], where);
    q.insideValues.push_back(mesh.association == ScalarAssociation::None ? 0.0 : locator.interpolate(where));
  }

  double edge = 0;
  for (std::size_t c = 0; c < mesh.cellCount(); ++c)
    edge = std::max(edge, reference::longestEdge(mesh, c));
  const std::vector<double> candidates =
    procedural::randomPointsInBox(meshBounds(mesh), 4 * outsideCount, seed + 1, 0.15);
  for (std::size_t i = 0; i < candidates.size() / 3 && q.outside.size() < 3 * outsideCount; ++i)
    if (clearlyOutside(locator, &candidates[3 * i], 1e-3 * edge))
      q.outside.insert(q.outside.end(), &candidates[3 * i], &candidates[3 * i] + 3);

  // Interior faces, matched by sorted point ids; the centre is the mean of the face's points, which lies
  // on the face even for a non-planar quad (the bilinear patch at u = v = 1/2).
  std::map<std::array<std::int64_t, 4>, std::array<std::int64_t, 2>> faces;
  for (std::size_t c = 0; c < mesh.cellCount(); ++c)
  {
    const reference::FaceTable& table = reference::faceTable(mesh.cellType(c));
    for (int f = 0; f < table.faceCount; ++f)
    {
      std::array<std::int64_t, 4> key{ -1, -1, -1, -1 };
      for (int k = 0; k < table.faceSize[f]; ++k)
        key[k] = mesh.cellPoints(c)[table.vertex[f][k]];
      std::sort(key.begin(), key.begin() + table.faceSize[f]);
      auto [it, inserted] = faces.try_emplace(key, std::array<std::int64_t, 2>{ std::int64_t(c), -1 });
      if (!inserted)
        it->second[1] = std::int64_t(c);
    }
  }
  for (const auto& [key, cells] : faces)
  {
    if (cells[1] < 0)
      continue;
    double centre[3] = { 0, 0, 0 };
    const int n = key[3] < 0 ? 3 : 4;
    for (int k = 0; k < n; ++k)
      for (int a = 0; a < 3; ++a)
        centre[a] += mesh.points[3 * key[k] + a] / n;
    q.onFaces.insert(q.onFaces.end(), centre, centre + 3);
    q.faceCells.push_back(cells);
  }
  return q;
}

namespace
{

struct Quad
{
  std::array<std::array<double, 3>, 4> corner;
  double lo[3], hi[3], size;
};

std::vector<Quad> nonPlanarQuads(const Mesh& mesh)
{
  std::map<std::array<std::int64_t, 4>, Quad> quads;
  for (std::size_t c = 0; c < mesh.cellCount(); ++c)
  {
    const reference::FaceTable& table = reference::faceTable(mesh.cellType(c));
    for (int f = 0; f < table.faceCount; ++f)
    {
      if (table.faceSize[f] != 4)
        continue;
      float v[4][3];
      Quad q{};
      std::array<std::int64_t, 4> key;
      for (int k = 0; k < 4; ++k)
      {
        key[k] = mesh.cellPoints(c)[table.vertex[f][k]];
        for (int a = 0; a < 3; ++a)
        {
          q.corner[k][a] = mesh.points[3 * key[k] + a];
          v[k][a] = static_cast<float>(q.corner[k][a]);
        }
      }
      if (quadWarp(v[0], v[1], v[2], v[3]) <= kPlanarTolerance)
        continue;
      for (int a = 0; a < 3; ++a)
      {
        q.lo[a] = q.hi[a] = q.corner[0][a];
        for (int k = 1; k < 4; ++k)
        {
          q.lo[a] = std::min(q.lo[a], q.corner[k][a]);
          q.hi[a] = std::max(q.hi[a], q.corner[k][a]);
        }
      }
      q.size = 0;
      for (int a = 0; a < 3; ++a)
        q.size = std::max(q.size, q.hi[a] - q.lo[a]);
      std::sort(key.begin(), key.end());
      quads.emplace(key, q);
    }
  }
  std::vector<Quad> list;
  for (auto& [key, q] : quads)
    list.push_back(q);
  return list;
}

double orient(const std::array<double, 3>& a, const std::array<double, 3>& b, const std::array<double, 3>& c,
  const double* p)
{
  const double u[3] = { a[0] - p[0], a[1] - p[1], a[2] - p[2] };
  const double v[3] = { b[0] - p[0], b[1] - p[1], b[2] - p[2] };
  const double w[3] = { c[0] - p[0], c[1] - p[1], c[2] - p[2] };
  return u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0]) + u[2] * (v[0] * w[1] - v[1] * w[0]);
}

bool inHull(const Quad& q, const double* p, double grow)
{
  const double slack = grow * q.size;
  for (int a = 0; a < 3; ++a)
    if (p[a] < q.lo[a] - slack || p[a] > q.hi[a] + slack)
      return false;
  // The tetrahedron (q0, q1, q2, q3): p inside when the four sub-volumes share the sign of the whole,
  // each allowed `slack` times the face's size past its face.
  const auto& c = q.corner;
  const double whole = orient(c[1], c[2], c[3], c[0].data());
  const double sign = whole >= 0 ? 1.0 : -1.0;
  const double parts[4] = { orient(c[1], c[2], c[3], p), -orient(c[0], c[2], c[3], p), orient(c[0], c[1], c[3], p),
    -orient(c[0], c[1], c[2], p) };
  const double tolerance = slack * q.size * q.size;
  for (double part : parts)
    if (sign * part < -tolerance)
      return false;
  return true;
}

} // namespace

std::vector<bool> inBoundingTetrahedra(const Mesh& mesh, const std::vector<double>& points, double grow)
{
  const std::vector<Quad> quads = nonPlanarQuads(mesh);
  std::vector<bool> inside(points.size() / 3, false);
  for (std::size_t i = 0; i < inside.size(); ++i)
    for (const Quad& q : quads)
      if (inHull(q, &points[3 * i], grow))
      {
        inside[i] = true;
        break;
      }
  return inside;
}

std::size_t nonPlanarQuadCount(const Mesh& mesh)
{
  return nonPlanarQuads(mesh).size();
}

} // namespace rqv::testing
