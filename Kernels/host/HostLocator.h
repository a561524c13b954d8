// Point location on the host's own threads, without Vulkan ("host" in the locator and the probe filter).
//
// For machines whose only Vulkan device is a CPU (lavapipe: its ray queries cap near 1.4 M/s, so every
// ray-query method is slower there than plain C++) or that have no Vulkan device at all. A batch of points
// is put in buckets along the Morton curve, split into one contiguous range per thread and gathered in
// blocks.
// Within a range each point walks across shared faces from the nearer of its lane's last cell and the cell
// a seed grid of four bins a cell keeps for the point's bin. Eight walks (lanes) take turns a step at a
// time, each step prefetching what its walk reads next, so that their cache misses overlap.
// In a mesh of all or mostly tets a step into a tet is the whole barycentric test in double from its
// 128-byte record; any other cell's 128-byte record holds its float face planes, which decide alone where
// a point is plainly outside and, where only cell ids are asked for, where it is inside beyond doubt;
// elsewhere the reference's own test in double (Kernels/reference) accepts the cell. A point the walk cannot
// reach (no start near it, a boundary in the way on a non-convex mesh, a degenerate cell, a face shared by
// more than two cells, too many steps) is located by the CPU reference's grid instead. So the answers are
// the reference's: exact (for tets, the reference's barycentrics to rounding: its Cramer's rule there, the
// same cross products over the same volume here), with parametric coordinates that need no refinement. On
// a face shared by two cells the walk may return either.
#pragma once

#include "Kernels/Mesh.h"
#include "Kernels/reference/CpuReference.h"

#include <cstddef>
#include <cstdint>
#include <vector>

namespace rqv
{

struct HostLocatorStatistics
{
  std::uint64_t points = 0;
  std::uint64_t walked = 0;        // found by the walk
  std::uint64_t walkSteps = 0;     // cells the walks tested
  std::uint64_t gridLookups = 0;   // located by the reference's grid
  std::uint64_t insideByPlanes = 0; // found deep inside a cell's face planes (cell ids only: no Newton)
  bool sorted = false;             // the locator sorted the points itself

  // Another part's counts added to these (sorted stays).
  void add(const HostLocatorStatistics& part)
  {
    points += part.points;
    walked += part.walked;
    walkSteps += part.walkSteps;
    gridLookups += part.gridLookups;
    insideByPlanes += part.insideByPlanes;
  }
};

// The walk's direction: a cell's parametric constraints (parametricMargin's terms, each >= 0 inside;
// tet: r, s, t, 1-r-s-t; pyramid and hex: r, 1-r, s, 1-s, t, 1-t; wedge: r, s, 1-r-s, t, 1-t) and, for
// each, the VTK face on which it is zero (-1 for the pyramid's t = 1, its apex).
int parametricConstraints(CellType type, const double pcoords[3], double constraints[6]);
int constraintFace(CellType type, int constraint);
// How many constraints parametricConstraints gives the type.
int constraintCount(CellType type);

class HostLocator
{
public:
  // Validates the mesh (throws InvalidMesh); threadCount 0: one per hardware thread. Keeps its own copy of
  // the mesh's points and cells, recentred on the mesh's box centre (far from the origin, 1e6 and more,
  // the reference's tolerances would otherwise drown in the coordinates' rounding) and renumbered along
  // the Morton curve of the cell centres (cells near in space near in memory, so that a walk's reads stay
  // in cache whatever order the mesh came in). Ids in and out are always the mesh's own.
  explicit HostLocator(const Mesh& mesh, unsigned threadCount = 0);

  // cells[i]: the mesh cell that holds point i (xyz[3i..3i+2]), -1 outside (NaN too); pcoords (may be
  // null, which saves most Newton solves in hexes and wedges): its VTK parametric coordinates, 3 per point
  // (zeros outside). Points are visited in Morton
  // order (sorted here unless the caller says they already are: spatialOrder), so that each walk is
  // short. One call at a time (it keeps the call's statistics).
  // localCells (may be null): the locator's own index of each answer's cell in localMesh() (kNoCell
  // outside), whose point ids are the mesh's: consecutive answers of points in Morton order are near each
  // other there, where the mesh's own cells need not be (an interpolation reads their corners from it).
  void locate(const double* xyz, std::size_t count, std::int64_t* cells, double* pcoords, bool spatialOrder = false,
    std::uint32_t* localCells = nullptr);
  // The mesh as the locator keeps it: cells renumbered along the Morton curve, points recentred and
  // renumbered as those cells first use them (each cell keeps its points' order); originalPoints()[i] is
  // the mesh's id of its point i.
  const Mesh& localMesh() const { return mesh_; }
  const std::uint32_t* originalPoints() const { return originalPoint_.data(); }
  // The mesh's point ids of each local cell's corners, kCornerSlots a cell (a tet's last four unused): an
  // interpolation reads one line there where localMesh()'s ids and originalPoints() took two dependent
  // reads. Made on the first call and kept (one call at a time, as locate).
  static constexpr std::size_t kCornerSlots = 8;
  const std::uint32_t* originalCorners();
  static constexpr std::uint32_t kNoCell = 0xffffffffu;

  unsigned threadCount() const { return threads_; }
  // Bytes the locator holds: its copy of the mesh, the id maps, the face neighbours (or tet step records),
  // per-cell flags, the seed grid and the fallback grid.
  std::size_t memoryBytes() const;

  // The fallback grid's density: coarser than the reference's default of 2, because walks find nearly
  // every point inside the mesh and the grid mostly answers points outside it, for which a bin's boxes
  // are scanned, not tested; each cell's box then spans fewer bins (memory, preparation).
  static constexpr double kFallbackCellsPerBin = 8;
  // Longest walk before the grid takes over.
  static constexpr int kMaxWalkSteps = 32;
private:
  // What tests and benchmarks read (HostLocatorInspection.h): the counters and the records.
  friend struct HostLocatorInspection;
  // The neighbour across each face (VTK face order), -1 on the boundary or at a face of more than two cells.
  std::int64_t neighbour(std::size_t cell, int face) const;
  // The walk's proof that xyz is not in `cell` (a mesh id): beyond its record's limit on some face (false
  // for a tet walked by its step record, which needs none). Never true for a point in the cell.
  bool outsideByPlanes(std::size_t cell, const double xyz[3]) const;
  // Tets walked by their step records: every tet that is not degenerate where the mesh is all or mostly
  // tets and affine cells, else none.
  std::size_t steppedTetCount() const;
  // Cells of any type that walk by a step record (tets, and affine hexes and wedges, where those are most
  // of the mesh).
  std::size_t steppedCellCount() const;
  // Hexes and wedges whose map is affine to rounding, solved in their frame without Newton (isAffine).
  std::size_t affineCellCount() const;

  // Where the next walk starts: the last cell found and the point it was found for.
  struct WalkStart
  {
    std::int64_t cell = -1;
    double point[3] = { 0, 0, 0 };
  };
  // Points xyz[0..count), in that sequence, kLanes walks at a time; results into cells and pcoords at the
  // same index.
  void locateSequence(const double* xyz, std::size_t count, std::int64_t* cells, double* pcoords,
    std::uint32_t* localCells, HostLocatorStatistics& statistics, WalkStart& start) const;
  // Walks interleaved a step at a time, so that their records' cache misses overlap (eight measured faster
  // than four; more gained nothing beyond the noise).
  static constexpr int kLanes = 8;
  // One step of a walk in cell `current`: found there (where has its parametric coordinates when
  // parametric is set), moved on to the neighbour now in `current`, lost (the grid decides), or, where the
  // cell's record cannot tell, the exact test to come (exactStep, once the cell's points are fetched).
  enum class Step
  {
    Found,
    Moved,
    Lost,
    Exact
  };
  Step walkStep(std::int64_t& current, const double p[3], reference::CellLocation& where, bool parametric,
    HostLocatorStatistics& statistics) const;
  Step exactStep(std::int64_t& current, const double p[3], reference::CellLocation& where,
    HostLocatorStatistics& statistics) const;
  // A step to neighbour `next`: moved, or lost where there is none (the boundary, a face of more than two
  // cells).
  static Step stepTo(std::int64_t& current, std::uint32_t next);
  // One cell's exact test, once its face planes could not tell; on a miss, the face to leave it by (-1: no
  // direction, let the grid decide).
  bool test(std::size_t cell, const double p[3], reference::CellLocation& where, int& exitFace) const;
  // A Newton start for p in a non-tet cell; false where the estimate is no better than the centre.
  static bool affineGuess(CellType type, const double pts[8][3], const double p[3], double pcoords[3]);

  static Mesh reordered(const Mesh& mesh, double origin[3], std::vector<std::uint32_t>& originalCell,
    std::vector<std::uint32_t>& originalPoint);

  double origin_[3] = { 0, 0, 0 };
  std::vector<std::uint32_t> originalCell_; // the mesh's id of each local cell
  std::vector<std::uint32_t> originalPoint_; // the mesh's id of each local point
  const Mesh mesh_;                         // recentred on origin_, cells in Morton order
  std::vector<std::uint32_t> localCell_;    // the inverse of originalCell_
  std::vector<std::uint32_t> originalCorners_; // originalCorners(), empty until asked for
  reference::ReferenceLocator grid_;
  unsigned threads_ = 1;
  std::vector<std::uint32_t> neighbours_; // 6 per cell, kNone on the boundary: built first, then moved into the records (empty after)
  // A mesh of all or mostly tets (and affine hexes and wedges) walks by these, one a cell: a tet's vertex 0,
  // the inverse of its edge matrix (NaN in a degenerate tet) and its neighbours in constraint order (r, s,
  // t, 1-r-s-t), in two cache lines. A step then reads 128 contiguous bytes and does nine multiply-adds in double, which both
  // decide inside and give the parametric coordinates. (A 64-byte float record, with the exact test reading
  // the tet's point ids and then its points, walked slower: its last step waited on three dependent reads.) Another cell's record (kTetStep unset in its flags) is its face planes
  // (FacePlanes, below, in the same 128 bytes: CellStep), and it takes the exact test where they cannot
  // tell.
  // An affine hex or wedge (kAffine) walks by the same record: vertex 0 and the inverse of its frame (the
  // edges to frameAxes' vertices), whose product with p - origin is its exact parametric coordinates, and
  // its neighbours in its constraints' order (parametricConstraints).
  struct alignas(128) TetStep
  {
    double origin[3];
    double inverse[9]; // rows r, s, t
    std::uint32_t neighbour[6];
    std::uint32_t type;     // CellType: Tetra, or an affine Hexahedron or Wedge
    std::uint32_t meshCell; // the mesh's own id (as in FacePlanes): the answer, without another read
  };
  bool allTets_ = false; // every cell is a tet (so walks by its tet record: no flag to read)
  void buildTetSteps();
  // A cell's face planes in float (every cell's in a mesh of mostly other cells; in a mesh of mostly tets,
  // each other cell's, in its CellStep), scaled so that normal . p - offset measures p beyond the face in
  // units of the face's size (|n| is twice the face's area: its square root is about an edge), and each
  // moved inwards until its face, however warped, lies above it by more than the float test's rounding.
  // Below 0 on every plane, p is in the cell beyond doubt (where limit > 0), so that a query for cell ids
  // alone needs no Newton; above |limit| on a plane (higher than any corner: the cell lies in their hull), p
  // is outside, so that a step that plainly leaves the cell needs neither its points nor Newton. With the
  // cell's neighbours, in VTK face order, and its mesh id: one step reads these 128 bytes alone (planesOf).
  struct alignas(128) FacePlanes
  {
    float normal[6][3];
    float offset[6]; // +inf: no face there, or a flat one
    float limit;     // -inf: neither shortcut (a degenerate cell)
    std::uint32_t neighbour[6];
    std::uint32_t meshCell; // the mesh's own id (originalCell_), at the same offset as in TetStep
  };
  std::vector<FacePlanes> facePlanes_;
  // A step's plane test: the face q is farthest beyond, by more than threshold (-1: none), and whether q is
  // in the cell beyond doubt (below every plane, where limit > 0).
  struct PlaneVerdict
  {
    int exitFace;
    bool inside;
  };
  static PlaneVerdict planeTest(const FacePlanes& planes, const float q[3], float threshold);
  // A mesh of all or mostly tets: a tet's record, or another cell's planes.
  union CellStep
  {
    TetStep tet;
    FacePlanes other;
  };
  std::vector<CellStep> tetSteps_;
  static_assert(offsetof(TetStep, meshCell) == offsetof(FacePlanes, meshCell), "a record's mesh id: one offset for both kinds");
  void buildFacePlanes();
  // Cell c's face planes, limit and neighbours (from neighbours_), with the proofs of both shortcuts.
  void planesOf(std::size_t c, FacePlanes& planes) const;
  // The face-plane record of a cell that is not walked as a tet (in facePlanes_ or in its CellStep).
  const FacePlanes& planesRecord(std::size_t localCell) const
  {
    return !facePlanes_.empty() ? facePlanes_[localCell] : tetSteps_[localCell].other;
  }
  std::uint32_t neighbourOf(std::size_t localCell, int face) const;
  // The cell is walked by its tet step record (else by its face planes).
  bool walkedAsTet(std::size_t localCell) const
  {
    return !tetSteps_.empty() && (allTets_ || (flags_[localCell] & kTetStep));
  }
  enum : std::uint8_t
  {
    kDegenerate = 1, // the reference's zero-volume rule, judged once per cell
    kInverted = 2,   // negative volume: VTK's faces point inwards
    kTetStep = 4,    // a tet (or an affine hex or wedge) that walks by its step record
    kAffine = 8      // a hex or wedge whose map is affine to rounding (a parallelepiped, a straight prism)
  };
  std::vector<std::uint8_t> flags_;
  HostLocatorStatistics statistics_;
  // The seed grid: where a walk starts when the last point found is farther than a bin.
  void buildSeeds();
  std::size_t seedBin(const double p[3]) const; // p recentred
  std::vector<std::uint32_t> seeds_;
  int seedResolution_[3] = { 1, 1, 1 };
  double seedLo_[3] = { 0, 0, 0 }, seedScale_[3] = { 1, 1, 1 }, seedEdge_ = 0;
};

} // namespace rqv
