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

// The measuring options (query directions and orders, kernel stages, tree layouts, acceleration-structure
// builds): Kernels/SceneTuning.h, for the benchmarks and tests. A scene built without them takes its
// device's defaults.
struct QueryOptions;
struct BuildOptions;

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
  // The box whose entry anchors each ray's samples, in world coordinates (lo, hi per axis; unset: the
  // mesh's own): a process rendering its piece of a larger mesh passes the whole mesh's, so that it
  // samples where the whole mesh's render does and the processes' images blend into that image.
  bool latticeBoxSet = false;
  double latticeBox[6] = { 0, 0, 0, 0, 0, 0 };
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
  Scene(std::shared_ptr<Device> device, const Mesh& mesh);
  // With measuring options (SceneTuning.h) in place of the device's defaults.
  Scene(std::shared_ptr<Device> device, const Mesh& mesh, const BuildOptions& build);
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

  // Renders one frame into `rgba` (width * height premultiplied RGBA8, rows bottom-up). The scene needs
  // scalars. lastKernelSeconds() then holds the marcher's time.
  void render(Method method, const RenderRequest& request, std::uint32_t* rgba);
  // Rays the last frame traced: width * height, or fewer with adaptive sampling.
  std::size_t lastRenderRays() const;
  // Whether the last frame made a new kernel: its launches then include the driver's compile where it
  // compiles at the first dispatch (lavapipe), so its time is not a frame's.
  bool lastRenderCompiled() const;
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
  // Called with a fraction in [0, 1] and a stage name during long preparation steps.
  using Progress = std::function<void(double fraction, const char* stage)>;
  void setProgress(Progress progress);

  struct Impl;

private:
  friend struct SceneTuning; // the measuring options (SceneTuning.h)
  std::unique_ptr<Impl> impl_;
};

} // namespace rqv
