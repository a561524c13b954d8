// bvh: the paper's software reference (cuda-bvh). Depth-first traversal of a binary BVH over cell
// boxes with a stack in registers; point-in-cell tests at the leaves; the first cell that holds p wins.
// Needs no ray-tracing hardware or driver support: the fallback on every device.

// Deep enough for the builder's depth limit (BvhBuilder caps depth at 60).
#define RQV_BVH_STACK 64

int locate(vec3 p, uint query, out vec3 pc)
{
  pc = vec3(0.0);
  uint stack[RQV_BVH_STACK];
  int top = 0;
  uint node = 0;
  for (;;)
  {
    const BvhNode n = params.bvhNodes.v[node];
    if (all(greaterThanEqual(p, n.lo)) && all(lessThanEqual(p, n.hi)))
    {
      if (n.count == 0)
      {
        stack[top++] = n.leftOrFirst + 1;
        node = n.leftOrFirst;
        continue;
      }
      for (uint cell = n.leftOrFirst; cell < n.leftOrFirst + n.count; ++cell)
        if (pointInCell(cell, p, pc))
          return int(cell);
    }
    if (top == 0)
      return -1;
    node = stack[--top];
  }
}
