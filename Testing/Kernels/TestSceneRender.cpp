// The scene's ray marcher (part of TestScene): its optional structures (bvh starts, occupancy grid, tet
// records) leave the image unchanged, adaptive sampling traces the lattice exactly, and the image does not
// depend on the sample phase.
#include "SceneTestSupport.h"

#include "Kernels/Bvh.h"
#include "Kernels/Kernel.h"
#include "Kernels/Morton.h"
#include "Kernels/QueryOrder.h"
#include <algorithm>
#include <cstring>
#include <cmath>
#include <functional>
#include <cstdlib>
#include <random>

using namespace rqv;
using namespace rqv::testing;

namespace
{

// bvh's point queries in the marcher start at the voxel's deepest pair (the default) or at the root: the
// same cells are met in the same order, so the image is the same, on a mesh whose gap makes samples near
// the blocks search the tree and find no cell.
TEST(Render, BvhStartsLeaveTheImageUnchanged)
{
  // Columns in a checkerboard.
  Mesh m = cellsWhoseCentre(procedural::hexGrid(10, 10, 10, 0.3, 0.1, 1),
    [](double x, double y) { return std::fmod(std::floor(x * 5) + std::floor(y * 5), 2.0) == 0.0; });
  procedural::addPointField(m, procedural::smoothField);
  Scene scene(testDevice(), m);
  RenderRequest request = tiltedView(48);
  std::vector<std::uint32_t> with(48 * 48), without(48 * 48);
  tune(scene, &RenderTuning::bvhStarts, true);
  scene.render(Method::Bvh, request, with.data());
  tune(scene, &RenderTuning::bvhStarts, false);
  scene.render(Method::Bvh, request, without.data());
  std::size_t visible = 0;
  for (std::uint32_t p : with)
    visible += (p >> 24) > 0;
  EXPECT_GT(visible, with.size() / 5);
  EXPECT_EQ(with, without);

  // The other tree (pairs or the wide tree, BuildOptions::bvhWidth 2 or 4, whichever the device does not
  // default to) with its own starts: the same image to a rounding step (a sample on a face may meet its
  // other cell first, whose interpolation differs in the last bits).
  BuildOptions other = BuildOptions::forDevice(*testDevice());
  other.bvhWidth = other.bvhWidth == 4 ? 2 : 4;
  Scene otherScene(testDevice(), m, other);
  for (bool starts : { true, false })
  {
    tune(otherScene, &RenderTuning::bvhStarts, starts);
    std::vector<std::uint32_t> image(48 * 48);
    otherScene.render(Method::Bvh, request, image.data());
    unsigned worst = 0;
    for (std::size_t i = 0; i < image.size(); ++i)
      worst = std::max(worst, channelDistance(image[i], with[i]));
    EXPECT_LE(worst, 1u) << "starts " << starts;
  }
}

// Adaptive sampling: the coarsest lattice's rays are the full frame's, bit for bit; every other pixel is
// the full frame's too (traced) or lies within the corners of its block at some level, corners that agree
// to the tolerance; the tolerance decides how many are traced, from the lattice and the mesh's silhouette
// alone (tolerance 1) to nearly all.
TEST(Render, AdaptiveSamplingTracesTheLatticeExactlyAndInterpolatesWithinCorners)
{
  Mesh m = procedural::mixedMesh(6);
  procedural::addPointField(m, procedural::smoothField);
  Scene scene(testDevice(), m);
  const std::uint32_t size = 70, block = 8; // 69 = 8 * 8 + 5: partial blocks at the top and right
  RenderRequest request = tiltedView(size);
  std::vector<std::uint32_t> full(size * size), sparse(size * size);
  scene.render(Method::Bvh, request, full.data());
  EXPECT_EQ(scene.lastRenderRays(), full.size());
  std::size_t visible = 0;
  for (std::uint32_t p : full)
    visible += (p >> 24) > 0;
  ASSERT_GT(visible, full.size() / 5) << "the cube fills part of the view";
  ASSERT_LT(visible, full.size() * 9 / 10) << "and leaves background";

  auto node = [&](std::uint32_t i, std::uint32_t s) { return std::min(i * s, size - 1); };
  const std::uint32_t nodes = (size - 1 + block - 1) / block + 1;
  std::size_t previousRays = 0;
  for (double tolerance : { 1.0, 0.1, 0.02, 0.0 })
  {
    SCOPED_TRACE(tolerance);
    request.adaptiveBlock = block;
    request.adaptiveTolerance = tolerance;
    scene.render(Method::Bvh, request, sparse.data());
    const std::size_t rays = scene.lastRenderRays();
    // At tolerance 1 colours split nothing: only where the cube's silhouette or its footprint (where it
    // may show between corners that miss it) crosses a block.
    if (tolerance == 1.0)
    {
      EXPECT_GT(rays, std::size_t(nodes) * nodes);
      EXPECT_LT(rays, full.size() / 2);
    }
    EXPECT_GE(rays, previousRays);
    previousRays = rays;
    std::size_t traced = 0;
    for (std::uint32_t y = 0; y < size; ++y)
      for (std::uint32_t x = 0; x < size; ++x)
      {
        const std::uint32_t p = sparse[y * size + x], f = full[y * size + x];
        if ((x % block == 0 || x == size - 1) && (y % block == 0 || y == size - 1))
          EXPECT_EQ(p, f) << "lattice node " << x << ", " << y;
        if (p == f)
        {
          ++traced;
          continue;
        }
        bool explained = false;
        for (std::uint32_t s = block; s >= 2 && !explained; s /= 2)
        {
          const std::uint32_t bx = std::min(x / s, (size - 2) / s), by = std::min(y / s, (size - 2) / s);
          const std::uint32_t corners[4] = { full[node(by, s) * size + node(bx, s)],
            full[node(by, s) * size + node(bx + 1, s)], full[node(by + 1, s) * size + node(bx, s)],
            full[node(by + 1, s) * size + node(bx + 1, s)] };
          unsigned spread = 0;
          bool within = true;
          for (int c = 0; c < 32; c += 8)
          {
            unsigned lo = 255, hi = 0;
            for (std::uint32_t corner : corners)
            {
              lo = std::min(lo, (corner >> c) & 255u);
              hi = std::max(hi, (corner >> c) & 255u);
            }
            spread = std::max(spread, hi - lo);
            within = within && ((p >> c) & 255u) >= lo && ((p >> c) & 255u) <= hi;
          }
          explained = within && spread <= tolerance * 255.0 + 1e-9;
        }
        EXPECT_TRUE(explained) << "pixel " << x << ", " << y << ": neither traced nor between agreeing corners";
      }
    EXPECT_GT(traced, 0u);
  }
  EXPECT_GT(previousRays, std::size_t(nodes) * nodes + full.size() / 10) << "tolerance 0 refines the cube's blocks";
  EXPECT_LT(previousRays, full.size()) << "and interpolates the background's";
}

// The occupancy grid changes no pixel: on a mesh of two blocks with a gap between them (where, without a
// boundary shell, bvh's samples each cost a failing point query), with the grid and without, every
// method's frame is the same up to the boundary crossings' rounding.
TEST(Render, OccupancyGridLeavesTheImageUnchanged)
{
  const Mesh block = procedural::hexGrid(8, 8, 8, 0.3, 0.1, 1);
  Mesh m = cellsWhoseCentre(block, [](double x, double) { return x < 0.35 || x > 0.65; }); // the middle slab removed
  ASSERT_LT(m.cellCount(), block.cellCount());
  procedural::addPointField(m, procedural::smoothField);
  Scene scene(testDevice(), m);
  RenderRequest request = tiltedView(48);
  std::vector<std::uint32_t> with(48 * 48), without(48 * 48);
  for (Method method : { Method::Bvh, Method::SharedFaces })
  {
    SCOPED_TRACE(methodName(method));
    for (bool coherent : { true, false })
    {
      request.coherent = coherent;
      tune(scene, &RenderTuning::occupancy, true);
      scene.render(method, request, with.data());
      tune(scene, &RenderTuning::occupancy, false);
      scene.render(method, request, without.data());
      std::size_t visible = 0;
      for (std::uint32_t p : with)
        visible += (p >> 24) > 0;
      EXPECT_GT(visible, with.size() / 5);
      // The same samples in the same cells; where a ray crosses the boundary, the bisection's walks start
      // from the cell a sample was found in, which may be either side of a face: a few pixels within 2/255.
      unsigned worst = 0;
      std::size_t differ = 0;
      for (std::size_t i = 0; i < with.size(); ++i)
      {
        worst = std::max(worst, channelDistance(with[i], without[i]));
        differ += with[i] != without[i];
      }
      EXPECT_LE(worst, 2u) << (coherent ? "coherent" : "plain");
      EXPECT_LE(differ, with.size() / 100) << (coherent ? "coherent" : "plain");
    }
  }
}

// The tets' records (inverse edge matrix and scalars, one read a tet) give the image of the path that
// reads vertices and scalars, up to float rounding on faces; and they follow new scalars, point or cell.
TEST(Render, TetRecordsGiveTheVertexPathsImageAndFollowTheScalars)
{
  Mesh m = procedural::tetGrid(7, 0.2, 3);
  procedural::addPointField(m, procedural::smoothField);
  Scene scene(testDevice(), m);
  RenderRequest request = tiltedView(64);
  std::vector<std::uint32_t> records(64 * 64), vertices(64 * 64);
  auto compare = [&](const char* what) {
    SCOPED_TRACE(what);
    tune(scene, &RenderTuning::tetRecords, true);
    scene.render(Method::Bvh, request, records.data());
    tune(scene, &RenderTuning::tetRecords, false);
    scene.render(Method::Bvh, request, vertices.data());
    std::size_t close = 0, visible = 0;
    for (std::size_t i = 0; i < records.size(); ++i)
    {
      close += channelDistance(records[i], vertices[i]) <= 2;
      visible += (vertices[i] >> 24) > 0;
    }
    EXPECT_GT(visible, records.size() / 5);
    EXPECT_GE(close, records.size() * 998 / 1000);
  };
  compare("point scalars");
  // New values, then cell scalars: records built for the old ones must not be reused.
  std::vector<float> reversed(m.pointCount());
  for (std::size_t p = 0; p < m.pointCount(); ++p)
    reversed[p] = 1.0f - m.scalars[p];
  scene.setScalars(reversed, ScalarAssociation::Points);
  compare("new point scalars");
  std::vector<float> perCell(m.cellCount());
  for (std::size_t c = 0; c < m.cellCount(); ++c)
    perCell[c] = float(c % 7) / 6.0f;
  scene.setScalars(perCell, ScalarAssociation::Cells);
  compare("cell scalars");
}

// The image does not depend on where along a ray the samples fall: stretches between samples are
// integrated, entries and exits run from the boundary. On slabs thinner than a step (so that most rays hold
// one sample or none) of tets and of hexes, with point and cell data, renders with the samples at three
// phases (seed 0 and two jitters) differ by at most 2/255 anywhere, for every method that enters by the
// boundary shell's ray (coherent frames; every method on lavapipe, the ray-traced ones on a device with
// ray-tracing pipelines only): without it a stretch thinner than a step can fall between two samples.
// Where the device compiles a ray-tracing pipeline per method, mesh and data (seconds each, cold), each
// method takes one of the four (mesh, data) pairs in turn, so that every method, mesh and data is seen.
TEST(Render, SamplePhaseLeavesTheImageUnchanged)
{
  const bool pipelines = testDevice()->rayPath() == RayPath::Pipeline;
  int pair = -1;
  for (const char* kind : { "tets", "hexes" })
    for (bool cellData : { false, true })
    {
      ++pair;
      Mesh m = std::string(kind) == "tets" ? procedural::tetGrid(6) : procedural::hexGrid(6, 6, 6);
      for (std::size_t i = 0; i < m.pointCount(); ++i)
        m.points[3 * i + 2] *= 0.05; // a slab 0.05 thick; the step is 0.02 along the view
      if (cellData)
        procedural::addCellField(m, procedural::smoothField);
      else
        procedural::addPointField(m, procedural::smoothField);
      Scene scene(testDevice(), m);
      RenderRequest request = tiltedView(64);
      request.sampleDistance = 0.04;
      std::vector<std::uint32_t> images[3];
      for (Method method : kAllMethods)
        for (bool coherent : { true })
        {
          if (method == Method::Bvh && testDevice()->rayPath() != RayPath::RayQuery)
            continue; // bvh's compute kernel cannot trace the shell there
          if (pipelines && int(method) % 4 != pair)
            continue;
          SCOPED_TRACE(std::string(kind) + (cellData ? " cell data " : " point data ") + methodName(method) +
            (coherent ? " coherent" : " plain"));
          request.coherent = coherent;
          const std::uint32_t seeds[3] = { 0, 1, 2 };
          for (int s = 0; s < 3; ++s)
          {
            request.seed = seeds[s];
            images[s].assign(64 * 64, 0);
            scene.render(method, request, images[s].data());
          }
          std::size_t visible = 0;
          for (std::uint32_t p : images[0])
            visible += (p >> 24) > 8;
          EXPECT_GT(visible, images[0].size() / 4);
          for (int s = 1; s < 3; ++s)
          {
            unsigned worst = 0;
            std::size_t at = 0;
            for (std::size_t i = 0; i < images[0].size(); ++i)
              if (channelDistance(images[0][i], images[s][i]) > worst)
              {
                worst = channelDistance(images[0][i], images[s][i]);
                at = i;
              }
            EXPECT_LE(worst, 2u) << "seed " << seeds[s] << " at pixel " << at % 64 << ", " << at / 64;
          }
        }
    }
}

// A gap between two parts of a mesh thinner than a step is empty space, as in VTK's mappers, not
// interpolated across: two slabs of hexes 0.06 apart along z, seen through the gap at a step of 0.1, render
// as they do at a step of 0.004 (the gap then holds many samples), to the field's interpolation between
// samples (a marcher that bridged the gap differed by 14/255). Every method that enters by the boundary
// shell's ray (the gap's far side is where the shell's ray enters again).
TEST(Render, AGapThinnerThanAStepIsEmpty)
{
  Mesh m = procedural::hexGrid(5, 5, 2);
  const std::size_t half = m.pointCount();
  Mesh upper = procedural::hexGrid(5, 5, 2);
  for (std::size_t i = 0; i < half; ++i)
    m.points[3 * i + 2] *= 0.45;
  for (std::size_t i = 0; i < upper.pointCount(); ++i)
    upper.points[3 * i + 2] = 0.51 + 0.45 * upper.points[3 * i + 2]; // the gap: z in (0.45, 0.51)
  m.points.insert(m.points.end(), upper.points.begin(), upper.points.end());
  const std::int64_t base = static_cast<std::int64_t>(m.connectivity.size());
  for (std::size_t c = 1; c < upper.cellOffsets.size(); ++c)
    m.cellOffsets.push_back(base + upper.cellOffsets[c]);
  for (std::int64_t id : upper.connectivity)
    m.connectivity.push_back(id + static_cast<std::int64_t>(half));
  procedural::addPointField(m, procedural::smoothField);
  Scene scene(testDevice(), m);
  RenderRequest request = tiltedView(48);
  request.coherent = true;
  for (Method method : { Method::Bvh, Method::RtBvh })
  {
    if (method == Method::Bvh && testDevice()->rayPath() != RayPath::RayQuery)
      continue; // bvh's compute kernel cannot trace the shell there
    SCOPED_TRACE(methodName(method));
    std::vector<std::uint32_t> coarse(48 * 48), fine(48 * 48);
    request.sampleDistance = 0.1;
    scene.render(method, request, coarse.data());
    request.sampleDistance = 0.004;
    scene.render(method, request, fine.data());
    unsigned worst = 0;
    std::size_t visible = 0, at = 0;
    for (std::size_t i = 0; i < fine.size(); ++i)
    {
      visible += (fine[i] >> 24) > 8;
      if (channelDistance(coarse[i], fine[i]) > worst)
      {
        worst = channelDistance(coarse[i], fine[i]);
        at = i;
      }
    }
    EXPECT_GT(visible, fine.size() / 4);
    EXPECT_LE(worst, 4u) << "at pixel " << at % 48 << ", " << at / 48;
  }
}

} // namespace

namespace
{

// The clipping planes' count is read from the frame, not compiled into the kernel: a render with a second
// plane that keeps everything is the one plane's image from the same kernel, and a second plane that cuts
// does cut, again without a new kernel.
TEST(Render, ClippingPlanesOfAnyCountShareOneKernel)
{
  Mesh m = procedural::hexGrid(6, 6, 6, 0.3);
  procedural::addPointField(m, procedural::smoothField);
  Scene scene(testDevice(), m);
  RenderRequest request = tiltedView(40);
  auto visible = [](const std::vector<std::uint32_t>& image) {
    std::size_t n = 0;
    for (std::uint32_t p : image)
      n += (p >> 24) > 0;
    return n;
  };
  std::vector<std::uint32_t> one(40 * 40), two(40 * 40), cut(40 * 40);
  request.clipPlanes = { { 1.0, 0.0, 0.0, -0.4 } }; // x >= 0.4
  scene.render(Method::Bvh, request, one.data());
  EXPECT_TRUE(scene.lastRenderCompiled());
  request.clipPlanes.push_back({ 0.0, 0.0, 1.0, 100.0 }); // z >= -100: all of the mesh
  scene.render(Method::Bvh, request, two.data());
  EXPECT_FALSE(scene.lastRenderCompiled());
  EXPECT_EQ(one, two);
  request.clipPlanes.back() = { 0.0, 1.0, 0.0, -0.5 }; // y >= 0.5 too
  scene.render(Method::Bvh, request, cut.data());
  EXPECT_FALSE(scene.lastRenderCompiled());
  EXPECT_GT(visible(one), 40u * 40u / 5);
  EXPECT_LT(visible(cut), visible(one) * 3 / 4);
}

} // namespace
