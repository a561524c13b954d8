// Reads an unstructured grid from the formats the project's data comes in: legacy .vtk, .vtu, Exodus
// (.ex2, .exo, .e; blocks merged). Returns null with `error` set when it cannot.
#pragma once

#include <vtkSmartPointer.h>
#include <vtkUnstructuredGrid.h>

#include <string>

vtkSmartPointer<vtkUnstructuredGrid> rqvReadGrid(const std::string& path, std::string& error);
