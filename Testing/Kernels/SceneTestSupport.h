// What the scene's test files (TestScene*.cpp, one executable) share: the test device, tuning switches,
// the BVH checks' box and range helpers, small meshes and views.
#pragma once

#include "KernelTestSupport.h"
#include "Kernels/Bvh.h"
#include "Kernels/SceneTuning.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <functional>
#include <random>
#include <string>
#include <utility>
#include <vector>

namespace rqv::testing
{

inline std::shared_ptr<Device> testDevice()
{
  return rayTracingDevice();
}

// One of the marcher's optional structures on or off, the others on (their defaults).
inline void tune(Scene& scene, bool RenderTuning::*structure, bool on)
{
  RenderTuning tuning;
  tuning.*structure = on;
  SceneTuning::setRenderTuning(scene, tuning);
}

template <typename F>
inline std::string errorOf(F&& f)
{
  try
  {
    f();
  }
  catch (const std::exception& e)
  {
    return e.what();
  }
  return "";
}

// The range of cells [first, last] in the subtree below pair `root`, by walking it.
inline std::pair<std::uint32_t, std::uint32_t> cellRangeBelow(const std::vector<gpu::BvhPair>& pairs, std::uint32_t root)
{
  std::uint32_t first = ~0u, last = 0;
  std::vector<std::uint32_t> stack{ root };
  while (!stack.empty())
  {
    const gpu::BvhPair& pair = pairs[stack.back()];
    stack.pop_back();
    for (const gpu::BvhChild& c : pair.child)
      if (c.count > 0)
      {
        first = std::min(first, c.index);
        last = std::max(last, c.index + c.count - 1);
      }
      else if (c.index != 0)
        stack.push_back(c.index);
  }
  return { first, last };
}

// Whether the box [lo, hi] holds p, its bounds included.
inline bool boxHolds(const float lo[3], const float hi[3], const float p[3])
{
  return p[0] >= lo[0] && p[1] >= lo[1] && p[2] >= lo[2] && p[0] <= hi[0] && p[1] <= hi[1] && p[2] <= hi[2];
}

// The same for a tree child's box.
inline bool boxHolds(const gpu::BvhChild& c, const float p[3])
{
  return boxHolds(glm::value_ptr(c.lo), glm::value_ptr(c.hi), p);
}

// The same below node `root` of the wide tree.
inline std::pair<std::uint32_t, std::uint32_t> cellRangeBelow(const std::vector<gpu::BvhQuad>& quads, std::uint32_t root)
{
  std::uint32_t first = ~0u, last = 0;
  std::vector<std::uint32_t> stack{ root };
  while (!stack.empty())
  {
    const gpu::BvhQuad& node = quads[stack.back()];
    stack.pop_back();
    for (int k = 0; k < 4; ++k)
    {
      const QuadChild c = quadChild(node, k);
      if (!c.exists)
        continue;
      if (c.ref & RQV_BVH_LEAF)
      {
        first = std::min(first, quadLeafFirst(c.ref));
        last = std::max(last, quadLeafFirst(c.ref) + quadLeafCount(c.ref) - 1);
      }
      else
        stack.push_back(c.ref);
    }
  }
  return { first, last };
}

// `n` boxes of half size 0.01 spread along x in order (as cell boxes in Morton order are), random in y, z.
inline std::vector<Box> boxesAlongX(std::size_t n, std::mt19937& random)
{
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  std::vector<Box> boxes(n);
  for (std::size_t i = 0; i < n; ++i)
    for (int a = 0; a < 3; ++a)
    {
      const float c = a == 0 ? float(i) / float(n) : unit(random);
      boxes[i].lo[a] = c - 0.01f;
      boxes[i].hi[a] = c + 0.01f;
    }
  return boxes;
}

// 300 random ranges [first[i], last[i]] of up to 200 of `n` cells, mostly short.
inline void randomRanges(std::size_t n, std::mt19937& random, std::vector<std::uint32_t>& first, std::vector<std::uint32_t>& last)
{
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  for (int i = 0; i < 300; ++i)
  {
    const std::uint32_t a = std::uint32_t(unit(random) * float(n - 1)), width = std::uint32_t(unit(random) * unit(random) * 200);
    first.push_back(a);
    last.push_back(std::min<std::uint32_t>(std::uint32_t(n - 1), a + width));
  }
}

// The cells of `block` whose centre (the mean of their points) `keep` accepts, on all of its points: a
// mesh with gaps in it.
inline Mesh cellsWhoseCentre(const Mesh& block, const std::function<bool(double x, double y)>& keep)
{
  Mesh m;
  for (std::size_t p = 0; p < block.pointCount(); ++p)
    m.addPoint(block.points[3 * p], block.points[3 * p + 1], block.points[3 * p + 2]);
  for (std::size_t c = 0; c < block.cellCount(); ++c)
  {
    double x = 0, y = 0;
    for (std::int64_t k = 0; k < block.cellSize(c); ++k)
    {
      x += block.points[3 * block.cellPoints(c)[k]] / double(block.cellSize(c));
      y += block.points[3 * block.cellPoints(c)[k] + 1] / double(block.cellSize(c));
    }
    if (keep(x, y))
      m.addCell(block.cellPoints(c), std::size_t(block.cellSize(c)));
  }
  return m;
}

// A parallel view of the unit cube, tilted so that its edges and faces cross the image obliquely.
inline RenderRequest tiltedView(std::uint32_t size)
{
  RenderRequest r;
  r.width = r.height = size;
  r.parallel = true;
  const double direction[3] = { -0.35, -0.25, -1.0 };
  for (int a = 0; a < 3; ++a)
    r.viewDirection[a] = direction[a];
  // The image plane at z = 2, wide enough that the cube's shadow leaves a background border.
  const double lo[3] = { -0.1 + 0.7, -0.1 + 0.5, 2.0 };
  for (int a = 0; a < 3; ++a)
  {
    r.pixelDx[a] = a == 0 ? 1.3 / size : 0.0;
    r.pixelDy[a] = a == 1 ? 1.3 / size : 0.0;
    r.pixel00[a] = lo[a] + 0.5 * (r.pixelDx[a] + r.pixelDy[a]);
  }
  r.sampleDistance = 0.02;
  r.scalarMin[0] = 0;
  r.scalarMax[0] = 1;
  for (int i = 0; i < 32; ++i)
  {
    const float x = i / 31.0f;
    r.transfer.insert(r.transfer.end(), { x, 1 - x, 0.5f, -std::log(1.0f - (0.03f + 0.2f * x)) / 0.02f });
  }
  return r;
}

inline unsigned channelDistance(std::uint32_t a, std::uint32_t b)
{
  unsigned worst = 0;
  for (int c = 0; c < 32; c += 8)
    worst = std::max(worst, unsigned(std::abs(int((a >> c) & 255u) - int((b >> c) & 255u))));
  return worst;
}

} // namespace rqv::testing
