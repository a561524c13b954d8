// The volume ray marcher on the host: what it needs built once per scene (the walk table, the boundary
// shell; the occupancy grid and the tets' records in RenderStructures.cpp), the frame's buffers, and the
// launches of shaders/march.glsl for the chosen method: one for every pixel, or adaptive sampling's, level
// by level.
#include "Kernels/RenderStructures.h"
#include "Kernels/SceneImpl.h"
#include "Kernels/Stopwatch.h"

#include "Kernels/ParallelRanges.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <future>
#include <limits>
#include <thread>
#include <tuple>

namespace rqv
{
namespace
{

// A box side [lo, hi] grown slightly, so that float rounding clips no cell at the box.
void growSide(float lo, float hi, float& grownLo, float& grownHi)
{
  const float grow = 1e-4f * (hi - lo) + 1e-30f;
  grownLo = lo - grow;
  grownHi = hi + grow;
}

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

// The largest difference, over the four premultiplied RGBA8 channels, between the four colours.
unsigned colourSpread(std::uint32_t a, std::uint32_t b, std::uint32_t c, std::uint32_t d)
{
  unsigned spread = 0;
  for (int shift = 0; shift < 32; shift += 8)
  {
    const unsigned va = (a >> shift) & 255u, vb = (b >> shift) & 255u, vc = (c >> shift) & 255u, vd = (d >> shift) & 255u;
    spread = std::max(spread, std::max(std::max(va, vb), std::max(vc, vd)) - std::min(std::min(va, vb), std::min(vc, vd)));
  }
  return spread;
}

// Channel c (0 to 3: R, G, B, A) of a packed RGBA8 colour.
inline float channel(std::uint32_t colour, int c)
{
  return float((colour >> (8 * c)) & 255u);
}

// Where on the image the mesh may show: the summed-area table ((width + 1) x (height + 1)) of the pixels
// that the projection of an occupied voxel of the occupancy grid (one on the occupied region's surface:
// the rest project inside them) covers, a pixel of margin around each. Conservative: a ray through an
// uncovered pixel meets no cell. Empty where there is no grid.
std::vector<std::uint32_t> footprint(const RenderRequest& request, const SceneData& data, const Scene::Impl::RenderState& state)
{
  const BoxGrid& grid = state.occupancyGrid;
  const std::uint32_t width = request.width, height = request.height;
  if (state.occupancyBits.empty() || grid.voxelCount() == 0)
    return {};
  // Pixel coordinates of a point (recentred as the scene's): solve point - eye = s (pixel00 - eye) + s x dx
  // + s y dy (perspective), or point = pixel00 + x dx + y dy + t view (parallel).
  double m[3][3], origin[3];
  for (int a = 0; a < 3; ++a)
  {
    const double p00 = request.pixel00[a] - data.origin[a], eye = request.eye[a] - data.origin[a];
    m[a][0] = request.parallel ? request.pixelDx[a] : p00 - eye;
    m[a][1] = request.parallel ? request.pixelDy[a] : request.pixelDx[a];
    m[a][2] = request.parallel ? request.viewDirection[a] : request.pixelDy[a];
    origin[a] = request.parallel ? p00 : eye;
  }
  const glm::dvec3 row[3] = { glm::make_vec3(m[0]), glm::make_vec3(m[1]), glm::make_vec3(m[2]) };
  const double det = glm::dot(row[0], glm::cross(row[1], row[2]));
  if (!(std::abs(det) > 0))
    return {};
  const glm::dmat3 columns = glm::transpose(glm::dmat3(row[0], row[1], row[2]));
  double inv[3][3]; // row i: the cross product of the other two columns over the determinant
  for (int i = 0; i < 3; ++i)
  {
    const glm::dvec3 r = glm::cross(columns[(i + 1) % 3], columns[(i + 2) % 3]) / det;
    for (int j = 0; j < 3; ++j)
      inv[i][j] = r[j];
  }
  std::vector<std::uint8_t> covered(std::size_t(width) * height, 0);
  auto bit = [&](std::int64_t i, std::int64_t j, std::int64_t k) {
    if (i < 0 || j < 0 || k < 0 || i >= grid.resolution[0] || j >= grid.resolution[1] || k >= grid.resolution[2])
      return false;
    const std::size_t b = (std::size_t(k) * grid.resolution[1] + std::size_t(j)) * grid.resolution[0] + std::size_t(i);
    return (state.occupancyBits[b >> 5] >> (b & 31u) & 1u) != 0;
  };
  bool everywhere = false;
  for (std::uint32_t k = 0; k < grid.resolution[2] && !everywhere; ++k)
    for (std::uint32_t j = 0; j < grid.resolution[1] && !everywhere; ++j)
      for (std::uint32_t i = 0; i < grid.resolution[0]; ++i)
      {
        if (!bit(i, j, k) || (bit(i - 1, j, k) && bit(i + 1, j, k) && bit(i, j - 1, k) && bit(i, j + 1, k) &&
                               bit(i, j, k - 1) && bit(i, j, k + 1)))
          continue;
        double lo[2] = { 1e300, 1e300 }, hi[2] = { -1e300, -1e300 };
        bool behind = false;
        for (int corner = 0; corner < 8; ++corner)
        {
          const std::uint32_t at[3] = { i + (corner & 1), j + ((corner >> 1) & 1), k + ((corner >> 2) & 1) };
          double q[3];
          for (int a = 0; a < 3; ++a)
            q[a] = (grid.scale[a] > 0 ? grid.lo[a] + at[a] / grid.scale[a] : grid.lo[a]) - origin[a];
          double u[3];
          for (int r = 0; r < 3; ++r)
            u[r] = inv[r][0] * q[0] + inv[r][1] * q[1] + inv[r][2] * q[2];
          if (!request.parallel && !(u[0] > 0))
          {
            behind = true; // the voxel reaches behind the eye: it may show anywhere
            break;
          }
          const double x = request.parallel ? u[0] : u[1] / u[0], y = request.parallel ? u[1] : u[2] / u[0];
          lo[0] = std::min(lo[0], x);
          lo[1] = std::min(lo[1], y);
          hi[0] = std::max(hi[0], x);
          hi[1] = std::max(hi[1], y);
        }
        if (behind)
        {
          everywhere = true;
          break;
        }
        const std::int64_t x0 = std::max<std::int64_t>(0, std::int64_t(std::floor(lo[0])) - 1);
        const std::int64_t y0 = std::max<std::int64_t>(0, std::int64_t(std::floor(lo[1])) - 1);
        const std::int64_t x1 = std::min<std::int64_t>(width - 1, std::int64_t(std::ceil(hi[0])) + 1);
        const std::int64_t y1 = std::min<std::int64_t>(height - 1, std::int64_t(std::ceil(hi[1])) + 1);
        for (std::int64_t y = y0; y <= y1; ++y)
          std::fill(covered.begin() + y * width + x0, covered.begin() + y * width + std::max(x0, x1 + 1), std::uint8_t(1));
      }
  if (everywhere)
    std::fill(covered.begin(), covered.end(), std::uint8_t(1));
  std::vector<std::uint32_t> table(std::size_t(width + 1) * (height + 1), 0u);
  for (std::uint32_t y = 0; y < height; ++y)
  {
    std::uint32_t row = 0;
    for (std::uint32_t x = 0; x < width; ++x)
    {
      row += covered[std::size_t(y) * width + x];
      table[std::size_t(y + 1) * (width + 1) + x + 1] = table[std::size_t(y) * (width + 1) + x + 1] + row;
    }
  }
  return table;
}

// Adaptive sampling (beyond the paper; VTK's ray casters only subsample uniformly, ImageSampleDistance),
// coarse to fine: the first launch traces the corners of blocks of adaptiveBlock pixels (rounded down to
// a power of two, at most an eighth of the image's shorter side). A block whose four corners agree to adaptiveTolerance (and, with opaque geometry, whose
// pixels all share one depth) is filled by bilinear interpolation on the host; every other block is split
// in four, and the next launch traces the new corners, down to single pixels. Traced pixels are exactly
// those of a full frame (same rays, same jitter); the smooth interior of a volume and the background cost
// a ray per block, and an edge a ray per pixel along it (with a few more at each coarser level).
template <class Launch>
void renderAdaptive(Scene::Impl& impl, const RenderRequest& request, gpu::RenderFrame& frame, Launch&& launch,
  std::uint32_t* rgba)
{
  auto& state = impl.render;
  Device& device = *impl.device;
  const std::uint32_t width = request.width, height = request.height;
  const std::uint32_t step = adaptiveLatticeStep(request);
  const double toleranceUnits = std::clamp(request.adaptiveTolerance, 0.0, 1.0) * 255.0;
  const float* depth = request.maxDistance;

  // Pixels: 0 unknown, 1 queued for this level's launch, 2 traced.
  std::vector<std::uint8_t> known(std::size_t(width) * height, 0);
  std::vector<std::uint32_t> queue;
  auto enqueue = [&](std::uint32_t x, std::uint32_t y) {
    const std::size_t p = std::size_t(y) * width + x;
    if (!known[p])
    {
      known[p] = 1;
      queue.push_back(static_cast<std::uint32_t>(p));
    }
  };
  struct Block
  {
    std::uint32_t x0, y0, x1, y1;
  };
  std::vector<Block> blocks, smooth, next;
  for (std::uint32_t y0 = 0; y0 + 1 < height; y0 += step)
    for (std::uint32_t x0 = 0; x0 + 1 < width; x0 += step)
      blocks.push_back({ x0, y0, std::min(x0 + step, width - 1), std::min(y0 + step, height - 1) });
  for (const Block& b : blocks)
  {
    enqueue(b.x0, b.y0);
    enqueue(b.x1, b.y0);
    enqueue(b.x0, b.y1);
    enqueue(b.x1, b.y1);
  }

  std::uint32_t level = step; // the side of this level's blocks (less at the image's top and right)
  std::vector<std::uint32_t> colours, traced;
  // Each traced pixel's first cell + 1 (0: none) and entry distance; and where the mesh may show at all.
  std::vector<std::uint32_t> hitCell(std::size_t(width) * height, 0u);
  std::vector<float> hitT(std::size_t(width) * height, 0.0f);
  const std::vector<std::uint32_t> shows = footprint(request, impl.data, state);
  auto mayShow = [&](const Block& b) {
    if (shows.empty())
      return true;
    const std::size_t w = width + 1;
    return shows[std::size_t(b.y1 + 1) * w + b.x1 + 1] - shows[std::size_t(b.y0) * w + b.x1 + 1] -
        shows[std::size_t(b.y1 + 1) * w + b.x0] + shows[std::size_t(b.y0) * w + b.x0] > 0;
  };
  // A pixel's size in world units at unit distance along its ray (perspective), or in all (parallel).
  double pixelSize = 0, planeDistance = 0;
  for (int a = 0; a < 3; ++a)
  {
    pixelSize += request.pixelDx[a] * request.pixelDx[a];
    planeDistance += (request.pixel00[a] - request.eye[a]) * (request.pixel00[a] - request.eye[a]);
  }
  pixelSize = std::sqrt(pixelSize) / (request.parallel ? 1.0 : std::max(1e-30, std::sqrt(planeDistance)));
  if (!state.hits || state.hits.size() < std::size_t(width) * height * 8)
    state.hits = Buffer(device, "adaptive hits", std::size_t(width) * height * 8, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT,
      MemoryUse::Device, &state.memory);
  frame.hits = state.hits.address();
  frame.flags |= RQV_RENDER_HITS;
  const unsigned threads = std::max(1u, std::min(8u, std::thread::hardware_concurrency()));
  std::size_t rays = 0;
  frame.flags |= RQV_RENDER_PIXEL_LIST;
  while (!queue.empty())
  {
    // This level's corners, traced.
    uploadInto(device, state.pixelList, &state.memory, "adaptive pixel list", queue.data(), queue.size());
    frame.pixelList = state.pixelList.address();
    frame.launchCount = static_cast<std::uint32_t>(queue.size());
    launch(frame.launchCount);
    colours.resize(queue.size());
    state.image.download(colours.data(), colours.size() * 4);
    traced.resize(2 * queue.size());
    state.hits.download(traced.data(), traced.size() * 4);
    for (std::size_t i = 0; i < queue.size(); ++i)
    {
      rgba[queue[i]] = colours[i];
      known[queue[i]] = 2;
      hitCell[queue[i]] = traced[2 * i];
      std::memcpy(&hitT[queue[i]], &traced[2 * i + 1], 4);
    }
    rays += queue.size();
    queue.clear();

    // Each block: smooth (interpolated below), or split in four with its new corners queued.
    smooth.clear();
    next.clear();
    for (const Block& b : blocks)
    {
      const std::uint32_t c00 = rgba[std::size_t(b.y0) * width + b.x0], c10 = rgba[std::size_t(b.y0) * width + b.x1];
      const std::uint32_t c01 = rgba[std::size_t(b.y1) * width + b.x0], c11 = rgba[std::size_t(b.y1) * width + b.x1];
      bool flat = colourSpread(c00, c10, c01, c11) <= toleranceUnits;
      const std::size_t p00 = std::size_t(b.y0) * width + b.x0, p10 = std::size_t(b.y0) * width + b.x1;
      const std::size_t p01 = std::size_t(b.y1) * width + b.x0, p11 = std::size_t(b.y1) * width + b.x1;
      const bool hit = hitCell[p00] != 0;
      // A silhouette crosses the block (some corners meet the mesh, some do not).
      if (flat && (hit != (hitCell[p10] != 0) || hit != (hitCell[p01] != 0) || hit != (hitCell[p11] != 0)))
        flat = false;
      // No corner meets the mesh, but it may show between them (a blob, a thin shell smaller than the block).
      if (flat && !hit && mayShow(b))
        flat = false;
      if (flat && hit)
      {
        // The entry surface folds or steps inside the block: its depth spreads more than the block is wide.
        const float lo = std::min(std::min(hitT[p00], hitT[p10]), std::min(hitT[p01], hitT[p11]));
        const float hi = std::max(std::max(hitT[p00], hitT[p10]), std::max(hitT[p01], hitT[p11]));
        const double side = double(std::max(b.x1 - b.x0, b.y1 - b.y0)) * pixelSize * (request.parallel ? 1.0 : double(hi));
        if (double(hi - lo) > 4.0 * side)
          flat = false;
      }
      if (flat && depth)
      {
        const float d = depth[std::size_t(b.y0) * width + b.x0];
        for (std::uint32_t y = b.y0; y <= b.y1 && flat; ++y)
          for (std::uint32_t x = b.x0; x <= b.x1; ++x)
            if (!(depth[std::size_t(y) * width + x] == d))
            {
              flat = false;
              break;
            }
      }
      if (flat || (b.x1 - b.x0 <= 1 && b.y1 - b.y0 <= 1))
      {
        smooth.push_back(b);
        continue;
      }
      const std::uint32_t half = level / 2; // the level below's step: blocks stay on its lattice
      const std::uint32_t xm = std::min(b.x0 + half, b.x1), ym = std::min(b.y0 + half, b.y1);
      const std::uint32_t xs[3] = { b.x0, xm, b.x1 }, ys[3] = { b.y0, ym, b.y1 };
      for (std::uint32_t y : ys)
        for (std::uint32_t x : xs)
          enqueue(x, y);
      for (int j = 0; j < 2; ++j)
        for (int i = 0; i < 2; ++i)
          if (xs[i] < xs[i + 1] && ys[j] < ys[j + 1])
            next.push_back({ xs[i], ys[j], xs[i + 1], ys[j + 1] });
    }

    // The smooth blocks' pixels: a block owns its bottom and left edges (and the image's top and right
    // ones), so no two write the same pixel; corners and pixels traced before are kept.
    parallelRanges(smooth.size(), threads, [&](unsigned, std::size_t begin, std::size_t end) {
      for (std::size_t k = begin; k < end; ++k)
      {
        const Block& b = smooth[k];
        const std::uint32_t c00 = rgba[std::size_t(b.y0) * width + b.x0], c10 = rgba[std::size_t(b.y0) * width + b.x1];
        const std::uint32_t c01 = rgba[std::size_t(b.y1) * width + b.x0], c11 = rgba[std::size_t(b.y1) * width + b.x1];
        const std::uint32_t xEnd = b.x1 == width - 1 ? b.x1 : b.x1 - 1, yEnd = b.y1 == height - 1 ? b.y1 : b.y1 - 1;
        const bool uniform = c00 == c10 && c00 == c01 && c00 == c11; // the background, mostly
        const float sx = 1.0f / float(b.x1 - b.x0), sy = 1.0f / float(b.y1 - b.y0);
        for (std::uint32_t y = b.y0; y <= yEnd; ++y)
        {
          // Along the row: linear from the left edge's colour to the right edge's, a step a pixel.
          float left[4], delta[4];
          const float fy = float(y - b.y0) * sy;
          for (int c = 0; c < 4; ++c)
          {
            const float l = channel(c00, c) + fy * (channel(c01, c) - channel(c00, c));
            const float r = channel(c10, c) + fy * (channel(c11, c) - channel(c10, c));
            left[c] = l + 0.5f; // rounded below by truncation
            delta[c] = (r - l) * sx;
          }
          std::uint32_t* row = rgba + std::size_t(y) * width;
          const std::uint8_t* rowKnown = known.data() + std::size_t(y) * width;
          for (std::uint32_t x = b.x0; x <= xEnd; ++x)
          {
            if (rowKnown[x] == 2)
              continue;
            if (uniform)
            {
              row[x] = c00;
              continue;
            }
            const float i = float(x - b.x0);
            row[x] = std::uint32_t(left[0] + i * delta[0]) | std::uint32_t(left[1] + i * delta[1]) << 8 |
              std::uint32_t(left[2] + i * delta[2]) << 16 | std::uint32_t(left[3] + i * delta[3]) << 24;
          }
        }
      }
    });
    blocks.swap(next);
    level /= 2;
  }
  state.lastRays = rays;
}

} // namespace

void Scene::render(Method method, const RenderRequest& request, std::uint32_t* rgba)
{
  Impl& impl = *impl_;
  Device& device = *impl.device;
  impl.lastKernelSeconds = 0;
  impl.lastGpuSeconds = -1;
  impl.render.lastCompiled = false;
  if (request.width == 0 || request.height == 0)
    return;
  if (!(request.sampleDistance > 0))
    throw std::invalid_argument("render: the sample distance must be positive");
  const std::uint32_t components = impl.data.components;
  if (request.dependent && components != 2 && components != 4)
    throw std::invalid_argument("render: dependent components are gray and alpha or RGBA: 2 or 4 components, not " +
      std::to_string(components));
  if (!request.dependent &&
    (request.transfer.size() < 8 * components || request.transfer.size() % (4 * components) != 0))
    throw std::invalid_argument("render: the transfer function needs at least two RGBA entries per component (" +
      std::to_string(components) + ")");
  impl.prepare(method, Output::Scalar);
  MethodImpl& methodImpl = impl.methodImpl(method);
  const bool rayTraced = methodImpl.usesRayTracing();
  Impl::RenderState& state = impl.render;

  // The walk reads cell tests, so the points and cells, whatever the method itself reads (their addresses:
  // fillSharedAddresses below).
  const Buffer& vertices = impl.buffers.vertices();
  // Each preparation stage reports its start (the progress callback), so that a first frame's time can be
  // told apart by stage (rqv-bench-render --progress).
  auto stage = [&](const char* what) {
    if (impl.progress)
      impl.progress(0.0, what);
  };
  // Every method enters the mesh by the boundary shell's ray where the device traces rays, so that a
  // stretch thinner than a step is not missed between samples: the ray-traced methods on either path, bvh
  // where its compute kernel can trace (ray queries). Where only ray-tracing pipelines trace (NVIDIA's
  // driver), bvh stays a compute kernel without the shell: as a ray-generation shader it is much slower.
  // The plain path (not coherent) needs no shell, nor the face sharing the shell is made from.
  const RayPath path = device.rayPath();
  const bool shellRays = path == RayPath::RayQuery || (path == RayPath::Pipeline && rayTraced);
  const bool useShell = shellRays && request.coherent;
  // bvh has a kernel with the shell and one without; the ray-traced methods bind their own structure in
  // the shell's place when it is not built (bound, never traced).
  const bool bvhShell = !rayTraced && useShell;
  if (request.blendMode > RQV_BLEND_ADDITIVE)
    throw std::invalid_argument("render: blend mode " + std::to_string(request.blendMode) +
      " (composite, maximum, minimum, average and additive are drawn)");
  if (request.clipPlanes.size() > RQV_MAX_CLIP_PLANES)
    throw std::invalid_argument("render: at most " + std::to_string(RQV_MAX_CLIP_PLANES) + " clipping planes, not " +
      std::to_string(request.clipPlanes.size()));
  // The blend mode and whether there are clipping planes specialise the kernel: a plain frame carries none
  // of their code (the planes' count does not, so that renders with different planes share one kernel).
  const bool shade = request.shade && request.blendMode == RQV_BLEND_COMPOSITE;
  const bool gradientOpacity = request.gradientOpacity.size() >= 2 && request.blendMode == RQV_BLEND_COMPOSITE;
  const auto key = std::make_tuple(method, bvhShell,
    request.blendMode | (shade ? 0x100u : 0u) | (gradientOpacity ? 0x200u : 0u), request.clipPlanes.empty() ? 0u : 1u);
  // A new kernel compiles on a thread of its own while the marcher's structures below are built (the face
  // sharing, the shell, the grids): the compiler (lavapipe's LLVM, a GPU driver's) runs on one core, and
  // the structures need none of it.
  std::future<std::unique_ptr<Kernel>> compiling;
  if (state.kernels.find(key) == state.kernels.end())
  {
    KernelShaders shaders;
    const std::string stem = methodStem(method);
    if (!rayTraced && !bvhShell)
      shaders.main = "march_bvh";
    else
    {
      if (rayTraced)
        shaders = methodImpl.shaders(path);
      shaders.main = "march_" + stem + (path == RayPath::Pipeline ? "_rgen" : "_rq");
      shaders.accelerationStructures = 2;
      if (shaders.pipeline)
        shaders.hitGroups.push_back(HitGroup{ "face_rchit", "" }); // the shell's triangles
    }
    SpecialisationValues values =
      Scene::Impl::specialisationValues(device, impl.specialisation(method, Output::Scalar), 64);
    values[RQV_SC_BLEND] = request.blendMode;
    values[RQV_SC_CLIPPING] = request.clipPlanes.empty() ? 0u : 1u;
    values[RQV_SC_SHADE] = shade ? 1u : 0u;
    values[RQV_SC_GRADIENT_OPACITY] = gradientOpacity ? 1u : 0u;
    compiling = std::async(std::launch::async,
      [&device, shaders, values] { return std::make_unique<Kernel>(device, shaders, values); });
  }
  if (request.coherent && !state.neighbours)
  {
    impl.faceSet(); // (shared by the walk's neighbours and the shell: its own stage)
    stage("marcher: cell neighbours");
    const CellNeighbours n = cellNeighbours(impl.data, impl.faceSet());
    state.neighbourStride = n.stride;
    uploadInto(device, state.neighbours, &state.memory, "cell neighbours", n.cells.data(), n.cells.size());
  }
  if (useShell && !state.shellBuilt)
  {
    stage("marcher: boundary shell");
    const BoundaryShell shell = boundaryShell(impl.data, impl.faceSet());
    impl.data.statistics.boundaryShellOpenEdges = shell.openEdges;
    impl.data.statistics.boundaryShellNonManifoldFaces = shell.nonManifoldFaces;
    stage("marcher: boundary shell's acceleration structure");
    state.shell = AccelerationStructure::fromTriangles(
      device, &state.memory, vertices, static_cast<std::uint32_t>(impl.data.pointCount()), shell.triangles, true,
      SharedBuffers::kVertexStride);
    uploadInto(device, state.shellCells, &state.memory, "shell cells", shell.cells.data(), shell.cells.size());
    state.shellBuilt = true;
  }

  // The frame.
  const std::size_t pixels = std::size_t(request.width) * request.height;
  // Dependent components read no table (one placeholder entry pair is bound).
  const std::vector<float> placeholder(8, 0.0f);
  const std::vector<float>& transfer = request.dependent ? placeholder : request.transfer;
  const std::size_t entries = transfer.size() / (4 * (request.dependent ? 1 : components));
  uploadInto(device, state.transfer, &state.memory, "transfer function", transfer.data(), transfer.size());
  // For empty-space skipping: from each entry, the first one ahead in its component's table that is not
  // fully transparent (entries: none).
  std::vector<std::uint32_t> opaqueFrom(transfer.size() / 4);
  for (std::size_t table = 0; table < opaqueFrom.size() / entries; ++table)
  {
    std::uint32_t next = static_cast<std::uint32_t>(entries);
    for (std::size_t i = entries; i-- > 0;)
    {
      if (transfer[4 * (table * entries + i) + 3] > 0.0f)
        next = static_cast<std::uint32_t>(i);
      opaqueFrom[table * entries + i] = next;
    }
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
  const double length = glm::length(glm::make_vec3(request.viewDirection));
  for (int a = 0; a < 3 && length > 0; ++a)
    frame.viewDirection[a] = static_cast<float>(request.viewDirection[a] / length);
  if (!state.boxKnown)
  {
    // The mesh's box, recentred (slightly grown: float rounding must not clip cells at the box).
    const Box box = data.vertexBox();
    for (int a = 0; a < 3; ++a)
      growSide(box.lo[a], box.hi[a], state.boxLo[a], state.boxHi[a]);
    stage("marcher: occupancy grid");
    buildOccupancy(device, data, state);
    state.boxKnown = true;
  }
  for (int a = 0; a < 3; ++a)
  {
    frame.boxLo[a] = state.boxLo[a];
    frame.boxHi[a] = state.boxHi[a];
    frame.latticeLo[a] = state.boxLo[a];
    frame.latticeHi[a] = state.boxHi[a];
    if (request.latticeBoxSet) // recentred and grown as the mesh's own box is: the whole mesh's gives its lattice
      growSide(static_cast<float>(request.latticeBox[2 * a] - data.origin[a]),
        static_cast<float>(request.latticeBox[2 * a + 1] - data.origin[a]), frame.latticeLo[a], frame.latticeHi[a]);
    frame.occupancyDims[a] = state.occupancyGrid.resolution[a];
    frame.occupancyScale[a] = float(state.occupancyGrid.scale[a]);
  }
  frame.occupancy = state.occupancy.address();
  frame.occupancySeeds = state.occupancySeeds.address();
  const bool bvhStarts = method == Method::Bvh && request.coherent && impl.renderTuning.occupancy && impl.renderTuning.bvhStarts;
  if (bvhStarts && !state.occupancyStarts)
  {
    stage("marcher: bvh starts");
    buildBvhStarts(device, data, methodImpl, state);
  }
  frame.occupancyStarts = bvhStarts ? state.occupancyStarts.address() : 0;
  // On a CPU device only: faster there, slower on a GPU whose cache holds the vertices.
  const bool tetRecords =
    request.coherent && impl.renderTuning.tetRecords && data.hasType[0] && device.info().isCpu && components == 1;
  if (tetRecords && !state.tetRecordsValid)
  {
    stage("marcher: tet records");
    buildTetRecords(device, data, state);
  }
  frame.tetRecords = tetRecords ? state.tetRecords.address() : 0;
  frame.width = request.width;
  frame.height = request.height;
  frame.sampleDistance = static_cast<float>(request.sampleDistance);
  for (std::uint32_t c = 0; c < 4; ++c)
  {
    // Dependent colours go over [0, 1]: a stretch is split in pieces of at most a sixteenth of that.
    const double lo = request.dependent ? 0.0 : request.scalarMin[c];
    const double range = request.dependent ? 1.0 : request.scalarMax[c] - request.scalarMin[c];
    frame.componentMin[c] = static_cast<float>(lo);
    frame.componentScale[c] =
      static_cast<float>(range > 0 ? double(request.dependent ? 16 : entries - 1) / range : 0.0);
  }
  frame.dependentScale =
    static_cast<float>(request.dependentUnitDistance > 0 ? 1.0 / request.dependentUnitDistance : 1.0);
  frame.opacityUnit = static_cast<float>(request.opacityUnitDistance > 0 ? request.opacityUnitDistance : 1.0);
  const double normalSpan = request.normalRange[1] - request.normalRange[0];
  frame.normalMin = static_cast<float>(request.normalRange[0]);
  frame.normalScale = static_cast<float>(normalSpan > 0 ? 1.0 / normalSpan : 0.0);
  frame.averageMin = static_cast<float>(std::max(request.averageRange[0], -1e38));
  frame.averageMax = static_cast<float>(std::min(request.averageRange[1], 1e38));
  double lightLength = 0;
  for (int a = 0; a < 3; ++a)
    lightLength += request.lightDirection[a] * request.lightDirection[a];
  lightLength = std::sqrt(lightLength);
  for (int a = 0; a < 3; ++a)
  {
    frame.lightDirection[a] = static_cast<float>(lightLength > 0 ? request.lightDirection[a] / lightLength : 0.0);
    frame.lightDiffuse[a] = static_cast<float>(request.lightDiffuse[a]);
    frame.lightSpecular[a] = static_cast<float>(request.lightSpecular[a]);
  }
  frame.shadeAmbient = static_cast<float>(request.ambient);
  frame.shadeDiffuse = static_cast<float>(request.diffuse);
  frame.shadeSpecular = static_cast<float>(request.specular);
  frame.shadePower = static_cast<float>(request.specularPower);
  if (gradientOpacity)
  {
    uploadInto(device, state.gradientOpacity, &state.memory, "gradient opacity", request.gradientOpacity.data(),
      request.gradientOpacity.size());
    frame.gradientOpacity = state.gradientOpacity.address();
    const double span = request.gradientRange[1] - request.gradientRange[0];
    frame.gradientMin = static_cast<float>(request.gradientRange[0]);
    frame.gradientScale = static_cast<float>(span > 0 ? double(request.gradientOpacity.size() - 1) / span : 0.0);
    frame.gradientLength = static_cast<float>(request.gradientLength);
    frame.gradientEntries = static_cast<std::uint32_t>(request.gradientOpacity.size());
  }
  for (std::size_t c = 0; c < request.clipPlanes.size(); ++c)
  {
    // Recentred as the scene's points: dot(n, p + origin) + d = dot(n, p) + (d + dot(n, origin)).
    const std::array<double, 4>& plane = request.clipPlanes[c];
    double offset = plane[3];
    for (int a = 0; a < 3; ++a)
    {
      frame.clipPlanes[c][a] = static_cast<float>(plane[a]);
      offset += plane[a] * data.origin[a];
    }
    frame.clipPlanes[c][3] = static_cast<float>(offset);
  }
  frame.entries = static_cast<std::uint32_t>(entries);
  frame.clipPlaneCount = static_cast<std::uint32_t>(request.clipPlanes.size());
  frame.flags = (request.parallel ? RQV_RENDER_PARALLEL : 0u) | (request.coherent ? RQV_RENDER_COHERENT : 0u) |
    (request.maxDistance ? RQV_RENDER_DEPTH : 0u) | (state.shellBuilt && request.coherent ? RQV_RENDER_SHELL : 0u) |
    (impl.renderTuning.occupancy ? RQV_RENDER_OCCUPANCY : 0u) | (tetRecords ? RQV_RENDER_TET_RECORDS : 0u) | (bvhStarts ? RQV_RENDER_BVH_STARTS : 0u) |
    (request.dependent ? RQV_RENDER_DEPENDENT : 0u);
  frame.neighbourStride = state.neighbourStride;
  frame.seed = request.seed;
  frame.opaqueFrom = state.opaqueFrom.address();
  if (!state.frame) // its address goes into params; each launch fills it
    state.frame = Buffer(device, "frame", sizeof(frame), VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, MemoryUse::Device, &state.memory);

  gpu::QueryParams params{};
  // What the method's scalar queries read, and the points and cells for the walk's cell tests.
  BufferNeeds needs = methodImpl.needs(Output::Scalar);
  needs.vertices = needs.cells = needs.scalars = true;
  impl.fillSharedAddresses(params, needs);
  methodImpl.fill(params);
  params.frame = state.frame.address();

  auto found = state.kernels.find(key);
  if (compiling.valid())
  {
    stage("marcher: kernel"); // what is left of its compile once the structures are built
    std::unique_ptr<Kernel> kernel = compiling.get();
    if (rayTraced || bvhShell)
      kernel->bindAccelerationStructure(0, rayTraced ? methodImpl.accelerationStructure() : state.shell.tlas());
    found = state.kernels.emplace(key, std::move(kernel)).first;
    state.lastCompiled = true;
  }
  Kernel& kernel = *found->second;
  if (rayTraced || bvhShell)
    kernel.bindAccelerationStructure(1, state.shellBuilt ? state.shell.tlas() : methodImpl.accelerationStructure());

  if (pixels > kernel.maxLaunch())
    throw std::invalid_argument("render: images above " + std::to_string(kernel.maxLaunch()) + " pixels are not supported");
  // One launch of `count` rays as `frame` says; its time adds to the frame's.
  auto launch = [&](std::uint32_t count) {
    state.frame.upload(&frame, sizeof(frame));
    params.queryCount = count;
    double gpuSeconds = -1;
    const Stopwatch watch;
    device.submit([&](VkCommandBuffer cmd) { kernel.record(cmd, params, count); }, &gpuSeconds);
    impl.lastKernelSeconds += watch.seconds();
    if (gpuSeconds >= 0)
      impl.lastGpuSeconds = std::max(impl.lastGpuSeconds, 0.0) + gpuSeconds;
  };

  const std::uint32_t block = request.adaptiveBlock;
  if (block <= 1 || request.width < 2 || request.height < 2)
  {
    launch(static_cast<std::uint32_t>(pixels));
    state.image.download(rgba, pixels * 4);
    state.lastRays = pixels;
    return;
  }
  renderAdaptive(impl, request, frame, launch, rgba);
}

std::uint32_t adaptiveLatticeStep(const RenderRequest& request)
{
  // A power of two, at most an eighth of the image's shorter side: four corners must not stand for a
  // whole small image.
  const std::uint32_t largest =
    std::max(1u, std::min(request.adaptiveBlock, std::min(request.width, request.height) / 8));
  std::uint32_t step = 1;
  while (step * 2 <= largest)
    step *= 2;
  return step;
}

std::size_t Scene::lastRenderRays() const
{
  return impl_->render.lastRays;
}

bool Scene::lastRenderCompiled() const
{
  return impl_->render.lastCompiled;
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
