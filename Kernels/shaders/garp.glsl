// Ray / bilinear-patch crossings, after Reshetov's GARP ("Cool Patches", Ray Tracing Gems 2019): for each
// u the patch is a line from A(u) to B(u); the ray meets that line where the triple product
// [A(u) - o, d, B(u) - A(u)] vanishes, a quadratic in u; t and v follow from the line-line intersection.
#ifndef RQV_GARP_GLSL
#define RQV_GARP_GLSL

// Counts the crossings of the ray o + t d, 0 < t < tmax, with the patch
// P(u, v) = lerp(lerp(q00, q10, u), lerp(q01, q11, u), v), u, v in [0, 1]. `nearest` gets the smallest |t|
// of a crossing of the whole line (behind o too): o lies within that distance of the patch.
int patchCrossings(vec3 o, vec3 d, float tmax, vec3 q00, vec3 q10, vec3 q11, vec3 q01, out float nearest)
{
  nearest = 3.0e38;
  const vec3 a0 = q00 - o, a1 = q10 - o;
  const vec3 e0 = q01 - q00, e1 = q11 - q10;
  // f(u) = F0 (1 - u)^2 + M u (1 - u) + F1 u^2
  const float f0 = dot(cross(a0, d), e0);
  const float f1 = dot(cross(a1, d), e1);
  const float m = dot(cross(a0, d), e1) + dot(cross(a1, d), e0);
  const float a = f0, b = m - 2.0 * f0, c = f0 + f1 - m;
  float roots[2];
  int rootCount = 0;
  if (abs(c) <= 1e-7 * (abs(a) + abs(b)))
  {
    if (b != 0.0)
      roots[rootCount++] = -a / b; // a trapezoid: f is linear in u
  }
  else
  {
    const float disc = b * b - 4.0 * a * c;
    if (disc >= 0.0)
    {
      const float q = -0.5 * (b + (b >= 0.0 ? sqrt(disc) : -sqrt(disc)));
      roots[rootCount++] = q / c;
      if (q != 0.0)
        roots[rootCount++] = a / q;
    }
  }
  int crossings = 0;
  // For `nearest`, the patch's edges count with a little slack: a point on an edge has u or v rounded
  // just outside [0, 1].
  const float slack = 1e-5;
  for (int i = 0; i < rootCount; ++i)
  {
    const float u = roots[i];
    if (!(u >= -slack && u <= 1.0 + slack))
      continue;
    const vec3 w = mix(a0, a1, u); // A(u) - o
    const vec3 e = mix(e0, e1, u); // B(u) - A(u)
    const vec3 n = cross(d, e);
    const float nn = dot(n, n);
    if (!(nn > 0.0))
      continue; // the ray runs along the patch line
    const float t = dot(cross(w, e), n) / nn;
    const float v = dot(cross(w, d), n) / nn;
    if (v >= -slack && v <= 1.0 + slack)
      nearest = min(nearest, abs(t));
    if (u >= 0.0 && u <= 1.0 && v >= 0.0 && v <= 1.0 && t > 0.0 && t < tmax)
      ++crossings;
  }
  return crossings;
}

#endif
