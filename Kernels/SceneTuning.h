// The kernel library's measuring options: what the benchmarks and tests vary to measure what the
// defaults buy, or to check that the answers do not depend on them. Internal: product code (Mapper/,
// Plugin/) takes each scene's device defaults and never includes this header.
#pragma once

#include "Kernels/Scene.h"

#include <cstdlib>
#include <cstring>
#include <string>

namespace rqv
{

// How face methods cast their rays; the defaults are what users get. The others exist to measure what
// the defaults buy (STABILITY.md: false answers of grazing rays with and without the second ray).
struct QueryOptions
{
  enum class Direction
  {
    Random,   // a random direction per query (the paper's choice for its ray marcher)
    Diagonal, // (1, 1, 1) for every query (the paper's point queries)
    AxisX,
    AxisY,
    AxisZ
  };
  Direction direction = Direction::Random;
  // When a ray finds no face (or rep-faces' test fails): a second ray the opposite way, a third towards
  // the mesh's centre.
  bool secondRay = true;
  // Batches of at least QueryOrder::minimumBatch points are binned along a Morton curve on the device
  // first (Kernels/QueryOrder.h), so that neighbouring invocations locate neighbouring points; the
  // results are the same either way. Auto: unless the points already run through space; Always: every
  // such batch (to measure what the order does to those); Off: the points run in the order given.
  enum class SpatialOrder
  {
    Off,
    Auto,
    Always
  };
  SpatialOrder spatialOrder = SpatialOrder::Auto;
  // A measuring option, not for answers: the query kernel stops after one stage of its work, to tell
  // where a query's time goes (rqv-bench-kernels --stages). ReadPoint: every method reads its point and
  // returns -1. bvh only: Start also looks up its start pair (cell 0 where there is one, -1 where none);
  // Boxes also traverses the tree without cell tests, to the first leaf whose box holds the point (that
  // leaf's first cell). Cell-id queries only; anything else is refused (std::invalid_argument).
  enum class Stage
  {
    Full,
    ReadPoint,
    Start,
    Boxes
  };
  Stage stage = Stage::Full;
  // Invocations per workgroup of the compute query kernels (a measuring option: rqv-bench-kernels
  // --workgroup); a power of two from 32 to 1024. The ray-tracing pipeline path has no workgroups.
  unsigned workgroupSize = 64;
  // A measuring option (rqv-bench-kernels --launches): each submission runs a batch's queries (the query
  // order's passes too) this many times back to back, and its time divided by it is the batch's. A GPU's
  // power management keeps a low clock while the device idles between submissions, as it does while the
  // host converts each batch; back-to-back launches show the rate of a device kept busy. 1 to 1000; the
  // answers are the same.
  unsigned launches = 1;
};

// How preparation builds acceleration structures. The members' defaults are a CPU device's (lavapipe);
// forDevice() gives a device's own, which Scene(device, mesh) uses.
struct BuildOptions
{
  // The paper's pre-splitting: one BLAS per 2^20 primitives under one TLAS, which bounds the build's
  // scratch memory (lavapipe's builder needs it). Off: one BLAS for everything (a GPU's default: faster
  // there, BENCHMARKS.md).
  bool presplit = true;
  // Face methods: bound each ray by the cells near its origin (a grid of largest diameters), not by the
  // largest cell of its BLAS group: one long cell would otherwise lengthen every ray (STABILITY.md).
  // Off: the per-group bound alone (to measure what the grid saves).
  bool localRayLength = true;
  // bvh: cells a leaf holds at most (fewer: more traversal steps; more: more point-in-cell tests).
  unsigned bvhLeafSize = 4;
  // bvh: a grid over the mesh (about 4 cells a voxel, 1 byte a cell) names for each voxel the deepest pair
  // of the tree holding every cell that touches it, where point queries start (Bvh.h buildBvhStartGrid).
  // Off: every query starts at the root (to measure what the grid saves).
  bool bvhStartGrid = true;
  // bvh: the start grid's fineness, cells a voxel (4 bytes a voxel): finer voxels touch fewer cells, whose
  // deepest common pair lies deeper.
  double bvhStartGridCells = 4;
  // bvh: the tree as the kernel reads it. 2: pairs of children with float boxes (64 bytes a binary node);
  // 4: the same tree collapsed into nodes of four children with boxes quantized to a byte per bound (64
  // bytes for two binary levels; the paper's cuda-bvh reads a four-wide quantized tree). Same answers;
  // 4 is a CPU device's default (faster and smaller there), 2 a GPU's (faster there). Where the wide tree
  // cannot name its leaves (2^28 cells or more, leaves of more than 8), bvh builds pairs.
  unsigned bvhWidth = 4;
  // bvh and rt-bvh on a mesh of tets only: each tet's four corners copied in cell order (48 bytes a tet),
  // so that a candidate's test reads them in three 16-byte loads, instead of its point ids and then four points
  // gathered from all over the mesh. The same floats, the same test, the same answers; cell-id queries
  // then read neither the point ids nor the points. Off: the shared points (less memory).
  bool tetCorners = false;

  // A GPU's: no pre-splitting, leaves of 2 cells, bvh's tree as pairs (each measured faster there,
  // BENCHMARKS.md). A CPU's: the members' defaults.
  static BuildOptions forDevice(const Device& device);
};

// The marcher's optional structures, each on by default (the same image either way): off, to measure
// what each saves.
struct RenderTuning
{
  // Skip the point query of a sample whose voxel of the occupancy grid touches no cell.
  bool occupancy = true;
  // On a CPU device, tets read one 64-byte record each (inverse edge matrix and scalars, built once per
  // scene and scalars) where a ray enters them, not their vertices and scalars (a GPU always reads the
  // vertices).
  bool tetRecords = true;
  // bvh: a sample's point query starts at the deepest node of the tree that holds every cell touching
  // its voxel of the occupancy grid, not at the root.
  bool bvhStarts = true;
};

// Diagnostics a measuring run asks for: they apply to the devices and scenes made after they are set.
struct Diagnostics
{
  // Each kernel's compiler statistics (registers, spills: what the driver reports) on stderr, a line per
  // executable, where the device offers VK_KHR_pipeline_executable_properties.
  bool pipelineStatistics = false;
  // With them, the driver's internal representations of each kernel (its intermediate and machine code,
  // where it offers them), a file each in this folder: what a kernel's loop compiled to.
  std::string pipelineIrFolder;
  // Timed submissions print the milliseconds between their passes (Device::mark), to tell them apart.
  bool gpuMarks = false;
  // The query buffers staged even where they are mapped (lavapipe): a discrete GPU's path on the CPU.
  bool stagedIo = false;

  static Diagnostics& current();
  // As the test and benchmark tools take them from the environment: RQV_PIPELINE_STATISTICS,
  // RQV_PIPELINE_IR (a folder), RQV_GPU_MARKS, RQV_STAGED_IO=1.
  static void takeFromEnvironment()
  {
    auto set = [](const char* name) {
      const char* v = std::getenv(name);
      return v && *v;
    };
    Diagnostics& d = current();
    d.pipelineStatistics = set("RQV_PIPELINE_STATISTICS");
    d.pipelineIrFolder = set("RQV_PIPELINE_IR") ? std::getenv("RQV_PIPELINE_IR") : "";
    d.gpuMarks = std::getenv("RQV_GPU_MARKS") != nullptr;
    d.stagedIo = set("RQV_STAGED_IO") && std::strcmp(std::getenv("RQV_STAGED_IO"), "1") == 0;
  }
};

// A scene's measuring options, set and read.
struct SceneTuning
{
  static void setQueryOptions(Scene& scene, const QueryOptions& options);
  static const QueryOptions& queryOptions(const Scene& scene);
  // Kernels specialised to nothing (every cell type, offsets, interpolation): to measure what the
  // specialisation buys. Off by default.
  static void setGenericKernels(Scene& scene, bool generic);
  static void setRenderTuning(Scene& scene, const RenderTuning& tuning);
  // Whether the last locate/sample call put (some of) its points in the query order first
  // (QueryOptions::spatialOrder): not for small batches, nor for points already in a spatial order.
  static bool lastQueriesOrdered(const Scene& scene);
};

} // namespace rqv
