// Procedural test volumes (in the spirit of Open VKL's): small, deterministic unstructured meshes
// with known properties, plus fields and query points, for the tests, the demo and the benchmarks.
//
// Unless a name says otherwise every mesh here is conforming (each interior face is shared by exactly
// two cells with the same vertex ids), deterministic for a given seed (the random numbers come from
// std::mt19937_64, whose sequence the standard fixes, mapped to doubles by hand), and positively
// oriented in VTK's sense: faces outward, positive rqv::reference::cellVolume (for wedges that means
// the triangle 0,1,2 is wound clockwise seen from 3,4,5; see CpuReference.h). Meshes carry no scalars
// until a field is added.
#pragma once

#include "Kernels/Mesh.h"
#include "Kernels/reference/CpuReference.h"

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

namespace rqv::procedural
{

// ---- Meshes ----

// One cell of `type` close to its parametric reference shape (edges about 1, in [-0.1, 1.1]^3),
// slightly irregular so nothing is accidentally axis-aligned; hex and pyramid quads are a little
// non-planar.
Mesh singleCell(CellType type);

// n^3 cubes on [0,1]^3, each cut into the 6 tets of the Kuhn (Freudenthal) triangulation around the
// diagonal from its lowest to its highest corner (same diagonal everywhere, hence conforming).
// Interior points move by up to jitter * spacing in a random direction (uniform in a ball); boundary
// points stay, so the mesh fills [0,1]^3 exactly. jitter in [0, 0.25] keeps every tet positive (the
// worst case at 0.25 still leaves 1/8 of the undeformed volume). 6 n^3 cells, (n+1)^3 points.
Mesh tetGrid(int n, double jitter = 0.0, unsigned seed = 1);

// nx * ny * nz hexahedra on [0,1]^3. Interior points are jittered like tetGrid (jitter in [0, 0.25],
// in units of the spacing along each axis). A non-zero twist then deforms the whole grid smoothly:
// each z-level turns about the vertical centre line x = y = 0.5 by twist * z radians, bulges outwards
// by a factor 1 + 0.1 twist sin(pi z), and is lifted by 0.03 twist sin(pi x) sin(pi y) sin(pi z); so
// quad faces are non-planar while every corner Jacobian stays positive (twist in [-1, 1]; the result
// no longer fills the unit cube). With twist = 0 and jitter = 0 all faces are planar.
// Out-of-range arguments (here and in every generator) throw std::invalid_argument.
Mesh hexGrid(int nx, int ny, int nz, double twist = 0.0, double jitter = 0.0, unsigned seed = 1);

// All four cell types in one conforming mesh of n x n x n unit-grid cubes on [0,1]^3 (n >= 4),
// regions by the cube's x index i (with p = n / 2):
//  - i < p: hexahedra, except wedge columns where i < p - 1 and j < n / 2: each such cube is cut in
//    two by the vertical plane through its (x,y) diagonal, the same in the whole column, so wedge
//    triangles meet wedge triangles and wedge quads meet hex (or wedge) quads;
//  - i == p: a layer of cubes each cut into 6 pyramids with apex at the cube centre; a pyramid whose
//    base faces the tet region is cut into 2 tets, one facing a hex, another pyramid cube or the
//    boundary stays a pyramid;
//  - i > p: tets: each cube cut into 6 centre pyramids and each pyramid into 2 tets.
// Quads are cut along the diagonal through the face's smallest point id, so both sides agree.
// Hexes never touch tets (the pyramid layer separates them). Points are not jittered.
Mesh mixedMesh(int n);

// An "ocean model": the unit square cut into n x n squares of side h = 1/n, each into two triangles
// (diagonal from (x,y) to (x+h,y+h)), extruded into `layers` wedge layers from a sea floor up to
// z = 1. The sea floor rises to 0.25 * unevenness (a smooth bump), and every interior layer interface
// point moves up or down at random by up to 0.3 * unevenness of a layer's depth, so layer depths vary
// per point. Interior interface points off the box's sides also move sideways by up to
// 0.1 * unevenness * min(h, 1 / layers) (the columns lean; vertical columns would keep every side quad
// planar), so side quads are non-planar when unevenness > 0. unevenness in [0, 1]; with 0 the mesh
// fills [0,1]^3 exactly. 2 n^2 layers cells, (n+1)^2 (layers+1) points.
Mesh wedgeLayers(int n, int layers, double unevenness = 0.0, unsigned seed = 1);

// The benchmarks' meshes by name at size n: "tets" tetGrid(n, 0.2), "hexes" hexGrid(n, n, n, 0, 0.2),
// "twisted" hexGrid(n, n, n, 0.6, 0.1), "mixed" mixedMesh(n), "wedges" wedgeLayers(n, n / 2, 0.6); seed 1.
// Unknown names throw std::invalid_argument naming the five.
Mesh namedMesh(const std::string& kind, int n);

// ---- Fields ----

using ScalarFunction = std::function<double(double, double, double)>;

// Point scalars f(x, y, z) at every point (stored as float; replaces any existing scalars).
void addPointField(Mesh& mesh, double (*f)(double, double, double));
void addPointField(Mesh& mesh, const ScalarFunction& f);
// Cell scalars f at each cell's centroid (the mean of its vertices).
void addCellField(Mesh& mesh, double (*f)(double, double, double));
void addCellField(Mesh& mesh, const ScalarFunction& f);

// Lambdas and other callables: without these the two overloads above would be ambiguous for a
// capture-less lambda.
template <class F>
using IfOtherCallable = std::enable_if_t<std::is_invocable_r_v<double, F&, double, double, double> &&
  !std::is_same_v<std::decay_t<F>, ScalarFunction> &&
  !std::is_same_v<std::decay_t<F>, double (*)(double, double, double)>>;
template <class F, class = IfOtherCallable<F>>
void addPointField(Mesh& mesh, F&& f)
{
  addPointField(mesh, ScalarFunction(std::forward<F>(f)));
}
template <class F, class = IfOtherCallable<F>>
void addCellField(Mesh& mesh, F&& f)
{
  addCellField(mesh, ScalarFunction(std::forward<F>(f)));
}

// The demo's field: three Gaussian blobs plus a gentle sine ripple, smooth, values in [0, 1] on and
// around [0,1]^3.
double smoothField(double x, double y, double z);

// ---- Query points (x, y, z per point, flat) ----

// `count` points each strictly inside a random cell: a uniformly chosen cell, pcoords uniform in its
// parametric domain shrunk by `margin` (so parametricMargin >= margin; 0 <= margin < 0.25), mapped to
// world by the shape functions. Optionally returns the cell and pcoords behind each point.
std::vector<double> pointsInCells(const Mesh& mesh, std::size_t count, double margin, unsigned seed,
  std::vector<std::int64_t>* cells = nullptr, std::vector<double>* pcoords = nullptr);

// Each cell's parametric centre mapped to world, in cell order: the paper's "synthetic uniform"
// queries (one point per cell).
std::vector<double> cellCentres(const Mesh& mesh);

// `count` points uniform in `bounds` grown on every side by grow times its extent along that axis
// (grow = 0.1: 10% margin all round, so some points miss the mesh).
std::vector<double> randomPointsInBox(const Bounds& bounds, std::size_t count, unsigned seed, double grow = 0.0);

// ---- Checks ----

struct FaceStats
{
  std::size_t boundary = 0;       // faces used by one cell
  std::size_t interior = 0;       // faces shared by exactly two cells
  std::size_t overShared = 0;     // faces claimed by three or more cells: always a bug
  std::size_t nonPlanarQuads = 0; // distinct quad faces whose warp exceeds the tolerance
  std::size_t sameWinding = 0;    // interior faces both cells wind the same way: one is inside out
  double boundaryArea = 0;        // total area of boundary faces (quads as four centre triangles)
};

// Matches faces (VTK's face tables) by their sorted point ids (std::array<int64_t, 4>, -1 padded for
// triangles), so a conforming mesh of a box has boundaryArea equal to the box's surface. A quad's warp
// is the distance between its two diagonals divided by their mean length.
FaceStats faceStats(const Mesh& mesh, double planarTolerance = 1e-9);

} // namespace rqv::procedural
