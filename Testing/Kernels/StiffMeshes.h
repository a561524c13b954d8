// The stiff and extreme cases of the numerical-stability suite (STABILITY.md): each a generated mesh, query
// points, and for every query what a right answer is, judged by the double-precision CPU reference with
// explicit tolerances relative to the cell size. Shared by TestStability (every method) and, through
// rqv-stiff-cases, by Testing/Python/test_stability.py (the probe filter).
#pragma once

#include "Kernels/Mesh.h"

#include <cstdint>
#include <string>
#include <vector>

namespace rqv::stiff
{

// ---- Tolerances (relative to the cell size: the longest edge of the cell in question) ----

// A returned cell is right when the point lies in it up to this parametric margin, or within this fraction
// of the cell's longest edge of it. A query must be -1 when no cell of the mesh is right in this sense.
constexpr double kCellTolerance = 1e-4;
// A query lies inside the mesh (and must never be -1) when the reference puts it in a cell with a
// parametric margin of at least -kInsideMargin: exactly on a face, edge or vertex counts as inside.
constexpr double kInsideMargin = 1e-9;
// An interpolated value is right within this fraction of the spread of the point values over the cell
// (for a linear field: the position error in units of the cell's size); cell values must be exact.
constexpr double kScalarTolerance = 1e-4;
// Floors added to both, the resolution of the kernels' float arithmetic: this many float ulps (2^-23 of the
// magnitude) of the largest recentred coordinate of the mesh (positions) and of the cell's largest value
// (scalars, twice that). Where a
// floor dominates (tiny cells in a large mesh), float cannot do better; STABILITY.md says where.
constexpr double kFloatUlps = 4;

enum class Kind : std::uint8_t
{
  Inside,  // in the mesh: a right cell, never -1
  Band,    // within kCellTolerance of a cell but in none: -1 or a right cell
  Outside  // farther than that from every cell: -1
};

struct Candidate
{
  std::int64_t cell;
  double value;     // the reference's interpolation in this cell at the point (NaN, inf as the data give)
  double spread;    // max - min of the cell's finite point values (0 for cell data)
  double tolerance; // absolute tolerance on the value; infinite where the reference could not invert the cell;
                    // negative where a NaN or inf point has a weight of ~0 here: any non-finite value is right too
};

struct ExpectedQuery
{
  Kind kind = Kind::Outside;
  bool nearNonPlanarQuad = false; // in the bounding tetrahedron of a non-planar quad (rep-faces, shared-faces)
  std::vector<Candidate> cells;   // the right cells
};

enum class Rays : std::uint8_t
{
  Default, // a random direction per query, with the second and third rays (what users get)
  AxisX,
  AxisZ,
  Diagonal
};
const char* raysName(Rays rays);

struct StiffCase
{
  std::string name;
  std::string what;
  Mesh mesh;
  std::vector<double> points; // xyz per query
  std::vector<ExpectedQuery> expected;
  Rays rays = Rays::Default;       // how the face methods cast their first ray
  std::string meshError;           // non-empty: every method must refuse the mesh with an error containing it
  std::string faceSharingError;    // non-empty: shared-faces and shared-bilinear-faces must refuse it so
  double positionFloor = 0;        // world units: the float floor of the mesh
  std::size_t count() const { return points.size() / 3; }
};

const std::vector<std::string>& stiffCaseNames();
// Builds the named case: mesh, queries and expectations (deterministic).
StiffCase makeStiffCase(const std::string& name);

// Judges every query of `c` against the reference (fills c.expected). makeStiffCase calls it.
void classify(StiffCase& c);

// ---- Scoring one method's answers ----

struct Score
{
  std::size_t queries = 0, wrong = 0; // misclassified: -1 inside, a cell outside, a wrong cell
  std::size_t wrongInside = 0, wrongOutside = 0, wrongCell = 0;
  std::size_t excluded = 0;           // queries not judged (near non-planar quads, for the approximate methods)
  double worstScalar = 0;             // |value - reference| / spread, worst over the judged queries
  std::size_t scalarFailures = 0;     // values beyond their tolerance
  std::string firstFailure;
  double misclassified() const { return queries ? double(wrong) / double(queries) : 0.0; }
};

// cells: the method's answer per query (-1 outside); values: its scalar per query (-inf outside), or null.
// skipNearNonPlanar: leave out the queries in bounding tetrahedra of non-planar quads.
Score score(const StiffCase& c, const std::vector<std::int64_t>& cells, const std::vector<float>* values,
  bool skipNearNonPlanar);

// ---- Files for the Python side (no VTK here: legacy VTK written by hand) ----

// <dir>/<name>.vtk: the mesh, binary legacy VTK, point or cell scalars "field"; <dir>/<name>.txt: the
// case's settings and one line per query: x y z kind near count (cell value tolerance spread)*.
void writeCase(const StiffCase& c, const std::string& directory);

} // namespace rqv::stiff
