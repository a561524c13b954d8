// Internal: what each of the five methods provides on the host side. One file per method beside its
// GLSL (methods/<name>.glsl); the query kernel (shaders/query.glsl) includes the method's locate().
#pragma once

#include "Kernels/BoxGrid.h"
#include "Kernels/FaceSharing.h"
#include "Kernels/Kernel.h"
#include "Kernels/SceneData.h"
#include "Kernels/SceneTuning.h"

#include <functional>
#include <memory>

namespace rqv
{

struct MethodContext
{
  Device& device;
  const SceneData& data;
  SharedBuffers& buffers;
  const Scene::Progress& progress;
  // The shared faces of the mesh, computed once for the methods that need them.
  std::function<const FaceSet&()> faces;
  const BuildOptions& build;
};

class MethodImpl
{
public:
  explicit MethodImpl(MethodContext& context)
    : context_(context)
  {
  }
  virtual ~MethodImpl() = default;

  virtual Method method() const = 0;
  virtual bool usesRayTracing() const { return true; }
  virtual BufferNeeds needs(Output output) const = 0;
  // Builds the method's own structures (once); allocations count in memory().
  virtual void build() = 0;
  // Sets the method's own buffer addresses in the kernel's push constants.
  virtual void fill(gpu::QueryParams& params) const = 0;
  virtual VkAccelerationStructureKHR accelerationStructure() const { return VK_NULL_HANDLE; }
  virtual KernelShaders shaders(RayPath path) const = 0;
  // Face methods decide whether the final test and the bilinear-patch test are needed.
  virtual void specialise(Specialisation& specialisation) const { (void)specialisation; }
  // bvh only: Bvh.h's startsPerVoxel over its tree, where the point queries of samples in each voxel of
  // `grid` may start. Empty: the method has no such tree.
  virtual std::vector<std::uint32_t> subtreeStarts(const BoxGrid& grid, const std::vector<Box>& boxes) const
  {
    (void)grid;
    (void)boxes;
    return {};
  }

  MemoryTracker& memory() { return memory_; }
  bool built = false;

protected:
  // bvh and rt-bvh, which test candidate cells: BuildOptions::tetCorners where every cell is a tet.
  bool usesTetCorners() const { return context_.build.tetCorners && context_.data.cellStride == 4; }
  // What their candidates' tests read: the tets' own corners, or the point ids and points; with the
  // corners, the ids and points only for interpolating per-point scalars in the cell found.
  BufferNeeds candidateTestNeeds(Output output) const
  {
    BufferNeeds n;
    n.tetCorners = usesTetCorners();
    const bool interpolates = output == Output::Scalar && context_.data.association != ScalarAssociation::Cells;
    n.vertices = n.cells = !n.tetCorners || interpolates;
    n.scalars = output == Output::Scalar;
    return n;
  }

  MethodContext& context_;
  MemoryTracker memory_;
};

std::unique_ptr<MethodImpl> createBvhMethod(MethodContext& context);
std::unique_ptr<MethodImpl> createRtBvhMethod(MethodContext& context);
std::unique_ptr<MethodImpl> createFaceMethod(Method method, MethodContext& context); // part 2

// The shader names of a ray-traced method: ray-query compute kernel, or raygen + hit shaders.
KernelShaders rayTracedShaders(const char* stem, RayPath path, bool procedural);

} // namespace rqv
