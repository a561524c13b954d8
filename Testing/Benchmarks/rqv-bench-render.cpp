// rqv-bench-render: frames of the ray marcher on the procedural meshes, without VTK (so it runs on a bare
// GPU machine too): one JSON object per method with the frame time of the coherent path (walk + shell
// entries) and of the plain path (every sample located from scratch, as the paper's marcher does).
//   rqv-bench-render --mesh tets|hexes|twisted|mixed|wedges --size N [--image 1024] [--methods a,b]
//                    [--frames 3] [--step-cells 0.5] [--no-plain] [--progress]
#include "Data/Procedural/ProceduralMeshes.h"
#include "Kernels/Scene.h"
#include "Kernels/SceneTuning.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

using namespace rqv;

namespace
{

// A perspective view of the unit cube from above a corner, 30 degrees vertical.
RenderRequest frame(std::uint32_t size, double step)
{
  RenderRequest r;
  r.width = r.height = size;
  const double eye[3] = { 2.3, 1.7, 1.9 }, at[3] = { 0.5, 0.5, 0.5 }, up[3] = { 0, 0, 1 };
  double f[3], right[3], u[3];
  for (int a = 0; a < 3; ++a)
    f[a] = at[a] - eye[a];
  const double fl = std::sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]);
  for (double& v : f)
    v /= fl;
  right[0] = f[1] * up[2] - f[2] * up[1];
  right[1] = f[2] * up[0] - f[0] * up[2];
  right[2] = f[0] * up[1] - f[1] * up[0];
  const double rl = std::sqrt(right[0] * right[0] + right[1] * right[1] + right[2] * right[2]);
  for (double& v : right)
    v /= rl;
  u[0] = right[1] * f[2] - right[2] * f[1];
  u[1] = right[2] * f[0] - right[0] * f[2];
  u[2] = right[0] * f[1] - right[1] * f[0];
  const double h = std::tan(15.0 * M_PI / 180.0);
  for (int a = 0; a < 3; ++a)
  {
    r.eye[a] = eye[a];
    r.pixelDx[a] = 2 * h / size * right[a];
    r.pixelDy[a] = 2 * h / size * u[a];
    r.pixel00[a] = eye[a] + f[a] - h * right[a] - h * u[a] + 0.5 * (r.pixelDx[a] + r.pixelDy[a]);
  }
  r.sampleDistance = step;
  r.scalarMin[0] = 0;
  r.scalarMax[0] = 1;
  for (int i = 0; i < 64; ++i)
  {
    const float x = i / 63.0f;
    const float opacity = x < 0.15f ? 0.0f : std::min(1.0f, (x - 0.15f) * 1.5f);
    r.transfer.insert(r.transfer.end(),
      { x, 0.3f + 0.5f * (1 - x), 1 - x, opacity / 0.1f });
  }
  return r;
}

} // namespace

int main(int argc, char** argv)
{
  Diagnostics::takeFromEnvironment(); // RQV_GPU_MARKS, RQV_PIPELINE_STATISTICS, RQV_PIPELINE_IR
  std::string mesh = "mixed", methods = "bvh,rt-bvh,rep-faces,shared-faces,shared-bilinear-faces";
  int size = 24, frames = 3;
  std::uint32_t image = 1024;
  double stepCells = 0.5;
  bool plain = true, occupancy = true, tetRecords = true, bvhStarts = true;
  bool progress = false; // --progress: each preparation stage's start on stderr, timed
  std::uint32_t adaptiveBlock = 1;
  double adaptiveTolerance = 0.02;
  unsigned bvhWidth = 0; // --bvh-width 2|4 (0: the device's default)
  for (int i = 1; i < argc; ++i)
  {
    const std::string a = argv[i];
    auto next = [&]() { return i + 1 < argc ? std::string(argv[++i]) : std::string(); };
    if (a == "--mesh")
      mesh = next();
    else if (a == "--size")
      size = std::stoi(next());
    else if (a == "--image")
      image = static_cast<std::uint32_t>(std::stoul(next()));
    else if (a == "--methods")
      methods = next();
    else if (a == "--frames")
      frames = std::stoi(next());
    else if (a == "--step-cells")
      stepCells = std::stod(next());
    else if (a == "--progress")
      progress = true;
    else if (a == "--no-plain")
      plain = false;
    else if (a == "--no-occupancy")
      occupancy = false;
    else if (a == "--no-tet-records")
      tetRecords = false;
    else if (a == "--no-bvh-starts")
      bvhStarts = false;
    else if (a == "--bvh-width")
      bvhWidth = static_cast<unsigned>(std::stoul(next()));
    else if (a == "--adaptive")
      adaptiveBlock = static_cast<std::uint32_t>(std::stoul(next()));
    else if (a == "--adaptive-tolerance")
      adaptiveTolerance = std::stod(next());
    else
    {
      std::cerr << "usage: rqv-bench-render --mesh KIND --size N [--image 1024] [--methods a,b] [--frames 3]"
                   " [--step-cells 0.5] [--no-plain] [--no-occupancy] [--no-tet-records] [--no-bvh-starts] [--bvh-width 2|4] [--adaptive BLOCK [--adaptive-tolerance 0.02]]\n";
      return 2;
    }
  }
  try
  {
    Mesh m = procedural::namedMesh(mesh, size);
    procedural::addPointField(m, procedural::smoothField);
    auto device = std::make_shared<Device>(DeviceOptions::fromEnvironment());
    const double cellSize = 1.0 / size;
    RenderRequest request = frame(image, stepCells * cellSize);
    RenderTuning tuning;
    tuning.occupancy = occupancy;
    tuning.tetRecords = tetRecords;
    tuning.bvhStarts = bvhStarts;
    std::vector<std::uint32_t> pixels(std::size_t(image) * image);
    std::stringstream list(methods);
    std::string name;
    while (std::getline(list, name, ','))
    {
      const Method method = parseMethod(name);
      BuildOptions build = BuildOptions::forDevice(*device);
      if (bvhWidth)
        build.bvhWidth = bvhWidth;
      Scene scene(device, m, build);
      SceneTuning::setRenderTuning(scene, tuning);
      const auto built = std::chrono::steady_clock::now();
      std::string lastStage;
      if (progress)
        scene.setProgress([&](double, const char* stage) {
          if (lastStage == stage)
            return;
          lastStage = stage;
          std::fprintf(stderr, "rqv-bench-render: %s: %.3f s: %s\n", name.c_str(),
            std::chrono::duration<double>(std::chrono::steady_clock::now() - built).count(), stage);
        });
      double bestGpu = 1e30; // the coherent frames' device time (timestamps)
      auto timeFrames = [&](bool coherent) {
        request.coherent = coherent;
        const auto start = std::chrono::steady_clock::now();
        scene.render(method, request, pixels.data()); // the first frame prepares
        const double first = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        double best = 1e30;
        for (int f = 0; f < frames; ++f)
        {
          scene.render(method, request, pixels.data());
          best = std::min(best, scene.lastKernelSeconds());
          if (coherent && scene.lastGpuSeconds() >= 0)
            bestGpu = std::min(bestGpu, scene.lastGpuSeconds());
        }
        return std::make_pair(first, best);
      };
      const auto coherent = timeFrames(true);
      const auto plainTimes = plain ? timeFrames(false) : std::make_pair(0.0, 0.0);
      double alpha = 0;
      for (std::uint32_t p : pixels)
        alpha += double(p >> 24) / 255.0;
      // Adaptive sampling against the full frame just made: its time, the rays it traced, how far its
      // pixels are from the full frame's, and whether its lattice nodes are exactly the full frame's.
      std::string adaptive;
      if (adaptiveBlock > 1)
      {
        request.coherent = true;
        request.adaptiveBlock = adaptiveBlock;
        request.adaptiveTolerance = adaptiveTolerance;
        std::vector<std::uint32_t> sparse(pixels.size());
        double best = 1e30;
        for (int f = 0; f <= frames; ++f)
        {
          scene.render(method, request, sparse.data());
          if (f > 0 || frames == 0)
            best = std::min(best, scene.lastKernelSeconds());
        }
        const double traced = double(scene.lastRenderRays()) / double(pixels.size());
        const std::uint32_t step = adaptiveLatticeStep(request); // the lattice's spacing
        request.adaptiveBlock = 1;
        std::size_t latticeMismatches = 0;
        double squared = 0;
        unsigned worst = 0;
        for (std::uint32_t y = 0; y < image; ++y)
          for (std::uint32_t x = 0; x < image; ++x)
          {
            const std::size_t i = std::size_t(y) * image + x;
            const bool node = (x % step == 0 || x == image - 1) && (y % step == 0 || y == image - 1);
            latticeMismatches += node && sparse[i] != pixels[i];
            for (int c = 0; c < 32; c += 8)
            {
              const int d = int((sparse[i] >> c) & 255u) - int((pixels[i] >> c) & 255u);
              squared += double(d * d);
              worst = std::max(worst, unsigned(std::abs(d)));
            }
          }
        char text[320];
        std::snprintf(text, sizeof text,
          ", \"adaptive_block\": %u, \"adaptive_tolerance\": %.3g, \"adaptive_frame_s\": %.4f, \"adaptive_traced\": %.4f,"
          " \"adaptive_rmse_vs_full\": %.5f, \"adaptive_max_vs_full\": %.4f, \"adaptive_lattice_mismatches\": %zu",
          adaptiveBlock, adaptiveTolerance, best, traced, std::sqrt(squared / (4.0 * pixels.size())) / 255.0,
          worst / 255.0, latticeMismatches);
        adaptive = text;
      }
      std::printf("{\"mesh\": \"%s\", \"cells\": %zu, \"method\": \"%s\", \"device\": \"%s\", \"path\": \"%s\","
                  " \"bvh_width\": %u, \"image\": %u, \"step\": %.5g, \"first_frame_s\": %.4f, \"coherent_frame_s\": %.4f,"
                  " \"plain_frame_s\": %.4f, \"coherent_fps\": %.2f, \"coherent_gpu_frame_s\": %.4g, \"mean_alpha\": %.4f%s}\n",
        mesh.c_str(), m.cellCount(), name.c_str(), device->info().describe().c_str(), rayPathName(device->rayPath()),
        build.bvhWidth, image, request.sampleDistance, coherent.first, coherent.second, plainTimes.second, 1.0 / coherent.second,
        bestGpu < 1e30 ? bestGpu : -1.0, alpha / pixels.size(), adaptive.c_str());
      std::fflush(stdout);
    }
  }
  catch (const std::exception& e)
  {
    std::cerr << "rqv-bench-render: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
