// rt-bvh: the acceleration structure over cell boxes does the traversal (hardware or driver); each
// candidate box gets the shared point-in-cell test; the first confirmed cell ends the ray.
int locate(vec3 p, uint query, out vec3 pc)
{
  return traceCellBoxes(p, pc);
}
