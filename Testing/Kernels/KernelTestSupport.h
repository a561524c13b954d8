// Shared by the kernel tests: devices for each dispatch path, the procedural test meshes, and query
// points with their expected answers from the double-precision CPU reference.
#pragma once

#include "Data/Procedural/ProceduralMeshes.h"
#include "Kernels/Scene.h"
#include "Kernels/reference/CpuReference.h"

#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace rqv::testing
{

// One device per dispatch path, made once. RQV_DEVICE picks the device as for users (lavapipe by
// default), so the same suite runs on a GPU.
std::shared_ptr<Device> deviceFor(RayPath path);
std::shared_ptr<Device> rayTracingDevice(); // the ray-query path if the device has it, else the pipeline
// The device for `path`, or null where it lacks that path (`why` gets the reason): a GPU may (NVIDIA's
// driver on an H100 has no ray queries); lavapipe has both, so there it is a test failure too.
std::shared_ptr<Device> deviceIfAvailable(RayPath path, std::string* why = nullptr);
const std::vector<RayPath>& rayPaths(); // the paths to test: both on lavapipe

struct MeshCase
{
  std::string name;
  std::function<Mesh()> make;
};
const std::vector<MeshCase>& meshCases();

struct Queries
{
  std::vector<double> inside;                // well inside a cell (margin >= 1e-4)
  std::vector<std::int64_t> insideCells;
  std::vector<double> insideValues;          // reference interpolation in double
  std::vector<double> outside;               // clearly outside the mesh
  std::vector<double> onFaces;               // centres of interior faces
  std::vector<std::array<std::int64_t, 2>> faceCells; // the two cells sharing each
};
Queries makeQueries(const Mesh& mesh, std::size_t insideCount, std::size_t outsideCount, unsigned seed);

// For each point: whether it lies in the bounding tetrahedron (the convex hull) of a non-planar quad of the
// mesh (warp above the kernels' planar tolerance), grown by `grow` times the quad's size. There the
// paper's triangle approximation of rep-faces and shared-faces may err; nowhere else.
std::vector<bool> inBoundingTetrahedra(const Mesh& mesh, const std::vector<double>& points, double grow = 1e-4);
std::size_t nonPlanarQuadCount(const Mesh& mesh);

} // namespace rqv::testing
