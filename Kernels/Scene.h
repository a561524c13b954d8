// The kernel library's public API: a mesh prepared on a device, and point queries against it by any of
// the paper's five methods. Preparation (sorting, faces, BVHs, acceleration structures) happens once per
// method and stays until the scene is destroyed or its scalars change.
#pragma once

#include "Kernels/Device.h"
#include "Kernels/Mesh.h"

#include <array>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace rqv
{

enum class Method
{
  Bvh,                // software BVH traversal (the paper's cuda-bvh)
  RtBvh,              // acceleration structure over cell boxes, point-in-cell test per candidate
  RepFaces,           // replicated inward faces, back-face culling, one final test
  SharedFaces,        // unique faces with the cells in front and behind
  SharedBilinearFaces // as shared-faces; non-planar quads as bounding tetrahedra + one patch test
};
constexpr std::array<Method, 5> kAllMethods = { Method::Bvh, Method::RtBvh, Method::RepFaces, Method::SharedFaces,
  Method::SharedBilinearFaces };
const char* methodName(Method method);
// Accepts the names above ("bvh", "rt-bvh", ...); throws std::invalid_argument listing them otherwise.
Method parseMethod(const std::string& name);

enum class Output
{
  CellId,    // cell id, -1 outside
  Scalar,    // interpolated per-point or per-cell scalar, -inf outside
  Parametric // cell id and VTK parametric coordinates (the probe filter interpolates every array)
};

// What a kernel was specialised to: the scene's contents, so it carries nothing the scene does not need.
struct Specialisation
{
  bool tetra = false, pyramid = false, wedge = false, hexahedron = false;
  std::uint32_t cellStride = 0; // points per cell when all cells have the same count, else 0 (offsets)
  Output output = Output::CellId;
  bool cellScalars = false; // scalar output reads per-cell values: no interpolation
  bool bilinear = false;    // bounding tetrahedra and the bilinear-patch test
  bool finalTest = true;    // face methods: final point-in-cell test
  std::uint32_t bvhWidth = 2; // bvh: its tree read as pairs (2) or as quantized nodes of four (4)
  bool tetCorners = false;    // bvh, rt-bvh: the tets' corners in cell order (BuildOptions::tetCorners)
  std::uint32_t components = 1; // the marcher: components per scalar tuple
  bool newton() const { return pyramid || wedge || hexahedron; }
  std::string describe() const;
};

struct MemoryReport
{
  std::uint64_t finalBytes = 0; // device memory the method's queries read, after preparation
  std::uint64_t peakBytes = 0;  // the high-water mark while preparing it
  std::map<std::string, std::uint64_t> buffers; // final bytes by buffer name
  std::size_t cells = 0;
  double bytesPerCell() const { return cells ? double(finalBytes) / double(cells) : 0.0; }
  std::string describe() const;
};

struct SceneStatistics
{
  std::size_t cells = 0, points = 0;
  std::array<std::size_t, 4> cellsByType{}; // tetra, pyramid, wedge, hexahedron
  double longestEdge = 0;                   // world units
  double origin[3] = { 0, 0, 0 };           // the recentring shift (bounding-box centre)
  // Known once a face method has shared the faces:
  std::size_t boundaryFaces = 0, interiorFaces = 0, nonPlanarQuads = 0;
  double worstQuadWarp = 0; // distance between a quad's diagonals over their length, the worst quad
  // Also known once the faces are shared (STABILITY.md; FaceSharing.h says more): boundary faces of
  // non-conforming interfaces made shared faces, those that could not be, and the smallest |volume| /
  // longest edge^3 of a cell with faces (below about 1e-7 the face methods cannot tell its faces apart).
  std::size_t stitchedFaces = 0, unresolvedInterfaceFaces = 0;
  double thinnestCell = 0;
  // Known once the ray marcher has built the boundary shell (0 and 0: a closed 2-manifold):
  std::size_t boundaryShellOpenEdges = 0, boundaryShellNonManifoldFaces = 0;
};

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
  // scratch memory (lavapipe's builder needs it). Off: one BLAS for everything (the peak it saves; on an
  // H100 rt-bvh's random queries 1.16x faster without it, BENCHMARKS.md "A fifth run").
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
  // bytes for two binary levels; the paper's cuda-bvh reads a four-wide quantized tree). Same answers.
  // On lavapipe 4 is faster (1.05 to 1.24x uniform, up to 1.13x random on 1 M tets and the mixed mesh)
  // and 28 % smaller; on an H100 2 is 1.35x faster (BENCHMARKS.md, "An eighth run", "The wide tree on
  // lavapipe"). Where the wide tree cannot name its leaves (2^28 cells or more, leaves of more than 8),
  // bvh builds pairs.
  unsigned bvhWidth = 4;
  // bvh and rt-bvh on a mesh of tets only: each tet's four corners copied in cell order (48 bytes a tet),
  // so that a candidate's test reads them in three 16-byte loads, instead of its point ids and then four points
  // gathered from all over the mesh. The same floats, the same test, the same answers; cell-id queries
  // then read neither the point ids nor the points. Off: the shared points (less memory).
  bool tetCorners = false;

  // A GPU's: no pre-splitting, leaves of 2 cells (on an H100 1.27x bvh's uniform and 1.18x its random
  // queries against 4; BENCHMARKS.md "A fifth run"), bvh's tree as pairs. A CPU's: the members' defaults.
  static BuildOptions forDevice(const Device& device);
};

// One frame of the volume ray marcher. Rays leave `eye` through the pixel centres (perspective), or go
// along viewDirection from them (parallel); pixel (x, y) is pixel00 + x pixelDx + y pixelDy, rows bottom-up.
struct RenderRequest
{
  std::uint32_t width = 0, height = 0;
  double eye[3] = { 0, 0, 0 };
  double pixel00[3] = { 0, 0, 0 };
  double pixelDx[3] = { 0, 0, 0 };
  double pixelDy[3] = { 0, 0, 0 };
  bool parallel = false;
  double viewDirection[3] = { 0, 0, -1 };
  // Per pixel, the distance along the unit ray to the opaque geometry in front of the volume (VTK's
  // depth buffer); null for none.
  const float* maxDistance = nullptr;
  double sampleDistance = 0; // world units, > 0
  // RGBA per entry over [scalarMin, scalarMax], linearly interpolated, clamped beyond; alpha is the
  // attenuation per world unit (VTK's scalar opacity over its unit distance): a stretch of length L at
  // attenuation tau has opacity 1 - exp(-tau L). At least two entries. Scalars of several components
  // (Scene::setScalars) take one table per component, one after the other, each as long and over its own
  // range: VTK's independent components, whose colours and attenuations are mixed at each point as VTK's
  // unstructured ray integrators mix them (the attenuations add, the colours are weighted by them).
  std::vector<float> transfer;
  double scalarMin[4] = { 0, 0, 0, 0 }, scalarMax[4] = { 1, 1, 1, 1 };
  // VTK's dependent components (IndependentComponentsOff): the scalars' two or four components are gray
  // and alpha, or RGBA, themselves, alpha over dependentUnitDistance the attenuation; `transfer` unused.
  bool dependent = false;
  double dependentUnitDistance = 1;
  // vtkVolumeMapper's blend modes (RQV_BLEND_*, shared.h): compositing (the default); the field's maximum
  // or minimum along the ray, in its colour and opacity (opacityUnitDistance turns the table's attenuation
  // back into the opacity); the average of the opacity-weighted field normalised over normalRange, where
  // it lies in averageRange; their sum per sample distance. The last two are gray and opaque, as VTK's.
  std::uint32_t blendMode = 0;
  double opacityUnitDistance = 1;
  double normalRange[2] = { 0, 1 };
  double averageRange[2] = { -1e300, 1e300 };
  // Clipping planes (at most 12: VTK's mappers take 6, and a cropping box is 6 more): a point p is kept where
  // dot(plane[0..2], p) + plane[3] >= 0, in world coordinates.
  std::vector<std::array<double, 4>> clipPlanes;
  // Shading by the field's gradient (compositing only), VTK's headlight model: the direction towards the
  // light and its colours; the material's ambient, diffuse and specular coefficients and specular power.
  bool shade = false;
  double lightDirection[3] = { 0, 0, 1 };
  double lightDiffuse[3] = { 1, 1, 1 }, lightSpecular[3] = { 1, 1, 1 };
  double ambient = 0.1, diffuse = 0.7, specular = 0.2, specularPower = 10;
  // Gradient opacity (compositing only): the attenuation times this function of the gradient's magnitude
  // times gradientLength, at most a quarter of normalRange's span (VTK's image mappers' argument, in
  // scalar units, with a voxel's spacing for the length; here the mesh's mean cell size), a table over
  // [gradientRange[0], [1]]. Empty: none.
  std::vector<float> gradientOpacity;
  double gradientRange[2] = { 0, 1 };
  double gradientLength = 1;
  // Walk from cell to neighbour and enter by the boundary shell (the default), or locate every sample
  // from scratch (the paper's marcher): the same image either way.
  bool coherent = true;
  // 0 (the default): the samples' phase is fixed, and the image has no noise; another value jitters each
  // pixel's samples with that seed (the image barely changes: stretches are integrated between samples).
  std::uint32_t seed = 0;
  // Skip the point query of a sample whose voxel of the occupancy grid touches no cell (the default):
  // the same image. Off: every sample outside the mesh costs a point query (to measure what it saves).
  bool occupancy = true;
  // On a CPU device, tets read one 64-byte record each (inverse edge matrix and scalars, built once per
  // scene and scalars) where a ray enters them, not their vertices and scalars (the default; a GPU always
  // reads the vertices). Off: to measure it.
  bool tetRecords = true;
  // bvh: a sample's point query starts at the deepest node of the tree that holds every cell touching
  // its voxel of the occupancy grid, not at the root (the default; the same image). Off: to measure it.
  bool bvhStarts = true;
  // Adaptive sampling, coarse to fine: rays through the corners of blocks of adaptiveBlock pixels (rounded
  // down to a power of two, at most an eighth of the image's shorter side) first; a block whose four corner colours differ by at most adaptiveTolerance
  // (any premultiplied channel, in [0, 1]) is interpolated, any other split in four, down to single
  // pixels. 1 (the default): every pixel traced. lastRenderRays() tells how many were traced.
  std::uint32_t adaptiveBlock = 1;
  double adaptiveTolerance = 0.02;
};

// The side of adaptive sampling's coarsest blocks for `request` (its adaptiveBlock rounded down to a power
// of two, at most an eighth of the image's shorter side): its rays go through the multiples of it.
std::uint32_t adaptiveLatticeStep(const RenderRequest& request);

class Scene
{
public:
  // Validates the mesh (InvalidMesh on bad input) and keeps a device-ready copy, sorted along a Morton
  // curve and recentred on the bounding-box centre in double before the conversion to float.
  Scene(std::shared_ptr<Device> device, const Mesh& mesh, const BuildOptions& build);
  // With BuildOptions::forDevice(*device).
  Scene(std::shared_ptr<Device> device, const Mesh& mesh);
  ~Scene();
  Scene(const Scene&) = delete;
  Scene& operator=(const Scene&) = delete;

  // Replaces the scalars (same association rules as Mesh::scalars); structures are kept. `components`
  // (1 to 4) values a point or cell, interleaved: the marcher renders them (RenderRequest::components);
  // the queries' sample() takes one.
  void setScalars(std::vector<float> scalars, ScalarAssociation association, std::uint32_t components = 1);

  // Builds what `method` needs for `output`; queries call it implicitly. Unsupported if the device lacks
  // what the method needs.
  void prepare(Method method, Output output);

  // xyz holds n world-space points (double); results are per point, with the mesh's own cell ids.
  void locate(Method method, const double* xyz, std::size_t n, std::int64_t* cells);
  void sample(Method method, const double* xyz, std::size_t n, float* values);
  void locateParametric(Method method, const double* xyz, std::size_t n, std::int64_t* cells, double* pcoords);

  void setQueryOptions(const QueryOptions& options);
  // Kernels specialised to nothing (every cell type, offsets, interpolation): to measure what the
  // specialisation buys. Off by default.
  void setGenericKernels(bool generic);
  const QueryOptions& queryOptions() const;

  // Renders one frame into `rgba` (width * height premultiplied RGBA8, rows bottom-up). The scene needs
  // scalars. lastKernelSeconds() then holds the marcher's time.
  void render(Method method, const RenderRequest& request, std::uint32_t* rgba);
  // Rays the last frame traced: width * height, or fewer with adaptive sampling.
  std::size_t lastRenderRays() const;
  // Device memory of the marcher's own structures (walk table, boundary shell, frame buffers).
  MemoryReport renderMemory();

  // Shares the faces (the face methods' preprocess) if no face method has yet, and returns the statistics
  // with what that found. Throws InvalidMesh where a face bounds more than two cells.
  const SceneStatistics& faceStatistics();

  MemoryReport memory(Method method, Output output);
  Specialisation specialisation(Method method, Output output);
  const SceneStatistics& statistics() const;
  Device& device();
  // Seconds spent in query kernels by the last locate/sample call: the host's wall time around each
  // submission (recording, submission, device work and the wait; no transfers).
  double lastKernelSeconds() const;
  // The same kernels' time on the device itself (its timestamps: without recording, submission and the
  // host's wake-up), or -1 where the device has no timestamps.
  double lastGpuSeconds() const;
  // Whether the last locate/sample call put (some of) its points in the query order first
  // (QueryOptions::spatialOrder): not for small batches, nor for points already in a spatial order.
  bool lastQueriesOrdered() const;

  // Called with a fraction in [0, 1] and a stage name during long preparation steps.
  using Progress = std::function<void(double fraction, const char* stage)>;
  void setProgress(Progress progress);

  struct Impl;

private:
  std::unique_ptr<Impl> impl_;
};

} // namespace rqv
