// HostLocator's walk: the cell tests, the steps from cell to neighbour, and the batches of interleaved
// walks across the host's threads. Its construction is in HostLocatorBuild.cpp.
#include "Kernels/host/HostLocator.h"

#include "Kernels/CellTopology.h"
#include "Kernels/Morton.h"
#include "Kernels/ParallelRanges.h"
#include "Kernels/Prefetch.h"
#include "Kernels/host/HostLocatorMath.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <thread>

namespace rqv
{

using namespace host;

namespace
{

// The walk's guess at the way out where a cell's limit is too large to decide it (strongly warped faces):
// this far beyond a face's own plane (in units of the face's size), the point is taken to be outside; the
// walk's last test checks the guess.
constexpr double kClearExit = 0.05;

// Below this many points a batch is not worth a thread.
constexpr std::size_t kPointsPerThread = 4096;

} // namespace

int parametricConstraints(CellType type, const double pc[3], double c[6])
{
  const double r = pc[0], s = pc[1], t = pc[2];
  switch (type)
  {
    case CellType::Tetra:
      c[0] = r, c[1] = s, c[2] = t, c[3] = 1 - r - s - t;
      return 4;
    case CellType::Wedge:
      c[0] = r, c[1] = s, c[2] = 1 - r - s, c[3] = t, c[4] = 1 - t;
      return 5;
    case CellType::Pyramid:
    case CellType::Hexahedron:
      c[0] = r, c[1] = 1 - r, c[2] = s, c[3] = 1 - s, c[4] = t, c[5] = 1 - t;
      return 6;
  }
  return 0;
}

int constraintCount(CellType type)
{
  const double centre[3] = { 0.25, 0.25, 0.25 };
  double unused[6];
  return parametricConstraints(type, centre, unused);
}

int constraintFace(CellType type, int constraint)
{
  // Read off VTK's face lists (CellTopology.cpp) and parametric vertices; TestHostLocator checks them.
  static const int tet[4] = { 2, 0, 3, 1 };
  static const int wedge[5] = { 4, 2, 3, 0, 1 };
  static const int pyramid[6] = { 4, 2, 1, 3, 0, -1 };
  static const int hex[6] = { 0, 1, 2, 3, 4, 5 };
  switch (type)
  {
    case CellType::Tetra: return tet[constraint];
    case CellType::Wedge: return wedge[constraint];
    case CellType::Pyramid: return pyramid[constraint];
    case CellType::Hexahedron: return hex[constraint];
  }
  return -1;
}

// A step record's neighbour slot of each face of its cell type (tet, wedge, hex; by CellType):
// constraintFace's inverse, derived from it so that the two cannot disagree.
const std::array<std::array<int, 6>, 9> kStepFaceSlot = [] {
  std::array<std::array<int, 6>, 9> slot{};
  for (CellType type : { CellType::Tetra, CellType::Wedge, CellType::Hexahedron })
  {
    for (int k = 0; k < constraintCount(type); ++k)
      slot[std::size_t(type)][std::size_t(constraintFace(type, k))] = k;
  }
  return slot;
}();

std::uint32_t HostLocator::neighbourOf(std::size_t localCell, int face) const
{
  if (walkedAsTet(localCell))
  {
    const TetStep& step = tetSteps_[localCell].tet;
    return step.neighbour[kStepFaceSlot[step.type][std::size_t(face)]];
  }
  return planesRecord(localCell).neighbour[face];
}

std::size_t HostLocator::seedBin(const double p[3]) const
{
  std::size_t index[3];
  for (int a = 0; a < 3; ++a)
  {
    const double u = (p[a] - seedLo_[a]) * seedScale_[a];
    index[a] = u > 0 ? std::min(static_cast<std::size_t>(u), std::size_t(seedResolution_[a] - 1)) : 0;
  }
  return index[0] + std::size_t(seedResolution_[0]) * (index[1] + std::size_t(seedResolution_[1]) * index[2]);
}

std::int64_t HostLocator::neighbour(std::size_t cell, int face) const
{
  const std::uint32_t n = neighbourOf(localCell_[cell], face);
  return n == kNone ? -1 : static_cast<std::int64_t>(originalCell_[n]);
}

bool HostLocator::test(std::size_t cell, const double p[3], reference::CellLocation& where, int& exitFace) const
{
  exitFace = -1;
  if (flags_[cell] & kDegenerate)
    return false;
  const CellType type = mesh_.cellType(cell);
  const bool solvedInFrame = type == CellType::Tetra || (flags_[cell] & kAffine);
  if (solvedInFrame)
  {
    // A tet: the reference's barycentric solve, without its per-call volume check (done once, above). An
    // affine hex or wedge: the same solve in its frame is the exact inverse (isAffine), no Newton.
    solveInFrame(mesh_, cell, frameAxes(type), p, where.pcoords);
    if (!std::isfinite(where.pcoords[0] + where.pcoords[1] + where.pcoords[2]))
      return false;
  }
  else
  {
    double pts[8][3]; // gathered once for the affine start and Newton
    reference::gatherPoints(mesh_, cell, pts);
    double guess[3];
    const bool guessed = affineGuess(type, pts, p, guess);
    if (reference::evaluateSoundPosition(type, pts, cell, p, where, guessed ? guess : nullptr))
      return true;
    if (!std::isfinite(where.margin)) // Newton failed: no direction
      return false;
  }

  double constraints[6];
  const int n = parametricConstraints(type, where.pcoords, constraints);
  int worst = -1;
  double margin = std::numeric_limits<double>::infinity();
  for (int k = 0; k < n; ++k)
    if (constraints[k] < margin) // NaN never is: no direction
      margin = constraints[k], worst = k;
  if (solvedInFrame && margin >= -reference::kInsideTolerance)
  {
    where.cell = static_cast<std::int64_t>(cell);
    where.margin = margin;
    return true;
  }
  // Leave by the most violated constraint's face; beyond the pyramid's apex, by the next most violated.
  if (worst >= 0 && constraintFace(type, worst) < 0)
  {
    worst = -1;
    margin = 0;
    for (int k = 0; k < n; ++k)
      if (constraintFace(type, k) >= 0 && constraints[k] < margin)
        margin = constraints[k], worst = k;
  }
  if (worst >= 0)
    exitFace = constraintFace(type, worst);
  return false;
}

bool HostLocator::affineGuess(CellType type, const double pts[8][3], const double p[3], double pcoords[3])
{
  // The cell's map taken as affine from vertex 0 along its three parametric axes (hex, pyramid: vertices
  // 1, 3, 4; wedge: 1, 2, 3): exact for parallelepipeds, where Newton then converges in one step, and
  // close for mildly distorted cells.
  const int axes[3] = { 1, type == CellType::Wedge ? 2 : 3, type == CellType::Wedge ? 3 : 4 };
  solveInFrame(pts, axes, p, pcoords);
  for (int a = 0; a < 3; ++a)
    if (!(pcoords[a] > -1 && pcoords[a] < 2)) // far off (or NaN): the centre is the better start
      return false;
  return true;
}

inline HostLocator::PlaneVerdict HostLocator::planeTest(const FacePlanes& planes, const float q[3], float threshold)
{
  PlaneVerdict verdict{ -1, planes.limit > 0 };
  float farthest = threshold;
  for (int f = 0; f < 6; ++f)
  {
    const float beyond = planes.normal[f][0] * q[0] + planes.normal[f][1] * q[1] + planes.normal[f][2] * q[2] - planes.offset[f];
    if (beyond > farthest)
      farthest = beyond, verdict.exitFace = f;
    verdict.inside = verdict.inside && beyond < 0;
  }
  return verdict;
}

bool HostLocator::outsideByPlanes(std::size_t cell, const double xyz[3]) const
{
  const std::size_t local = localCell_[cell];
  if (walkedAsTet(local))
    return false; // a tet's step decides exactly, without planes
  const FacePlanes& planes = planesRecord(local);
  const float q[3] = { float(xyz[0] - origin_[0]), float(xyz[1] - origin_[1]), float(xyz[2] - origin_[2]) };
  return planeTest(planes, q, std::abs(planes.limit)).exitFace >= 0;
}

HostLocator::Step HostLocator::walkStep(std::int64_t& current, const double p[3], reference::CellLocation& where,
  bool parametric, HostLocatorStatistics& statistics) const
{
  ++statistics.walkSteps;
  if (walkedAsTet(std::size_t(current)))
  {
    // The whole step from the cell's record, in double.
    const TetStep& s = tetSteps_[std::size_t(current)].tet;
    const double d[3] = { p[0] - s.origin[0], p[1] - s.origin[1], p[2] - s.origin[2] };
    double b[4], constraints[6];
    for (int k = 0; k < 3; ++k)
      b[k] = s.inverse[3 * k] * d[0] + s.inverse[3 * k + 1] * d[1] + s.inverse[3 * k + 2] * d[2];
    // A tet's constraints are its barycentrics; an affine hex's or wedge's, those of its exact parametric
    // coordinates.
    const double* c = b;
    int n = 4;
    if (allTets_ || s.type == std::uint32_t(CellType::Tetra))
    {
      b[3] = 1.0 - b[0] - b[1] - b[2];
      if (!(b[3] == b[3])) // a degenerate tet: no direction
        return Step::Lost;
    }
    else
    {
      n = parametricConstraints(CellType(s.type), b, constraints);
      c = constraints;
    }
    int worst = 0;
    for (int k = 1; k < n; ++k)
      if (c[k] < c[worst])
        worst = k;
    if (c[worst] >= -reference::kInsideTolerance)
    {
      for (int a = 0; a < 3; ++a)
        where.pcoords[a] = b[a];
      ++statistics.walked;
      return Step::Found;
    }
    return stepTo(current, s.neighbour[worst]);
  }
  {
    // The float planes: plainly beyond a face, leave by it without gathering the cell's points. Above the
    // record's limit the point is outside (FacePlanes); where the limit is large (strongly warped faces)
    // a guess decides instead, which the walk's last test checks: kClearExit beyond the face's own plane,
    // which lies up to half the limit above the stored one (a face's corners span at most the limit).
    // (Guessing from the stored plane alone leaves cells that hold the point: more steps on warped hexes.)
    const FacePlanes& planes = planesRecord(std::size_t(current));
    const float q[3] = { float(p[0]), float(p[1]), float(p[2]) };
    const float limit = std::abs(planes.limit);
    const PlaneVerdict verdict = planeTest(planes, q, std::min(limit, float(kClearExit) + 0.5f * limit));
    if (verdict.exitFace >= 0)
      return stepTo(current, planes.neighbour[verdict.exitFace]);
    if (verdict.inside && !parametric)
    {
      // In the cell beyond doubt (planesOf), and only its id was asked for: no Newton.
      ++statistics.walked;
      ++statistics.insideByPlanes;
      return Step::Found;
    }
  }
  return Step::Exact;
}

HostLocator::Step HostLocator::exactStep(std::int64_t& current, const double p[3], reference::CellLocation& where,
  HostLocatorStatistics& statistics) const
{
  int exit = -1;
  if (test(std::size_t(current), p, where, exit))
  {
    ++statistics.walked;
    return Step::Found;
  }
  return stepTo(current, exit < 0 ? kNone : neighbourOf(std::size_t(current), exit));
}

HostLocator::Step HostLocator::stepTo(std::int64_t& current, std::uint32_t next)
{
  current = next == kNone ? -1 : std::int64_t(next);
  return next == kNone ? Step::Lost : Step::Moved;
}

void HostLocator::locateSequence(const double* xyz, std::size_t count, std::int64_t* cells, double* pcoords,
  std::uint32_t* localCells, HostLocatorStatistics& total, WalkStart& start) const
{
  // Counted here and added once: the threads' totals share a cache line, which every step's count would
  // otherwise pass between the cores.
  HostLocatorStatistics statistics;
  // A walk only pays while points are near each other: beyond a few bins the grid is quicker.
  const double* bin = grid_.binSize();
  const double jump = 4 * std::max({ bin[0], bin[1], bin[2] });
  // Each point's seed bin first; a point's seed is prefetched 16 points before its walk begins.
  std::vector<std::uint32_t> bins(seeds_.empty() ? 0 : count);
  for (std::size_t i = 0; i < bins.size(); ++i)
  {
    const double q[3] = { xyz[3 * i] - origin_[0], xyz[3 * i + 1] - origin_[1], xyz[3 * i + 2] - origin_[2] };
    bins[i] = static_cast<std::uint32_t>(seedBin(q));
  }
  // The record every step reads (128 bytes either kind; every cell has one). A record is nearly always a
  // cache miss (the walks' cells are near each other in memory, not next to each other), so several walks
  // take turns, a step each, and each step prefetches the record its walk reads next: the misses of
  // kLanes walks overlap instead of stalling one after another. Without seeds (while they are being
  // built) each walk starts from the last one's cell, so one walk runs at a time.
  const char* records = !tetSteps_.empty() ? reinterpret_cast<const char*>(tetSteps_.data())
                                           : reinterpret_cast<const char*>(facePlanes_.data());
  const std::size_t recordBytes = !tetSteps_.empty() ? sizeof(CellStep) : sizeof(FacePlanes);
  auto prefetchRecord = [&](std::int64_t cell) {
    prefetchLine(records + recordBytes * std::size_t(cell));
    prefetchLine(records + recordBytes * std::size_t(cell) + 64);
  };
  struct Lane
  {
    std::size_t index;
    std::int64_t current;
    int steps;
    int gather; // 0: the next turn steps; 1 to 3: the exact test's reads are being fetched
    double p[3];
    reference::CellLocation where;
    WalkStart last;
  };
  const int laneCount = bins.empty() ? 1 : kLanes;
  Lane lanes[kLanes];
  for (Lane& lane : lanes)
    lane.last = start;
  auto finish = [&](Lane& lane, std::int64_t found) {
    const std::size_t i = lane.index;
    // The mesh's id from the record the walk's last step read (in cache), not from originalCell_ (a miss).
    std::uint32_t meshCell = 0;
    if (found >= 0)
      std::memcpy(&meshCell, records + recordBytes * std::size_t(found) + offsetof(FacePlanes, meshCell), sizeof meshCell);
    cells[i] = found >= 0 ? std::int64_t(meshCell) : -1;
    if (localCells)
      localCells[i] = found >= 0 ? std::uint32_t(found) : kNoCell;
    if (pcoords)
      for (int a = 0; a < 3; ++a)
        pcoords[3 * i + a] = found >= 0 ? lane.where.pcoords[a] : 0.0;
    if (found >= 0)
    {
      lane.last.cell = found;
      for (int a = 0; a < 3; ++a) // (std::copy here was a call to memmove a point)
        lane.last.point[a] = lane.p[a];
      start = lane.last;
    }
  };
  auto fromGrid = [&](Lane& lane) { // where no walk can take the point: the reference's grid
    ++statistics.gridLookups;
    lane.where = grid_.locate(lane.p);
    finish(lane, lane.where.cell);
  };
  // Gives a lane the next point whose walk has a start; points without one are answered here. False when
  // no points are left.
  std::size_t next = 0;
  auto begin = [&](Lane& lane) {
    while (next < count)
    {
      const std::size_t i = next++;
      if (!bins.empty() && i + 16 < count)
        prefetchLine(&seeds_[bins[i + 16]]);
      lane.index = i;
      lane.where = reference::CellLocation{};
      for (int a = 0; a < 3; ++a)
        lane.p[a] = xyz[3 * i + a] - origin_[a];
      const double* p = lane.p;
      if (!(std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2])))
      {
        finish(lane, -1);
        continue;
      }
      std::int64_t current = lane.last.cell;
      const double fromLast = current < 0 ? HUGE_VAL
        : std::max({ std::abs(p[0] - lane.last.point[0]), std::abs(p[1] - lane.last.point[1]), std::abs(p[2] - lane.last.point[2]) });
      // Start from the lane's last cell found if it is nearer than the seed grid's bin centre, else from the seed.
      const std::uint32_t seed = bins.empty() || fromLast < 0.5 * seedEdge_ ? kNone : seeds_[bins[i]];
      if (seed != kNone)
        current = static_cast<std::int64_t>(seed);
      else if (fromLast > jump)
        current = -1;
      if (current < 0)
      {
        fromGrid(lane);
        continue;
      }
      lane.current = current;
      lane.steps = 0;
      lane.gather = 0;
      prefetchRecord(current);
      return true;
    }
    return false;
  };
  int live = 0;
  while (live < laneCount && begin(lanes[live]))
    ++live;
  while (live > 0)
    for (int k = 0; k < live;)
    {
      Lane& lane = lanes[k];
      Step step;
      if (lane.gather == 0)
        step = walkStep(lane.current, lane.p, lane.where, pcoords != nullptr, statistics);
      else if (lane.gather < 3)
      {
        // The exact test reads the cell's points through its offset and point ids: three dependent misses,
        // each prefetched a turn ahead (the offset when the planes could not tell, then the ids, then the
        // points), so that they too overlap the other walks' steps.
        const std::int64_t* ids = mesh_.cellPoints(std::size_t(lane.current));
        if (lane.gather == 1)
        {
          prefetchLine(ids);
          prefetchLine(ids + 7);
        }
        else
          for (int i = 0; i < mesh_.cellSize(std::size_t(lane.current)); ++i)
            prefetchLine(&mesh_.points[3 * std::size_t(ids[i])]);
        ++lane.gather;
        ++k;
        continue;
      }
      else
      {
        lane.gather = 0;
        step = exactStep(lane.current, lane.p, lane.where, statistics);
      }
      if (step == Step::Exact)
      {
        prefetchLine(&mesh_.cellOffsets[std::size_t(lane.current)]);
        lane.gather = 1;
        ++k;
        continue;
      }
      if (step == Step::Moved && ++lane.steps < kMaxWalkSteps)
      {
        prefetchRecord(lane.current);
        ++k;
        continue;
      }
      if (step == Step::Found)
        finish(lane, lane.current);
      else
        fromGrid(lane);
      if (begin(lane))
        ++k;
      else
        lanes[k] = lanes[--live]; // retired: the last live lane takes its place
    }
  statistics.points = count;
  total.add(statistics);
}

void HostLocator::locate(const double* xyz, std::size_t count, std::int64_t* cells, double* pcoords, bool spatialOrder,
  std::uint32_t* localCells)
{
  const unsigned threads = static_cast<unsigned>(std::min<std::size_t>(threads_, std::max<std::size_t>(1, count / kPointsPerThread)));
  // Buckets along the Morton curve over the grid's bounds (Kernels/Morton.h, mortonBucketOrder).
  std::vector<std::uint32_t> order;
  if (!spatialOrder && count >= kPointsPerThread && count <= std::numeric_limits<std::uint32_t>::max())
  {
    const Bounds& b = grid_.bounds();
    double lo[3], scale[3];
    for (int a = 0; a < 3; ++a)
    {
      lo[a] = origin_[a] + b.lo[a];
      scale[a] = b.extent(a) > 0 ? 1.0 / b.extent(a) : 0.0;
    }
    std::vector<std::uint32_t> buckets;
    std::vector<std::vector<std::uint32_t>> counts;
    order.resize(count);
    mortonBucketOrder(xyz, count, lo, scale, mortonBucketBits(count), order.data(), nullptr, buckets, counts, threads);
  }
  std::vector<HostLocatorStatistics> perThread(threads);
  parallelRanges(count, threads, [&](unsigned t, std::size_t begin, std::size_t end) {
    WalkStart start;
    if (order.empty())
    {
      locateSequence(xyz + 3 * begin, end - begin, cells + begin, pcoords ? pcoords + 3 * begin : nullptr,
        localCells ? localCells + begin : nullptr, perThread[t], start);
      return;
    }
    // In sorted order through blocks small enough for L2: gathering the points first and scattering the
    // answers after keeps those random accesses out of the walk, where each would stall it.
    constexpr std::size_t kBlock = 2048;
    std::vector<double> blockPoints(3 * kBlock), blockPcoords(pcoords ? 3 * kBlock : 0);
    std::vector<std::int64_t> blockCells(kBlock);
    std::vector<std::uint32_t> blockLocal(localCells ? kBlock : 0);
    for (std::size_t first = begin; first < end; first += kBlock)
    {
      const std::size_t n = std::min(kBlock, end - first);
      const std::uint32_t* ids = order.data() + first;
      // Reads and writes at random: each fetched 16 points ahead, so that several are in flight.
      constexpr std::size_t kAhead = 16;
      for (std::size_t k = 0; k < n; ++k)
      {
        if (k + kAhead < n)
          prefetchLine(xyz + 3 * std::size_t(ids[k + kAhead]));
        for (int a = 0; a < 3; ++a)
          blockPoints[3 * k + a] = xyz[3 * std::size_t(ids[k]) + a];
      }
      locateSequence(blockPoints.data(), n, blockCells.data(), pcoords ? blockPcoords.data() : nullptr,
        localCells ? blockLocal.data() : nullptr, perThread[t], start);
      for (std::size_t k = 0; k < n; ++k)
      {
        if (k + kAhead < n)
          prefetchLine(cells + ids[k + kAhead]);
        cells[ids[k]] = blockCells[k];
      }
      if (localCells)
        for (std::size_t k = 0; k < n; ++k)
          localCells[ids[k]] = blockLocal[k];
      if (pcoords)
        for (std::size_t k = 0; k < n; ++k)
        {
          if (k + kAhead < n)
            prefetchLine(pcoords + 3 * std::size_t(ids[k + kAhead]));
          for (int a = 0; a < 3; ++a)
            pcoords[3 * std::size_t(ids[k]) + a] = blockPcoords[3 * k + a];
        }
    }
  });
  statistics_ = HostLocatorStatistics{};
  statistics_.sorted = !order.empty();
  for (const HostLocatorStatistics& s : perThread)
    statistics_.add(s);
}

} // namespace rqv
