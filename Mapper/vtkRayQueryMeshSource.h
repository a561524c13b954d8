/**
 * @class vtkRayQueryMeshSource
 * @brief The project's procedural unstructured meshes as a VTK source.
 *
 * Deterministic meshes with known properties, the same ones the C++ tests, the demo and the benchmarks
 * use (Data/Procedural): Shape is one of "tetra", "pyramid", "wedge", "hexahedron" (one cell),
 * "tet-grid" (Resolution^3 cubes of 6 tets, Jitter), "hex-grid" (Resolution^3 hexes, Twist makes faces
 * non-planar, Jitter), "mixed" (hexes, wedges, pyramids and tets, conforming), "wedge-layers"
 * (Resolution^2 x 2 triangles extruded into Layers wedge layers, Unevenness makes side quads non-planar).
 * Every output carries the point array "field" (a smooth function in [0, 1], active scalars) and the
 * cell array "cellField" (the same function at each cell's centroid).
 */
#ifndef vtkRayQueryMeshSource_h
#define vtkRayQueryMeshSource_h

#include "vtkRayQueryVolumeModule.h" // for export macro
#include "vtkUnstructuredGridAlgorithm.h"

class VTKRAYQUERYVOLUME_EXPORT vtkRayQueryMeshSource : public vtkUnstructuredGridAlgorithm
{
public:
  static vtkRayQueryMeshSource* New();
  vtkTypeMacro(vtkRayQueryMeshSource, vtkUnstructuredGridAlgorithm);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  vtkSetStringMacro(Shape);
  vtkGetStringMacro(Shape);
  vtkSetClampMacro(Resolution, int, 1, 1000);
  vtkGetMacro(Resolution, int);
  vtkSetClampMacro(Layers, int, 1, 1000);
  vtkGetMacro(Layers, int);
  vtkSetClampMacro(Jitter, double, 0.0, 0.25);
  vtkGetMacro(Jitter, double);
  vtkSetClampMacro(Twist, double, 0.0, 1.0);
  vtkGetMacro(Twist, double);
  vtkSetClampMacro(Unevenness, double, 0.0, 1.0);
  vtkGetMacro(Unevenness, double);
  vtkSetMacro(Seed, int);
  vtkGetMacro(Seed, int);

protected:
  vtkRayQueryMeshSource();
  ~vtkRayQueryMeshSource() override;
  int RequestData(vtkInformation*, vtkInformationVector**, vtkInformationVector*) override;

  char* Shape = nullptr;
  int Resolution = 8;
  int Layers = 4;
  double Jitter = 0.0;
  double Twist = 0.0;
  double Unevenness = 0.0;
  int Seed = 1;

private:
  vtkRayQueryMeshSource(const vtkRayQueryMeshSource&) = delete;
  void operator=(const vtkRayQueryMeshSource&) = delete;
};

#endif
