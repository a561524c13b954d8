// rqv-bench-kernels: the paper's synthetic query benchmarks (Tables 1-3) on the project's procedural
// meshes, one JSON object a line: preparation time, device memory (final and peak), and query rates.
//   rqv-bench-kernels --mesh tets|hexes|twisted|mixed|wedges --size N [--methods a,b] [--count N]
//                     [--repeat R] [--presplit|--no-presplit] [--bvh-leaf N] [--bvh-width 2|4] [--no-bvh-start-grid] [--bvh-grid-cells X] [--tet-corners|--no-tet-corners] [--launches N] [--no-query-order] [--both-orders] [--workgroup N] [--same-point] [--batches N,N] [--stages] [--bvh-visits] [--generic] [--seed S]
//                     [--face-stats] [--no-queries] [--dump-points FILE] [--warmup SECONDS]
//   rqv-bench-kernels --mesh-file FILE.rqvmesh ...   (a mesh the Python driver converted from VTK: real
//                     datasets and gmsh meshes; the format is below, next to readMeshFile)
// Uniform queries: one per cell at its parametric centre, in cell order (the paper's "synthetic uniform").
// Random: a random cell and a random point inside it ("synthetic random").
#include "Kernels/host/HostLocator.h"
#include "Kernels/host/HostLocatorInspection.h"
#include "Data/Procedural/ProceduralMeshes.h"
#include "Kernels/Morton.h"
#include "Kernels/Scene.h"
#include "Kernels/SceneTuning.h"
#include "Kernels/SceneData.h"
#include "Kernels/reference/CpuReference.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

using namespace rqv;

namespace
{

// A query stage's name in the rows' fields.
const char* stageName(QueryOptions::Stage stage)
{
  switch (stage)
  {
    case QueryOptions::Stage::Full: return "full";
    case QueryOptions::Stage::ReadPoint: return "read_point";
    case QueryOptions::Stage::Start: return "start";
    case QueryOptions::Stage::Boxes: return "boxes";
  }
  return "";
}

// The driver's exchange format (Testing/Benchmarks/meshes.py write_rqvmesh), little-endian:
//   char[8] "RQVMESH1"; uint64 points, cells, connectivity, association (0 none, 1 points, 2 cells);
//   double[3 points] coordinates; int64[cells + 1] offsets; int64[connectivity] ids (VTK order);
//   float[points or cells] scalars.
Mesh readMeshFile(const std::string& path)
{
  std::ifstream in(path, std::ios::binary);
  if (!in)
    throw std::runtime_error("cannot open " + path);
  char magic[8];
  std::uint64_t header[4];
  in.read(magic, 8);
  in.read(reinterpret_cast<char*>(header), sizeof header);
  if (!in || std::memcmp(magic, "RQVMESH1", 8) != 0 || header[3] > 2)
    throw std::runtime_error(path + " is not an RQVMESH1 file");
  Mesh m;
  m.points.resize(3 * header[0]);
  m.cellOffsets.resize(header[1] + 1);
  m.connectivity.resize(header[2]);
  in.read(reinterpret_cast<char*>(m.points.data()), std::streamsize(m.points.size() * sizeof(double)));
  in.read(reinterpret_cast<char*>(m.cellOffsets.data()), std::streamsize(m.cellOffsets.size() * 8));
  in.read(reinterpret_cast<char*>(m.connectivity.data()), std::streamsize(m.connectivity.size() * 8));
  m.association = header[3] == 1 ? ScalarAssociation::Points : header[3] == 2 ? ScalarAssociation::Cells
                                                                                : ScalarAssociation::None;
  if (m.association != ScalarAssociation::None)
  {
    m.scalars.resize(m.association == ScalarAssociation::Points ? header[0] : header[1]);
    in.read(reinterpret_cast<char*>(m.scalars.data()), std::streamsize(m.scalars.size() * sizeof(float)));
  }
  if (!in)
    throw std::runtime_error(path + " is truncated");
  return m;
}

// Faces rep-faces traces: every cell's own faces (tetra 4, pyramid 5, wedge 5, hexahedron 6).
std::size_t replicatedFaces(const Mesh& m)
{
  std::size_t n = 0;
  for (std::size_t c = 0; c < m.cellCount(); ++c)
    n += m.cellSize(c) == 4 ? 4 : m.cellSize(c) == 8 ? 6 : 5;
  return n;
}

// As many points as `points` holds (xyz), all at its middle one: the "uniform" queries of --same-point and
// --batches, where every invocation of a subgroup walks the same pairs (no divergence, every read cached).
std::vector<double> allAtMiddlePoint(const std::vector<double>& points)
{
  std::vector<double> same(points.size());
  const std::size_t mid = points.size() / 6 * 3;
  for (std::size_t i = 0; i < same.size(); ++i)
    same[i] = points[mid + i % 3];
  return same;
}

// --bvh-visits: bvh's traversal replayed on the host, step for step as methods/bvh.glsl takes it (the
// nearer child first, leaves tested where met, the first cell that holds the point wins), with the
// reference's cell test: pairs read, cells tested and stack pushes per query, from the root and from the
// start grid's voxel. The work a query costs, whatever the device. Queries go in warps of 32 consecutive
// ones (in `order`, or as given), every `stride`-th warp: the distinct pairs a warp reads say how much of
// that work its invocations share on a GPU (32 threads reading one pair is one read).
struct BvhVisits
{
  double pairs = 0, cells = 0, pushes = 0, found = 0, queries = 0, warpPairs = 0, warps = 0;
  // The pairs only: pairs read up to the first leaf whose box holds the point (the kernel's boxes stage).
  double firstLeafPairs = 0;
};

// The queries of a replay in warps of 32 (in `order`, or as given), every `stride`-th warp: each query's
// point recentred to float and its start from the grid (the root without one); `walk(p, x, start, v,
// read)` replays one query's traversal, counting into v and appending the nodes it reads to `read`, whose
// distinct entries per warp are counted here.
template <class Walk>
BvhVisits replayQueries(const SceneData& data, const BvhStartGrid* grid, const std::vector<double>& points,
  std::size_t stride, const std::vector<std::uint32_t>* order, Walk walk)
{
  BvhVisits v;
  constexpr std::size_t warp = 32;
  const std::size_t n = points.size() / 3;
  std::vector<std::uint32_t> warpRead; // the nodes this warp has read
  auto countWarp = [&] {
    std::sort(warpRead.begin(), warpRead.end());
    v.warpPairs += double(std::unique(warpRead.begin(), warpRead.end()) - warpRead.begin());
    warpRead.clear();
  };
  for (std::size_t q = 0; q < n; ++q)
  {
    if (q % warp == 0)
    {
      countWarp();
      if ((q / warp) % stride != 0)
      {
        q += warp - 1; // skip this warp
        continue;
      }
      v.warps++;
    }
    const std::size_t i = order ? (*order)[q] : q;
    v.queries++;
    const double* x = points.data() + 3 * i;
    float p[3];
    for (int a = 0; a < 3; ++a)
      p[a] = float(x[a] - data.origin[a]);
    const std::uint32_t start = grid ? grid->startOf(p) : 0;
    if (start != RQV_BVH_NO_CELL)
      walk(p, x, start, v, warpRead);
  }
  countWarp();
  return v;
}

// Whether `cell` (in the tree's order) holds x, by the reference's test, counted.
bool replayCellTest(const Mesh& mesh, const SceneData& data, std::uint32_t cell, const double* x, BvhVisits& v)
{
  v.cells++;
  reference::CellLocation where;
  if (!reference::evaluatePosition(mesh, std::size_t(data.sortedToOriginal[cell]), x, where))
    return false;
  v.found++;
  return true;
}

// How far p lies outside a box along its worst axis, doubled (methods/bvh.glsl's outsideBy).
float outsideBy(const float* lo, const float* hi, const float* p)
{
  float worst = -INFINITY;
  for (int a = 0; a < 3; ++a)
    worst = std::max(worst, std::abs(2.0f * p[a] - (lo[a] + hi[a])) - (hi[a] - lo[a]));
  return worst;
}

bool boxHolds(const float* lo, const float* hi, const float* p)
{
  return p[0] >= lo[0] && p[0] <= hi[0] && p[1] >= lo[1] && p[1] <= hi[1] && p[2] >= lo[2] && p[2] <= hi[2];
}

float outsideBy(const gpu::BvhChild& c, const float* p)
{
  return outsideBy(glm::value_ptr(c.lo), glm::value_ptr(c.hi), p);
}

bool boxHolds(const gpu::BvhChild& c, const float* p)
{
  return boxHolds(glm::value_ptr(c.lo), glm::value_ptr(c.hi), p);
}

BvhVisits replayBvh(const Mesh& mesh, const SceneData& data, const std::vector<gpu::BvhPair>& tree,
  const BvhStartGrid* grid, const std::vector<double>& points, std::size_t stride,
  const std::vector<std::uint32_t>* order = nullptr)
{
  return replayQueries(data, grid, points, stride, order,
    [&](const float* p, const double* x, std::uint32_t pair, BvhVisits& v, std::vector<std::uint32_t>& read) {
      std::uint32_t stack[64];
      int top = 0;
      bool leafMet = false;
      for (bool done = false; !done;)
      {
        v.pairs++;
        v.firstLeafPairs += !leafMet;
        read.push_back(pair);
        const gpu::BvhPair& n = tree[pair];
        const bool in[2] = { boxHolds(n.child[0], p), boxHolds(n.child[1], p) };
        leafMet = leafMet || (in[0] && n.child[0].count) || (in[1] && n.child[1].count);
        for (int k = 0; k < 2 && !done; ++k)
          for (std::uint32_t c = n.child[k].index; in[k] && n.child[k].count && c < n.child[k].index + n.child[k].count && !done; ++c)
            done = replayCellTest(mesh, data, c, x, v);
        if (done)
          break;
        const bool down0 = in[0] && !n.child[0].count, down1 = in[1] && !n.child[1].count;
        if (down0 && down1)
        {
          const bool first = outsideBy(n.child[0], p) <= outsideBy(n.child[1], p);
          stack[top++] = n.child[first ? 1 : 0].index;
          pair = n.child[first ? 0 : 1].index;
          v.pushes++;
        }
        else if (down0 || down1)
          pair = n.child[down0 ? 0 : 1].index;
        else if (top == 0)
          done = true;
        else
          pair = stack[--top];
      }
    });
}

// The same replay over the wide tree (BuildOptions::bvhWidth 4), step for step as locateBelowQuads takes
// it: per node the held inner children, the one holding the point deepest next and the others pushed; the held
// leaves tested first, in child order, before the walk goes deeper. `pairs` counts the nodes read.
BvhVisits replayBvhQuads(const Mesh& mesh, const SceneData& data, const std::vector<gpu::BvhQuad>& tree,
  const BvhStartGrid* grid, const std::vector<double>& points, std::size_t stride,
  const std::vector<std::uint32_t>* order = nullptr)
{
  return replayQueries(data, grid, points, stride, order,
    [&](const float* p, const double* x, std::uint32_t root, BvhVisits& v, std::vector<std::uint32_t>& read) {
      std::vector<std::uint32_t> stack;
      auto push = [&](std::uint32_t ref) {
        stack.push_back(ref);
        v.pushes++;
      };
      std::uint32_t ref = root;
      for (bool done = false; !done;)
      {
        std::uint32_t leaf = RQV_BVH_NO_CELL;
        while (leaf == RQV_BVH_NO_CELL)
        {
          if (ref == RQV_BVH_NO_CELL)
          {
            if (stack.empty())
              return;
            ref = stack.back();
            stack.pop_back();
          }
          if (ref & RQV_BVH_LEAF)
          {
            leaf = ref;
            ref = RQV_BVH_NO_CELL;
            break;
          }
          v.pairs++;
          read.push_back(ref);
          QuadChild c[4];
          bool held[4];
          for (int k = 0; k < 4; ++k)
          {
            c[k] = quadChild(tree[ref], k);
            held[k] = c[k].exists && boxHolds(c[k].box.lo, c[k].box.hi, p);
          }
          std::uint32_t next = RQV_BVH_NO_CELL;
          float nextOff = 0;
          for (int k = 0; k < 4; ++k)
            if (held[k] && !(c[k].ref & RQV_BVH_LEAF))
            {
              const float off = outsideBy(c[k].box.lo, c[k].box.hi, p);
              if (next == RQV_BVH_NO_CELL || off < nextOff)
              {
                if (next != RQV_BVH_NO_CELL)
                  push(next);
                next = c[k].ref;
                nextOff = off;
              }
              else
                push(c[k].ref);
            }
          for (int k = 0; k < 4; ++k)
            if (held[k] && (c[k].ref & RQV_BVH_LEAF))
            {
              if (leaf == RQV_BVH_NO_CELL)
              {
                if (next != RQV_BVH_NO_CELL)
                  push(next);
                next = RQV_BVH_NO_CELL;
                leaf = c[k].ref;
              }
              else
                push(c[k].ref);
            }
          ref = next;
        }
        const std::uint32_t first = quadLeafFirst(leaf), count = quadLeafCount(leaf);
        for (std::uint32_t cell = first; cell < first + count && !done; ++cell)
          done = replayCellTest(mesh, data, cell, x, v);
      }
    });
}

double seconds(std::chrono::steady_clock::time_point since)
{
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

std::string jsonString(const std::string& s)
{
  std::string out = "\"";
  for (char c : s)
    out += c == '"' ? std::string("\\\"") : c == '\\' ? std::string("\\\\") : std::string(1, c);
  return out + "\"";
}

} // namespace

int main(int argc, char** argv)
{
  Diagnostics::takeFromEnvironment(); // RQV_GPU_MARKS, RQV_PIPELINE_STATISTICS, RQV_PIPELINE_IR
  std::string mesh = "tets", meshFile, methods = "bvh,rt-bvh,rep-faces,shared-faces,shared-bilinear-faces";
  int size = 20, repeat = 3;
  double warmupSeconds = 0; // queries run untimed first, so that a GPU's clock has risen from idle
  std::size_t count = 0;
  BuildOptions build;  // the device's (BuildOptions::forDevice), then these where given
  int presplit = -1;   // --presplit 1, --no-presplit 0
  unsigned bvhLeaf = 0; // --bvh-leaf N
  unsigned bvhWidth = 0; // --bvh-width 2|4 (0: the device's default)
  bool bvhStartGrid = true;
  double gridCells = 0; // --bvh-grid-cells X: the start grid's cells a voxel (0: the default)
  int tetCorners = -1; // --tet-corners 1, --no-tet-corners 0 (-1: the device's default)
  unsigned launches = 1;
  bool queryOrder = true;
  bool bothOrders = false;
  bool stages = false;
  bool samePoint = false; // --same-point: the uniform set as one point, repeated
  std::vector<std::size_t> batches; // --batches N,N,...: uniform batches of these sizes timed by stage
  unsigned workgroup = 0; // --workgroup N: the compute kernels' workgroup size (0: the default)
  bool bvhVisits = false;
  bool generic = false, withFaceStats = false, runQueries = true;
  std::string dumpPoints;
  unsigned seed = 7;
  for (int i = 1; i < argc; ++i)
  {
    const std::string a = argv[i];
    auto next = [&]() { return i + 1 < argc ? std::string(argv[++i]) : std::string(); };
    if (a == "--mesh")
      mesh = next();
    else if (a == "--size")
      size = std::stoi(next());
    else if (a == "--methods")
      methods = next();
    else if (a == "--count")
      count = std::stoul(next());
    else if (a == "--repeat")
      repeat = std::stoi(next());
    else if (a == "--warmup")
      warmupSeconds = std::stod(next());
    else if (a == "--no-presplit")
      presplit = 0;
    else if (a == "--presplit")
      presplit = 1;
    else if (a == "--bvh-leaf")
      bvhLeaf = unsigned(std::stoul(next()));
    else if (a == "--bvh-width")
      bvhWidth = unsigned(std::stoul(next())); // bvh's tree as pairs (2) or quantized nodes of four (4)
    else if (a == "--bvh-grid-cells")
      gridCells = std::stod(next()); // bvh's start grid: cells a voxel (BuildOptions::bvhStartGridCells)
    else if (a == "--tet-corners")
      tetCorners = 1; // bvh and rt-bvh on tets: each tet's corners in cell order (BuildOptions::tetCorners)
    else if (a == "--no-tet-corners")
      tetCorners = 0;
    else if (a == "--launches")
      launches = unsigned(std::stoul(next())); // each submission's queries run N times back to back (QueryOptions::launches)
    else if (a == "--no-bvh-start-grid")
      bvhStartGrid = false; // bvh's queries from the root
    else if (a == "--generic")
      generic = true;
    else if (a == "--mesh-file")
      meshFile = next();
    else if (a == "--seed")
      seed = unsigned(std::stoul(next()));
    else if (a == "--face-stats")
      withFaceStats = true;
    else if (a == "--no-queries")
      runQueries = false; // preparation and memory only; the rates print as 0
    else if (a == "--bvh-visits")
      bvhVisits = true; // bvh's traversal replayed on the host: pairs and cells a query visits
    else if (a == "--both-orders")
      bothOrders = true; // both point sets in the order given and in the query order by turns, one scene
    else if (a == "--workgroup" && i + 1 < argc)
      workgroup = unsigned(std::stoul(argv[++i])); // invocations per workgroup of the compute query kernels
    else if (a == "--same-point")
      samePoint = true; // the uniform queries all at one cell's centre (what a query costs without divergence)
    else if (a == "--batches")
    {
      // Uniform batches of these sizes (the first N cell centres, and as many queries at one point), each
      // timed by stage: how a batch's time grows with its size tells a warp's latency from the GPU's
      // throughput (run.sh waves).
      std::stringstream sizes(next());
      for (std::string item; std::getline(sizes, item, ',');)
        batches.push_back(std::stoul(item));
    }
    else if (a == "--stages")
      stages = true; // the ids again, the kernel stopped after each stage of its work (QueryOptions::Stage)
    else if (a == "--no-query-order")
      queryOrder = false; // the points run in the order given, not binned along a Morton curve first
    else if (a == "--dump-points")
      dumpPoints = next(); // the query points, for peers to probe the same ones
    else
    {
      std::cerr << "usage: rqv-bench-kernels --mesh KIND --size N [--methods a,b] [--count N] [--repeat R] [--warmup SECONDS]"
                   " [--presplit|--no-presplit] [--bvh-leaf N] [--bvh-width 2|4] [--no-bvh-start-grid] [--bvh-grid-cells X] [--tet-corners|--no-tet-corners] [--launches N] [--no-query-order] [--both-orders] [--workgroup N] [--same-point] [--batches N,N] [--stages] [--bvh-visits] [--generic] [--seed S] [--face-stats] [--no-queries] [--dump-points FILE]\n"
                   "       rqv-bench-kernels --mesh-file FILE.rqvmesh [same options]\n";
      return 2;
    }
  }
  int failures = 0;
  try
  {
    auto t0 = std::chrono::steady_clock::now();
    Mesh m;
    if (meshFile.empty())
    {
      m = procedural::namedMesh(mesh, size);
      procedural::addPointField(m, procedural::smoothField);
    }
    else
    {
      m = readMeshFile(meshFile);
      mesh = meshFile.substr(meshFile.find_last_of('/') + 1);
      if (m.association == ScalarAssociation::None)
        procedural::addPointField(m, procedural::smoothField);
    }
    const double generate = seconds(t0);
    const std::size_t queries = count ? count : m.cellCount();
    // --same-point: every "uniform" query at the middle cell's centre: a query's cost without divergence.
    const std::vector<double> centres = procedural::cellCentres(m);
    const std::vector<double> uniform = samePoint ? allAtMiddlePoint(centres) : centres;
    std::vector<std::int64_t> randomCells; // the cell each random point was made in: the answer to check
    std::vector<double> randomPcoords;     // and where in it: the scalar to check
    const std::vector<double> random = procedural::pointsInCells(m, queries, 0.0, seed, &randomCells, &randomPcoords);
    if (!dumpPoints.empty())
    {
      // uint64 uniform count, uint64 random count, then the points (double xyz), uniform first.
      std::ofstream out(dumpPoints, std::ios::binary);
      const std::uint64_t counts[2] = { std::min<std::uint64_t>(uniform.size() / 3, queries), random.size() / 3 };
      out.write(reinterpret_cast<const char*>(counts), sizeof counts);
      out.write(reinterpret_cast<const char*>(uniform.data()), std::streamsize(counts[0] * 3 * sizeof(double)));
      out.write(reinterpret_cast<const char*>(random.data()), std::streamsize(counts[1] * 3 * sizeof(double)));
      if (!out)
        throw std::runtime_error("cannot write " + dumpPoints);
    }
    std::string extra = ", \"replicated_faces\": " + std::to_string(replicatedFaces(m));
    if (withFaceStats)
    {
      const procedural::FaceStats f = procedural::faceStats(m, 1e-6);
      extra += ", \"face_stats\": {\"boundary\": " + std::to_string(f.boundary) +
        ", \"interior\": " + std::to_string(f.interior) + ", \"over_shared\": " + std::to_string(f.overShared) +
        ", \"nonplanar_quads\": " + std::to_string(f.nonPlanarQuads) +
        ", \"same_winding\": " + std::to_string(f.sameWinding) + "}";
    }
    auto device = std::make_shared<Device>(DeviceOptions::fromEnvironment());
    build = BuildOptions::forDevice(*device);
    if (presplit >= 0)
      build.presplit = presplit == 1;
    if (bvhLeaf > 0)
      build.bvhLeafSize = bvhLeaf;
    build.bvhStartGrid = bvhStartGrid;
    if (tetCorners >= 0)
      build.tetCorners = tetCorners == 1;
    if (gridCells > 0)
      build.bvhStartGridCells = gridCells;
    if (bvhWidth > 0)
      build.bvhWidth = bvhWidth;
    if (bvhVisits)
    {
      // About 100 k queries of each kind, in warps of 32, from the root and from the start grid; as given,
      // and along the Morton curve (the host's full sort: the query order's limit, its bins being 2 to 16
      // points).
      const SceneData data = SceneData::fromMesh(m);
      const std::vector<Box> boxes = data.queryBoxes();
      const std::vector<BvhNode> binary = buildBvh(boxes, build.bvhLeafSize);
      const std::vector<gpu::BvhPair> tree = pairBvh(binary);
      const std::vector<gpu::BvhQuad> quads = build.bvhWidth == 4 ? quadBvh(binary) : std::vector<gpu::BvhQuad>{};
      const BvhStartGrid grid = build.bvhWidth == 4 ? buildBvhStartGrid(quads, boxes, build.bvhStartGridCells)
                                                         : buildBvhStartGrid(tree, boxes, build.bvhStartGridCells);
      const std::size_t stride = std::max<std::size_t>(1, queries / 100000);
      for (const char* kind : { "uniform", "random" })
      {
        const std::vector<double>& points = kind[0] == 'u' ? uniform : random;
        const std::vector<std::uint32_t> morton = mortonOrder(std::vector<float>(points.begin(), points.end()));
        for (const std::vector<std::uint32_t>* order : { static_cast<const std::vector<std::uint32_t>*>(nullptr), &morton })
          for (const BvhStartGrid* start : { static_cast<const BvhStartGrid*>(nullptr), &grid })
          {
            const BvhVisits v = build.bvhWidth == 4 ? replayBvhQuads(m, data, quads, start, points, stride, order)
                                                    : replayBvh(m, data, tree, start, points, stride, order);
            std::printf("{\"mesh\": %s, \"cells\": %zu, \"bvh_visits\": \"%s\", \"order\": \"%s\", \"bvh_leaf\": %u, \"bvh_width\": %u, \"bvh_start_grid\": %s,"
                        " \"grid_cells\": %.3g, \"pairs_per_query\": %.2f, \"cells_per_query\": %.2f, \"pushes_per_query\": %.2f,"
                        " \"found\": %.4f, \"pairs_per_warp\": %.1f, \"queries\": %.0f, \"tree_pairs\": %zu%s}\n",
              jsonString(mesh).c_str(), m.cellCount(), kind, order ? "morton" : "given", build.bvhLeafSize, build.bvhWidth,
              start ? "true" : "false", build.bvhStartGridCells, v.pairs / v.queries, v.cells / v.queries, v.pushes / v.queries,
              v.found / v.queries, v.warpPairs / v.warps, v.queries, build.bvhWidth == 4 ? quads.size() : tree.size(),
              build.bvhWidth == 4 ? ""
                                  : (", \"first_leaf_pairs_per_query\": " + std::to_string(v.firstLeafPairs / v.queries)).c_str());
          }
      }
      std::fflush(stdout);
    }
    std::stringstream list(methods);
    std::string name;
    while (std::getline(list, name, ','))
    {
      if (name == "host")
      {
        // The host locator (Kernels/host, no Vulkan): wall time of locate(), its own Morton sort included.
        // Ids: cell ids alone, as the kernels' ids; parametric: with the parametric coordinates too (what
        // the probe filter asks for; Newton in every final cell that is not a tet).
        t0 = std::chrono::steady_clock::now();
        HostLocator host(m);
        const double prepareSeconds = seconds(t0);
        std::vector<std::int64_t> cells(std::max(uniform.size(), random.size()) / 3);
        std::vector<double> pcoords(3 * cells.size());
        auto best = [&](const std::vector<double>& points, bool parametric, bool spatialOrder = false) {
          double fastest = 1e30;
          const std::size_t n = std::min(points.size() / 3, queries);
          for (int r = 0; runQueries && r < repeat; ++r)
          {
            t0 = std::chrono::steady_clock::now();
            host.locate(points.data(), n, cells.data(), parametric ? pcoords.data() : nullptr, spatialOrder);
            fastest = std::min(fastest, seconds(t0));
          }
          return runQueries ? double(n) / fastest : 0.0;
        };
        const double uniformIds = best(uniform, false);
        const HostLocatorStatistics u = HostLocatorInspection::lastStatistics(host);
        const double randomIds = best(random, false);
        const HostLocatorStatistics r = HostLocatorInspection::lastStatistics(host);
        const double randomParametric = best(random, true);
        // The same random points handed over in Morton order, as the probe filter hands them (the sort
        // untimed): what the walk itself achieves, without the locator's own sort and gather.
        std::vector<double> sortedRandom;
        sortedRandom.reserve(random.size());
        for (std::uint32_t i : mortonOrder(std::vector<float>(random.begin(), random.end())))
          sortedRandom.insert(sortedRandom.end(), random.begin() + 3 * i, random.begin() + 3 * i + 3);
        const double sortedRandomIds = best(sortedRandom, false, true);
        std::printf("{\"mesh\": %s, \"cells\": %zu, \"points\": %zu, \"method\": \"host\", \"device\": \"host, %u threads\","
                    " \"path\": \"host\", \"generate_s\": %.3f, \"prepare_s\": %.3f, \"final_bytes\": %zu,"
                    " \"bytes_per_cell\": %.1f, \"uniform_ids_per_s\": %.4g, \"random_ids_per_s\": %.4g, \"random_presorted_ids_per_s\": %.4g,"
                    " \"random_parametric_per_s\": %.4g,"
                    " \"uniform_grid_lookups\": %llu, \"random_grid_lookups\": %llu, \"random_walk_steps\": %llu,"
                    " \"uniform_inside_by_planes\": %llu, \"random_inside_by_planes\": %llu, \"queries\": %zu}\n",
          jsonString(mesh).c_str(), m.cellCount(), m.pointCount(), host.threadCount(), generate, prepareSeconds,
          host.memoryBytes(), double(host.memoryBytes()) / double(m.cellCount()), uniformIds, randomIds, sortedRandomIds,
          randomParametric, static_cast<unsigned long long>(u.gridLookups), static_cast<unsigned long long>(r.gridLookups),
          static_cast<unsigned long long>(r.walkSteps), static_cast<unsigned long long>(u.insideByPlanes),
          static_cast<unsigned long long>(r.insideByPlanes), queries);
        std::fflush(stdout);
        continue;
      }
      const Method method = parseMethod(name);
      // A method that refuses the mesh (an over-shared face, say) prints a row with "error" and the others
      // still run; the exit status is then 3.
      try
      {
        t0 = std::chrono::steady_clock::now();
        Scene scene(device, m, build);
        SceneTuning::setGenericKernels(scene, generic);
        QueryOptions queryOptions = SceneTuning::queryOptions(scene);
        queryOptions.spatialOrder = queryOrder ? QueryOptions::SpatialOrder::Auto : QueryOptions::SpatialOrder::Off;
        if (workgroup)
          queryOptions.workgroupSize = workgroup;
        queryOptions.launches = launches;
        SceneTuning::setQueryOptions(scene, queryOptions);
        const double sceneSeconds = seconds(t0);
        t0 = std::chrono::steady_clock::now();
        scene.prepare(method, Output::Scalar);
        const double prepareSeconds = seconds(t0);
        const MemoryReport memory = scene.memory(method, Output::CellId);
        std::vector<std::int64_t> cells(std::max(uniform.size(), random.size()) / 3);
        std::vector<float> values(cells.size());
        // Rates from the host's wall time around each submission (lastKernelSeconds) and, in gpu, from the
        // device's timestamps (lastGpuSeconds; 0 without them): the gap is submission and wake-up.
        double gpuIds[2] = { 0, 0 };
        // The ids rates of the whole call (the host's conversion, upload, readback and renumbering around
        // the submission; one launch's share of it), and the host's own seconds in it: what a caller sees.
        double callIds[2] = { 0, 0 }, hostSeconds[2] = { 0, 0 };
        auto best = [&](const std::vector<double>& points, bool scalar, double* gpuRate = nullptr,
                      double* callRate = nullptr, double* hostPart = nullptr) {
          if (!runQueries)
            return 0.0;
          double fastest = 1e30, fastestGpu = 1e30, fastestCall = 1e30, leastHost = 1e30;
          const std::size_t n = std::min(points.size() / 3, queries);
          for (int r = 0; r < repeat; ++r)
          {
            const auto callStart = std::chrono::steady_clock::now();
            if (scalar)
              scene.sample(method, points.data(), n, values.data());
            else
              scene.locate(method, points.data(), n, cells.data());
            const double call = seconds(callStart);
            const unsigned launches = SceneTuning::queryOptions(scene).launches;
            const double host = call - launches * scene.lastKernelSeconds();
            fastestCall = std::min(fastestCall, host + scene.lastKernelSeconds());
            leastHost = std::min(leastHost, host);
            fastest = std::min(fastest, scene.lastKernelSeconds());
            if (scene.lastGpuSeconds() > 0)
              fastestGpu = std::min(fastestGpu, scene.lastGpuSeconds());
          }
          if (gpuRate)
            *gpuRate = fastestGpu < 1e30 ? double(n) / fastestGpu : 0.0;
          if (callRate)
            *callRate = double(n) / fastestCall;
          if (hostPart)
            *hostPart = leastHost;
          return double(n) / fastest;
        };
        // Untimed queries first: a GPU idles at a low clock and takes a while under load to raise it.
        for (auto w = std::chrono::steady_clock::now(); runQueries && seconds(w) < warmupSeconds;)
          scene.locate(method, random.data(), std::min(random.size() / 3, queries), cells.data());
        // The timed ids checked: how many are not the cell the point was made in (uniform: query i is cell
        // i's centre), how many of those the answered cell does not hold either (the point as the device
        // sees it, in float, within 1e-4 of the cell's parametric domain: on the order of a float's
        // rounding on these cells), and the deepest outside such an answer was. A random point near a
        // shared face, rounded to float, may rightly land in the neighbour. -1 where not checked
        // (--same-point, --no-queries). So a rate is never of wrong answers.
        struct IdCheck
        {
          std::int64_t differ = -1, wrong = -1;
          double worstMargin = 0;
          std::string fields(const char* set) const
          {
            char text[160];
            std::snprintf(text, sizeof text, ", \"%s_ids_differ\": %lld, \"%s_ids_wrong\": %lld, \"%s_worst_margin\": %.3g",
              set, static_cast<long long>(differ), set, static_cast<long long>(wrong), set, worstMargin);
            return text;
          }
        };
        auto checkIds = [&](const std::vector<double>& points, const std::vector<std::int64_t>* expected,
                          const char* set) {
          IdCheck check;
          if (!runQueries)
            return check;
          check.differ = check.wrong = 0;
          const std::size_t n = std::min(points.size() / 3, queries);
          for (std::size_t i = 0; i < n; ++i)
          {
            if (cells[i] == (expected ? (*expected)[i] : std::int64_t(i)))
              continue;
            ++check.differ;
            double margin = -std::numeric_limits<double>::infinity();
            if (cells[i] >= 0 && std::size_t(cells[i]) < m.cellCount())
            {
              const double seen[3] = { double(float(points[3 * i])), double(float(points[3 * i + 1])),
                double(float(points[3 * i + 2])) };
              reference::CellLocation location;
              reference::evaluatePosition(m, std::size_t(cells[i]), seen, location);
              margin = location.margin;
            }
            check.worstMargin = std::min(check.worstMargin, margin);
            if (!(margin >= -1e-4) && ++check.wrong <= 3) // the first few on stderr, to reproduce them
              std::fprintf(stderr, "rqv-bench-kernels: %s, %s query %zu at (%.9g, %.9g, %.9g): cell %lld, made in %lld, %.3g outside it\n",
                name.c_str(), set, i, points[3 * i], points[3 * i + 1], points[3 * i + 2],
                static_cast<long long>(cells[i]), static_cast<long long>(expected ? (*expected)[i] : std::int64_t(i)), -margin);
          }
          return check;
        };
        const double uniformIds = best(uniform, false, &gpuIds[0], &callIds[0], &hostSeconds[0]);
        const IdCheck uniformCheck = samePoint ? IdCheck() : checkIds(uniform, nullptr, "uniform");
        const bool uniformOrdered = SceneTuning::lastQueriesOrdered(scene); // the library's choice for these points
        // The timed scalars against the mesh's own interpolation in double at the point's cell and
        // parametric coordinates (uniform: cell i's centre): the largest difference, relative to the
        // scalars' range; -1 where not checked (--same-point, --no-queries).
        auto scalarError = [&](const std::vector<double>& points, const std::vector<std::int64_t>* madeIn,
                             const std::vector<double>* pcoords) {
          const std::size_t n = std::min(points.size() / 3, queries);
          if (!runQueries || m.scalars.empty())
            return -1.0;
          const auto [lo, hi] = std::minmax_element(m.scalars.begin(), m.scalars.end());
          const double range = std::max(double(*hi - *lo), 1e-30);
          double worst = 0;
          for (std::size_t i = 0; i < n; ++i)
          {
            reference::CellLocation location;
            location.cell = madeIn ? (*madeIn)[i] : std::int64_t(i);
            const CellType type = m.cellType(std::size_t(location.cell));
            if (pcoords)
              std::copy_n(&(*pcoords)[3 * i], 3, location.pcoords);
            else
              reference::parametricCenter(type, location.pcoords);
            reference::shapeFunctions(type, location.pcoords, location.weights);
            const double expected = reference::interpolateScalars(m, location);
            worst = std::max(worst, std::abs(double(values[i]) - expected) / range);
          }
          return worst;
        };
        const double uniformScalars = best(uniform, true);
        const double uniformScalarError = samePoint ? -1.0 : scalarError(uniform, nullptr, nullptr);
        const double randomIds = best(random, false, &gpuIds[1], &callIds[1], &hostSeconds[1]);
        const IdCheck randomCheck = checkIds(random, &randomCells, "random");
        const bool randomOrdered = SceneTuning::lastQueriesOrdered(scene);
        const double randomScalars = best(random, true);
        const double randomScalarError = scalarError(random, &randomCells, &randomPcoords);
        // --both-orders: the ids of both point sets again, in the order given and in the query order
        // (forced, even for the uniform points the default leaves as given) by turns, on the same scene and
        // warm device, the best of each; the row's rates above stay the default's.
        // Two query options by turns on this scene, twice, the best ids rates of each (the host's and the
        // device's) for `points`; the scene's own options are set back after.
        struct TurnRates
        {
          double rate[2] = { 0, 0 }, gpu[2] = { 0, 0 };
        };
        auto byTurns = [&](const std::vector<double>& points, const QueryOptions (&arms)[2]) {
          const QueryOptions kept = SceneTuning::queryOptions(scene);
          TurnRates r;
          for (int round = 0; round < 2; ++round)
            for (int arm = 0; arm < 2; ++arm)
            {
              SceneTuning::setQueryOptions(scene, arms[arm]);
              double gpu = 0;
              r.rate[arm] = std::max(r.rate[arm], best(points, false, &gpu));
              r.gpu[arm] = std::max(r.gpu[arm], gpu);
            }
          SceneTuning::setQueryOptions(scene, kept);
          return r;
        };
        std::string orders;
        if (bothOrders && runQueries)
        {
          const struct
          {
            const char* name;
            const std::vector<double>* points;
          } sets[2] = { { "uniform", &uniform }, { "random", &random } };
          QueryOptions arms[2] = { queryOptions, queryOptions }; // given, ordered
          arms[0].spatialOrder = QueryOptions::SpatialOrder::Off;
          arms[1].spatialOrder = QueryOptions::SpatialOrder::Always;
          for (const auto& set : sets)
          {
            const TurnRates r = byTurns(*set.points, arms);
            char text[256];
            std::snprintf(text, sizeof text,
              ", \"%s_given_ids_per_s\": %.4g, \"%s_given_gpu_ids_per_s\": %.4g, \"%s_ordered_ids_per_s\": %.4g, \"%s_ordered_gpu_ids_per_s\": %.4g",
              set.name, r.rate[0], set.name, r.gpu[0], set.name, r.rate[1], set.name, r.gpu[1]);
            orders += text;
          }
          queryOptions.spatialOrder = QueryOptions::SpatialOrder::Auto; // the default again, for --stages
          SceneTuning::setQueryOptions(scene, queryOptions);
        }
        // --stages: the ids of both point sets with the kernel stopped after each stage (reading the point;
        // bvh: its start pair, the traversal without cell tests), the best of each, in the default order;
        // the differences between stages say where a query's time goes.
        if (stages && runQueries)
        {
          const QueryOptions kept = SceneTuning::queryOptions(scene);
          std::vector<QueryOptions::Stage> list = { QueryOptions::Stage::ReadPoint };
          if (method == Method::Bvh)
            list.insert(list.end(), { QueryOptions::Stage::Start, QueryOptions::Stage::Boxes });
          for (const QueryOptions::Stage stage : list)
          {
            QueryOptions staged = kept;
            staged.stage = stage;
            SceneTuning::setQueryOptions(scene, staged);
            for (const auto& [setName, points] : { std::make_pair("uniform", &uniform), std::make_pair("random", &random) })
            {
              double gpu = 0;
              const double rate = best(*points, false, &gpu);
              char text[160];
              std::snprintf(text, sizeof text, ", \"%s_%s_ids_per_s\": %.4g, \"%s_%s_gpu_ids_per_s\": %.4g", setName,
                stageName(stage), rate, setName, stageName(stage), gpu);
              orders += text;
            }
          }
          SceneTuning::setQueryOptions(scene, kept);
        }
        // --batches: per batch size, the device's seconds (best of --repeat) for the uniform ids, real and at
        // one point, by stage (bvh: whole and to the first leaf; the others: whole and the point read).
        if (!batches.empty() && runQueries)
        {
          const QueryOptions kept = SceneTuning::queryOptions(scene);
          const std::vector<double> onePoint = allAtMiddlePoint(uniform);
          const std::vector<QueryOptions::Stage> timedStages = method == Method::Bvh
            ? std::vector<QueryOptions::Stage>{ QueryOptions::Stage::Full, QueryOptions::Stage::Boxes }
            : std::vector<QueryOptions::Stage>{ QueryOptions::Stage::Full, QueryOptions::Stage::ReadPoint };
          orders += ", \"batches\": [";
          for (std::size_t b = 0; b < batches.size(); ++b)
          {
            const std::size_t n = std::min(batches[b], uniform.size() / 3);
            char text[320];
            std::snprintf(text, sizeof text, "%s{\"points\": %zu", b ? ", " : "", n);
            orders += text;
            for (const auto& [setName, points] : { std::make_pair("uniform", &uniform), std::make_pair("same", static_cast<const std::vector<double>*>(&onePoint)) })
              for (const QueryOptions::Stage stage : timedStages)
              {
                QueryOptions staged = kept;
                staged.stage = stage;
                SceneTuning::setQueryOptions(scene, staged);
                double fastest = 1e30;
                for (int r = 0; r < repeat; ++r)
                {
                  scene.locate(method, points->data(), n, cells.data());
                  fastest = std::min(fastest, scene.lastGpuSeconds() > 0 ? scene.lastGpuSeconds() : scene.lastKernelSeconds());
                }
                std::snprintf(text, sizeof text, ", \"%s_%s_s\": %.4g", setName, stageName(stage), fastest);
                orders += text;
              }
            orders += "}";
          }
          orders += "]";
          SceneTuning::setQueryOptions(scene, kept);
        }
        // The row's other fields: bvh's stack entries an invocation in shared memory (0: local), as
        // specialised; the launches a submission; the answers' checks; the whole calls' rates.
        std::string checkFields = ", \"launches\": " + std::to_string(SceneTuning::queryOptions(scene).launches) +
          uniformCheck.fields("uniform") + randomCheck.fields("random");
        {
          char text[320];
          std::snprintf(text, sizeof text,
            ", \"uniform_call_ids_per_s\": %.4g, \"random_call_ids_per_s\": %.4g, \"uniform_host_s\": %.4g, \"random_host_s\": %.4g"
            ", \"uniform_scalar_error\": %.3g, \"random_scalar_error\": %.3g",
            callIds[0], callIds[1], hostSeconds[0], hostSeconds[1], uniformScalarError, randomScalarError);
          checkFields += text;
        }
        // Where the final bytes go: each buffer the method's queries read, by name.
        std::string buffers = ", \"buffers\": {";
        for (const auto& [bufferName, bytes] : memory.buffers)
          buffers += (buffers.back() == '{' ? "" : ", ") + jsonString(bufferName) + ": " + std::to_string(bytes);
        checkFields += buffers + "}";
        std::printf("{\"mesh\": %s, \"cells\": %zu, \"points\": %zu, \"method\": %s, \"device\": %s, \"path\": %s,"
                    " \"presplit\": %s, \"bvh_leaf\": %u, \"bvh_width\": %u, \"bvh_start_grid\": %s, \"tet_corners\": %s, \"workgroup\": %u, \"same_point\": %s, \"query_order\": %s, \"uniform_ordered\": %s, \"random_ordered\": %s, \"generic\": %s, \"generate_s\": %.3f, \"scene_s\": %.3f, \"prepare_s\": %.3f,"
                    " \"final_bytes\": %llu, \"peak_bytes\": %llu, \"bytes_per_cell\": %.1f,"
                    " \"faces\": %zu, \"nonplanar_quads\": %zu,"
                    " \"uniform_ids_per_s\": %.4g, \"uniform_scalars_per_s\": %.4g,"
                    " \"random_ids_per_s\": %.4g, \"random_scalars_per_s\": %.4g,"
                    " \"uniform_gpu_ids_per_s\": %.4g, \"random_gpu_ids_per_s\": %.4g, \"queries\": %zu%s}\n",
          jsonString(mesh).c_str(), m.cellCount(), m.pointCount(), jsonString(name).c_str(),
          jsonString(device->info().describe()).c_str(), jsonString(rayPathName(device->rayPath())).c_str(),
          build.presplit ? "true" : "false", build.bvhLeafSize, build.bvhWidth, build.bvhStartGrid ? "true" : "false", build.tetCorners ? "true" : "false", SceneTuning::queryOptions(scene).workgroupSize, samePoint ? "true" : "false", queryOrder ? "true" : "false", uniformOrdered ? "true" : "false", randomOrdered ? "true" : "false", generic ? "true" : "false", generate, sceneSeconds, prepareSeconds,
          static_cast<unsigned long long>(memory.finalBytes), static_cast<unsigned long long>(memory.peakBytes),
          memory.bytesPerCell(), scene.statistics().boundaryFaces + scene.statistics().interiorFaces,
          scene.statistics().nonPlanarQuads, uniformIds, uniformScalars, randomIds, randomScalars, gpuIds[0], gpuIds[1],
          queries, (orders + checkFields + extra).c_str());
        std::fflush(stdout);
      }
      catch (const std::exception& e)
      {
        std::printf("{\"mesh\": %s, \"cells\": %zu, \"points\": %zu, \"method\": %s, \"error\": %s}\n",
          jsonString(mesh).c_str(), m.cellCount(), m.pointCount(), jsonString(name).c_str(),
          jsonString(e.what()).c_str());
        std::fflush(stdout);
        std::cerr << "rqv-bench-kernels: " << name << ": " << e.what() << "\n";
        failures++;
      }
    }
  }
  catch (const std::exception& e)
  {
    std::cerr << "rqv-bench-kernels: " << e.what() << "\n";
    return 1;
  }
  return failures ? 3 : 0;
}
