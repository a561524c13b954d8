// rqv-bench-faces: the face-sharing preprocess (shareFaces: the face methods' and the marcher's input) on a
// procedural mesh, timed, with a hash of every face it makes, so that a change to it can show it makes the
// same faces in the same order, and what it saves.
//   rqv-bench-faces --mesh tets|hexes|twisted|mixed|wedges --size N [--repeat 3]
#include "Data/Procedural/ProceduralMeshes.h"
#include "Kernels/FaceSharing.h"
#include "Kernels/SceneData.h"

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <string>

using namespace rqv;

namespace
{

// FNV-1a over the fields of every face, in order, then the set's thinnest cell and worst warp.
std::uint64_t faceHash(const FaceSet& set)
{
  std::uint64_t h = 1469598103934665603ull;
  auto mix = [&h](std::uint64_t v) { h = (h ^ v) * 1099511628211ull; };
  for (const SharedFace& f : set.faces)
  {
    for (std::uint32_t id : f.ids)
      mix(id);
    mix(f.size);
    mix(f.nonPlanar);
    mix(f.frontFace);
    mix(f.backFace);
    mix(std::uint32_t(f.front));
    mix(std::uint32_t(f.back));
  }
  for (double v : { set.thinnestCell, set.worstWarp })
  {
    std::uint64_t bits;
    std::memcpy(&bits, &v, sizeof bits);
    mix(bits);
  }
  return h;
}

} // namespace

int main(int argc, char** argv)
{
  std::string mesh = "tets";
  int size = 24, repeat = 3;
  for (int i = 1; i < argc; ++i)
  {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc)
        throw std::invalid_argument(a + " needs a value");
      return argv[++i];
    };
    try
    {
      if (a == "--mesh")
        mesh = next();
      else if (a == "--size")
        size = std::stoi(next());
      else if (a == "--repeat")
        repeat = std::max(1, std::stoi(next()));
      else
        throw std::invalid_argument("unknown option " + a);
    }
    catch (const std::exception& e)
    {
      std::cerr << "rqv-bench-faces: " << e.what() << "\nusage: rqv-bench-faces --mesh tets|hexes|twisted|mixed|wedges --size N [--repeat 3]\n";
      return 2;
    }
  }
  try
  {
    const Mesh m = procedural::namedMesh(mesh, size);
    const SceneData data = SceneData::fromMesh(m);
    double best = 1e30;
    FaceSet set;
    for (int r = 0; r < repeat; ++r)
    {
      const auto start = std::chrono::steady_clock::now();
      set = shareFaces(data);
      best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    }
    std::printf("{\"mesh\": \"%s\", \"size\": %d, \"cells\": %zu, \"faces\": %zu, \"boundary\": %zu, \"interior\": %zu,"
                " \"nonplanar_quads\": %zu, \"hash\": \"%016llx\", \"share_faces_s\": %.4f}\n",
      mesh.c_str(), size, data.cellCount(), set.faces.size(), set.boundary, set.interior, set.nonPlanarQuads,
      static_cast<unsigned long long>(faceHash(set)), best);
  }
  catch (const std::exception& e)
  {
    std::cerr << "rqv-bench-faces: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
