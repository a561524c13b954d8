// bvh: the software reference. Host-built binary BVH over the (Morton-sorted) cell boxes, uploaded as
// 64-byte pairs of children or, with BuildOptions::bvhWidth 4, collapsed into 64-byte quantized nodes of
// four; traversal and cell tests in methods/bvh.glsl. Runs on any Vulkan compute device.
#include "Kernels/methods/Method.h"

#include <cstring>
#include <stdexcept>
#include <string>

namespace rqv
{
namespace
{

class BvhMethod final : public MethodImpl
{
public:
  using MethodImpl::MethodImpl;
  Method method() const override { return Method::Bvh; }
  bool usesRayTracing() const override { return false; }

  BufferNeeds needs(Output output) const override { return candidateTestNeeds(output); } // the leaves' tests

  void build() override
  {
    if (context_.progress)
      context_.progress(0.0, "bvh: building");
    width_ = context_.build.bvhWidth;
    if (width_ != 2 && width_ != 4)
      throw std::invalid_argument("BuildOptions::bvhWidth must be 2 or 4, not " + std::to_string(width_));
    const std::vector<Box> boxes = context_.data.queryBoxes();
    const std::vector<BvhNode> binary = buildBvh(boxes, context_.build.bvhLeafSize);
    // Where the wide tree cannot name the leaves, pairs.
    if (width_ == 4 && !quadBvhTakes(boxes.size(), context_.build.bvhLeafSize))
      width_ = 2;
    // The tree in the form the kernel reads (BVH_WIDTH), and its start grid over the same nodes.
    BvhStartGrid grid{};
    if (width_ == 4)
    {
      const std::vector<gpu::BvhQuad> tree = quadBvh(binary);
      upload(tree.data(), tree.size() * sizeof(gpu::BvhQuad));
      if (context_.build.bvhStartGrid)
        grid = buildBvhStartGrid(tree, boxes, context_.build.bvhStartGridCells);
    }
    else
    {
      const std::vector<gpu::BvhPair> tree = pairBvh(binary);
      upload(tree.data(), tree.size() * sizeof(gpu::BvhPair));
      if (context_.build.bvhStartGrid)
        grid = buildBvhStartGrid(tree, boxes, context_.build.bvhStartGridCells);
    }
    // Without the grid, a header alone whose resolution 0 starts every query at the root.
    const std::size_t bytes = sizeof(grid.header) + grid.starts.size() * sizeof(std::uint32_t);
    startGrid_ = Buffer(context_.device, "bvh start grid", bytes, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, MemoryUse::Device, &memory_);
    std::vector<std::uint8_t> packed(bytes);
    std::memcpy(packed.data(), &grid.header, sizeof(grid.header));
    if (!grid.starts.empty())
      std::memcpy(packed.data() + sizeof(grid.header), grid.starts.data(), grid.starts.size() * sizeof(std::uint32_t));
    startGrid_.upload(packed.data(), bytes);
    if (context_.progress)
      context_.progress(1.0, "bvh: built");
  }

  void specialise(Specialisation& s) const override
  {
    s.bvhWidth = width_;
    s.tetCorners = usesTetCorners();
  }

  void fill(gpu::QueryParams& params) const override
  {
    params.bvhPairs = nodes_.address();
    params.faceGroups = startGrid_.address(); // the slot bvh.glsl reads its start grid from
  }

  KernelShaders shaders(RayPath) const override
  {
    KernelShaders s;
    s.main = "query_bvh";
    return s;
  }

  std::vector<std::uint32_t> subtreeStarts(const BoxGrid& grid, const std::vector<Box>& boxes) const override
  {
    // The tree is read back once for this (the host keeps no copy of it).
    if (width_ == 4)
    {
      std::vector<gpu::BvhQuad> tree(nodes_.size() / sizeof(gpu::BvhQuad));
      nodes_.download(tree.data(), tree.size() * sizeof(gpu::BvhQuad));
      return startsPerVoxel(tree, grid, boxes);
    }
    std::vector<gpu::BvhPair> tree(nodes_.size() / sizeof(gpu::BvhPair));
    nodes_.download(tree.data(), tree.size() * sizeof(gpu::BvhPair));
    return startsPerVoxel(tree, grid, boxes);
  }

private:
  void upload(const void* tree, std::size_t bytes)
  {
    nodes_ = Buffer(context_.device, "bvh nodes", bytes, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, MemoryUse::Device, &memory_);
    nodes_.upload(tree, bytes);
  }

  unsigned width_ = 2;
  Buffer nodes_;
  Buffer startGrid_;
};

} // namespace

std::unique_ptr<MethodImpl> createBvhMethod(MethodContext& context)
{
  return std::make_unique<BvhMethod>(context);
}

KernelShaders rayTracedShaders(const char* stem, RayPath path, bool procedural)
{
  KernelShaders s;
  s.accelerationStructures = 1;
  if (path == RayPath::Pipeline)
  {
    s.pipeline = true;
    s.main = std::string("query_") + stem + "_rgen";
    s.miss = "miss_rmiss";
    s.hitGroups.push_back(
      procedural ? HitGroup{ "cell_box_rchit", "cell_box_rint" } : HitGroup{ "face_rchit", "" });
  }
  else
    s.main = std::string("query_") + stem + "_rq";
  return s;
}

} // namespace rqv
