// Double-precision CPU point location: the ground truth the GPU kernels are tested against.
//
// Everything here follows VTK 9.2's linear cells exactly (vtkTetra, vtkPyramid, vtkWedge,
// vtkHexahedron): the same parametric coordinates, interpolation functions, derivatives and face
// tables, so pcoords and interpolated values agree with vtkProbeFilter. It is written to be obviously
// right rather than fast: plain Newton–Raphson in double, a uniform grid of cell bounding boxes.
//
// Orientation: a cell is "positive" when its faces, listed as in faceTable(), have outward normals by
// the right-hand rule (what vtkCellValidator and vtkCellSizeFilter call valid). For tets, pyramids and
// hexahedra that is also a positive Jacobian of the parametric map. VTK's wedge is the exception: its
// valid orientation (triangle 0,1,2 wound so its normal points away from 3,4,5) has a NEGATIVE
// parametric Jacobian, because r runs along edge 0-1 and s along 0-2. Nothing here depends on the
// Jacobian's sign; cellVolume() and minCornerJacobian() use the face convention.
#pragma once

#include <glm/glm.hpp>
#include <glm/gtc/type_ptr.hpp>
#include "Kernels/CellTopology.h"
#include "Kernels/Mesh.h"

#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

namespace rqv::reference
{

// A point is inside a cell when its parametric margin is >= -kInsideTolerance.
constexpr double kInsideTolerance = 1e-9;
// Newton–Raphson stops when every pcoord moves by less than this.
constexpr double kNewtonTolerance = 1e-12;
constexpr int kMaxNewtonIterations = 50;
// A cell whose |volume| is below this times longestEdge^3 is degenerate and contains nothing.
constexpr double kDegenerateVolume = 1e-12;

// ---- Parametric conventions (VTK 9.2) ----

// Interpolation weights at pcoords, one per cell vertex (only the first vertexCount are written).
void shapeFunctions(CellType type, const double pcoords[3], double weights[8]);
// d[a][i] = d weight_i / d pcoord_a.
void shapeDerivatives(CellType type, const double pcoords[3], double derivatives[3][8]);
// VTK's GetParametricCenter: tet (1/4,1/4,1/4), pyramid (0.4,0.4,0.2), wedge (1/3,1/3,1/2), hex 1/2.
void parametricCenter(CellType type, double pcoords[3]);
// Parametric coordinates of vertex `vertex` (VTK's GetParametricCoords).
void parametricVertex(CellType type, int vertex, double pcoords[3]);
// How deep inside the parametric domain pcoords is: the minimum over the cell's constraints
// (tet: r, s, t, 1-r-s-t; pyramid and hex: r, 1-r, s, 1-s, t, 1-t; wedge: r, s, 1-r-s, t, 1-t).
// Negative outside. The pyramid's domain is the unit cube collapsed to the apex at t = 1.
double parametricMargin(CellType type, const double pcoords[3]);

// VTK's face and edge lists (Kernels/CellTopology.h): the kernels and the reference share them.
using rqv::EdgeTable;
using rqv::FaceTable;
using rqv::edgeTable;
using rqv::faceTable;

// ---- One cell ----

struct CellLocation
{
  std::int64_t cell = -1;  // -1: in no cell
  double pcoords[3] = { 0, 0, 0 };
  double weights[8] = { 0, 0, 0, 0, 0, 0, 0, 0 };
  // parametricMargin(pcoords); -infinity when the parametric inversion failed.
  double margin = -std::numeric_limits<double>::infinity();
};

// p in the frame of vertex 0 and the edges to vertices axes[0..2] (Cramer's rule): a tet's exact
// barycentric coordinates, another cell's affine estimate of its parametric ones. Non-finite where the
// frame is flat. vertex(i) gives corner i's coordinates (three doubles).
template <class Vertices>
void solveInFrame(const Vertices& vertex, const int axes[3], const double p[3], double pcoords[3])
{
  const glm::dvec3 origin = glm::make_vec3(vertex(0));
  const glm::dvec3 e0 = glm::make_vec3(vertex(axes[0])) - origin, e1 = glm::make_vec3(vertex(axes[1])) - origin,
                   e2 = glm::make_vec3(vertex(axes[2])) - origin, q = glm::make_vec3(p) - origin;
  const double det = glm::dot(e0, glm::cross(e1, e2));
  pcoords[0] = glm::dot(q, glm::cross(e1, e2)) / det;
  pcoords[1] = glm::dot(e0, glm::cross(q, e2)) / det;
  pcoords[2] = glm::dot(e0, glm::cross(e1, q)) / det;
}

// One Newton–Raphson step for x(pcoords) = p in the cell of corners pts (VTK's order): the step to
// subtract from pcoords, false where the Jacobian's determinant is at most `singular` in magnitude (or
// NaN). residual (may be null): max |x(pcoords) - p| at pcoords.
bool newtonStep(CellType type, const double pts[8][3], const double p[3], const double pcoords[3], double singular,
  double step[3], double* residual = nullptr);

// World position of pcoords in `cell` (the forward map); weights optional (may be null).
void evaluateLocation(const Mesh& mesh, std::size_t cell, const double pcoords[3], double x[3],
  double weights[8] = nullptr);

// Inverts the cell's parametric map at p. Returns true, with out.cell = cell, when p is inside
// (margin >= -kInsideTolerance). When the inversion succeeded but p is outside, returns false with
// out.cell = -1 and pcoords/weights/margin filled in (margin < 0). Degenerate cells (zero volume, or
// a Newton solve that never converges) return false with margin = -infinity.
// Tets: exact barycentric solve. Pyramid, wedge, hex: Newton–Raphson from the parametric centre,
// restarted from points near each corner if it does not converge.
bool evaluatePosition(const Mesh& mesh, std::size_t cell, const double p[3], CellLocation& out);
// The degenerate-cell rule evaluatePosition applies: six times |volume| (a tet's determinant) below
// kDegenerateVolume times the smallest product of a corner's three edge lengths (its Hadamard bound).
// volume (may be null): the cell's signed volume (cellVolume()), computed on the way.
bool isDegenerate(const Mesh& mesh, std::size_t cell, double* volume = nullptr);
// evaluatePosition for a cell known not to be degenerate (callers that checked once per cell); `guess`
// (may be null): pcoords to start Newton from before the parametric centre (an estimate near the answer
// saves iterations).
bool evaluateSoundPosition(
  const Mesh& mesh, std::size_t cell, const double p[3], CellLocation& out, const double* guess = nullptr);
// The cell's points in VTK order (pts[0..cellSize)), as the functions below take them.
void gatherPoints(const Mesh& mesh, std::size_t cell, double pts[8][3]);
// The same with the cell's points given (gatherPoints): for callers that already gathered them.
bool evaluateSoundPosition(CellType type, const double pts[8][3], std::size_t cell, const double p[3],
  CellLocation& out, const double* guess = nullptr);

// Signed volume: every face fanned into triangles (quads through their vertex mean) and joined to the
// cell's vertex mean. Positive for a positive cell (see the orientation note above); exact for planar
// faces and, for bilinear quad faces, exactly the volume the trilinear map encloses.
double cellVolume(const Mesh& mesh, std::size_t cell);
// Longest of the cell's edges.
double longestEdge(const Mesh& mesh, std::size_t cell);
// The smallest corner "Jacobian": at each vertex, the determinant of its three edges taken in the
// face-outward order, so positive at every corner of a valid cell whatever its type. Scaled by
// longestEdge^3, so 1 is a unit cube's corner and <= 0 means an inverted or degenerate corner.
// The pyramid's apex (four edges) is skipped.
double minCornerJacobian(const Mesh& mesh, std::size_t cell);

// The mesh's point scalars interpolated with loc.weights, or its cell scalar; -infinity when loc.cell is
// -1; NaN when the mesh has no scalars.
double interpolateScalars(const Mesh& mesh, const CellLocation& loc);

// ---- Whole mesh ----

// Point location over a whole mesh through a uniform grid of cell bounding boxes (about two cells
// per bin by default). Holds a reference: the mesh must outlive the locator and stay unchanged.
class ReferenceLocator
{
public:
  // Validates the mesh (throws InvalidMesh). cellsPerBin: the grid's density (the bins a cell's box
  // overlaps, and so the memory, fall as it grows; a lookup then scans more boxes, but tests the same cells).
  explicit ReferenceLocator(const Mesh& mesh, double cellsPerBin = 2);
  ReferenceLocator(Mesh&&, double = 2) = delete; // it keeps a reference: a temporary mesh would dangle

  // Among all cells that contain p, the one with the largest margin; ties go to the lowest cell id,
  // so points on shared faces resolve deterministically. cell == -1 when p is in no cell.
  CellLocation locate(const double p[3]) const;

  // interpolateScalars() on this locator's mesh.
  double interpolate(const CellLocation& loc) const;

  const Mesh& mesh() const { return mesh_; }
  // Bytes of the boxes and bins (not the mesh).
  std::size_t memoryBytes() const
  {
    return cellBoxes_.size() * sizeof(float) + binStart_.size() * sizeof(std::uint64_t) +
      binCells_.size() * sizeof(std::uint32_t);
  }
  // Bin resolution of the grid, for tests and diagnostics.
  const int* resolution() const { return resolution_; }
  const double* binSize() const { return binSize_; }
  const Bounds& bounds() const { return bounds_; }

private:
  int binCoordinate(double value, int axis) const;
  std::size_t binOf(const double p[3]) const;

  const Mesh& mesh_;
  Bounds bounds_;
  int resolution_[3] = { 1, 1, 1 };
  double binSize_[3] = { 1, 1, 1 };
  std::vector<float> cellBoxes_;           // lo xyz, hi xyz per cell, grown by the inside tolerance, rounded out
  std::vector<std::uint64_t> binStart_;    // CSR offsets into binCells_, one per bin + 1
  std::vector<std::uint32_t> binCells_;    // cell ids, ascending within each bin
};

} // namespace rqv::reference
