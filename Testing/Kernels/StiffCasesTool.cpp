// rqv-stiff-cases DIR [NAME...]: writes the stability suite's cases (StiffMeshes.h) as DIR/<name>.vtk and
// DIR/<name>.txt, and DIR/cases.txt listing them, for the Python side of the suite (the probe filter).
#include "StiffMeshes.h"

#include <cstdio>
#include <exception>
#include <string>
#include <vector>

int main(int argc, char** argv)
{
  if (argc < 2)
  {
    std::fprintf(stderr, "usage: rqv-stiff-cases DIR [NAME...]\n");
    return 2;
  }
  try
  {
    const std::string dir = argv[1];
    std::vector<std::string> names(argv + 2, argv + argc);
    if (names.empty())
      names = rqv::stiff::stiffCaseNames();
    std::FILE* list = std::fopen((dir + "/cases.txt").c_str(), "w");
    if (!list)
    {
      std::fprintf(stderr, "rqv-stiff-cases: cannot write %s/cases.txt\n", dir.c_str());
      return 1;
    }
    for (const std::string& name : names)
    {
      rqv::stiff::writeCase(rqv::stiff::makeStiffCase(name), dir);
      std::fprintf(list, "%s\n", name.c_str());
    }
    std::fclose(list);
  }
  catch (const std::exception& e)
  {
    std::fprintf(stderr, "rqv-stiff-cases: %s\n", e.what());
    return 1;
  }
  return 0;
}
