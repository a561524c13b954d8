// The marcher's colour (included by march.glsl, after the sampled values): a value's colour and attenuation
// through the transfer functions (or the dependent components themselves), the blend modes'
// normalisation, VTK's headlight shading by the field's gradient, and a stretch between two samples
// composited front to back with the scalar linear between them.

bool dependentComponents(RenderFrameBuffer frame) { return (frame.f.flags & RQV_RENDER_DEPENDENT) != 0u; }

// Whether every value with components in [lo, hi] maps to zero opacity: each component's table (linear
// between entries, so the entries around both ends count too), or the dependent alpha.
bool transparentRange(RenderFrameBuffer frame, vec4 lo, vec4 hi)
{
  for (uint c = 0u; c < COMPONENTS; ++c)
    if (!(lo[c] <= hi[c]))
      return false; // NaN among the values: no skipping
  if (dependentComponents(frame))
    return (COMPONENTS == 4u ? hi.w : hi.y) <= 0.0;
  const float last = float(frame.f.entries - 1u);
  for (uint c = 0u; c < COMPONENTS; ++c)
  {
    const uint a = uint(clamp((lo[c] - frame.f.componentMin[c]) * frame.f.componentScale[c], 0.0, last));
    const uint b = uint(ceil(clamp((hi[c] - frame.f.componentMin[c]) * frame.f.componentScale[c], 0.0, last)));
    if (frame.f.opaqueFrom.v[c * frame.f.entries + a] <= b)
      return false;
  }
  return true;
}

// One component's colour and attenuation (per unit length) at its scalar.
vec4 componentTransfer(RenderFrameBuffer frame, uint c, float scalar)
{
  const float x = clamp((scalar - frame.f.componentMin[c]) * frame.f.componentScale[c], 0.0, float(frame.f.entries - 1u));
  const uint i = min(uint(x), frame.f.entries - 2u) + c * frame.f.entries;
  return mix(frame.f.transfer.v[i], frame.f.transfer.v[i + 1u], x - float(i - c * frame.f.entries));
}

// Colour and attenuation (per unit length) at a value. Independent components mix as VTK's unstructured
// ray integrators mix them, as clouds of particles: the attenuations add, the colours weighted by them.
vec4 transferFunction(RenderFrameBuffer frame, vec4 value)
{
  if (dependentComponents(frame))
    return COMPONENTS == 4u ? vec4(value.rgb, max(value.a, 0.0) * frame.f.dependentScale)
                            : vec4(value.xxx, max(value.y, 0.0) * frame.f.dependentScale);
  vec4 mixed = componentTransfer(frame, 0u, value.x);
  for (uint c = 1u; c < COMPONENTS; ++c)
  {
    const vec4 d = componentTransfer(frame, c, value[c]);
    const float sum = mixed.a + d.a;
    if (sum > 1e-8)
      mixed = vec4((mixed.rgb * mixed.a + d.rgb * d.a) / sum, sum);
  }
  return mixed;
}

// Composites a stretch of the ray of length `len` over which the scalar goes linearly from sa to sb: VTK's
// homogeneous integration on pieces, one per transfer-table entry the scalar crosses (up to
// RQV_RENDER_MAX_PIECES), so that a narrow peak of the transfer function between two samples is integrated,
// not stepped over.
#define RQV_RENDER_MAX_PIECES 16
// The other blend modes' accumulators over the ray (vtkVolumeMapper's modes, in the unstructured
// setting: the field's extreme along the ray, exact for a field linear between the stretches' ends; the
// average and the sum as integrals over the ray's length).
float blendExtreme = 0.0;
bool blendAny = false;
float blendSum = 0.0, blendLength = 0.0;

// Component 0 normalised over the data's range, as VTK's image mappers read their texture.
float normalised(RenderFrameBuffer frame, float s) { return (s - frame.f.normalMin) * frame.f.normalScale; }

// Shading (SHADE): the normalised gradient of the field and the direction to the eye where the stretch
// being composited starts (shadeAt), as VTK's image mappers shade each sample.
vec3 shadeNormal = vec3(0.0), shadeView = vec3(0.0);
float gradientFactor = 1.0; // GRADIENT_OPACITY: the stretch's opacity scale

// The gradient of component 0 in world units at parametric coordinates pc of a cell: the shape
// functions' derivatives through the inverse of the cell's Jacobian (constant in a tet); zero for cell data.
vec3 fieldGradient(uint cell, vec3 pc)
{
  if (CELL_SCALARS)
    return vec3(0.0);
  const uint n = cellPointCount(cell), first = cellFirstIndex(cell);
  vec3 d[8];
  shapeDerivatives(n, pc, d);
  mat3 jacobian = mat3(0.0); // columns: dx/dr, dx/ds, dx/dt
  vec3 parametric = vec3(0.0); // (df/dr, df/ds, df/dt)
  for (uint k = 0u; k < 8u; ++k)
    if (k < n)
    {
      const uint point = cellPoint(first, k);
      jacobian += outerProduct(meshVertex(point), d[k]);
      parametric += tupleValue(point).x * d[k];
    }
  const float det = determinant(jacobian);
  return abs(det) > 0.0 ? transpose(inverse(jacobian)) * parametric : vec3(0.0);
}

// VTK's headlight model (vtkVolumeShaderComposer, two-sided): ambient plus diffuse times the colour, plus
// specular; a sample without a gradient gets the ambient term alone, as there.
vec3 shaded(RenderFrameBuffer frame, vec3 c)
{
  const vec3 l = frame.f.lightDirection;
  const vec3 h = normalize(l + shadeView);
  const float nDotL = abs(dot(shadeNormal, l)), nDotH = abs(dot(shadeNormal, h));
  return frame.f.shadeAmbient * c + frame.f.shadeDiffuse * nDotL * frame.f.lightDiffuse * c +
    frame.f.shadeSpecular * pow(nDotH, frame.f.shadePower) * frame.f.lightSpecular;
}

void compositeStretch(RenderFrameBuffer frame, inout vec4 colour, vec4 sa, vec4 sb, float len)
{
  if (!(len > 0.0) || noValue(sa) || noValue(sb))
    return;
  if (BLEND == RQV_BLEND_MAXIMUM || BLEND == RQV_BLEND_MINIMUM)
  {
    const float e = BLEND == RQV_BLEND_MAXIMUM ? max(sa.x, sb.x) : min(sa.x, sb.x);
    blendExtreme = !blendAny ? e : BLEND == RQV_BLEND_MAXIMUM ? max(blendExtreme, e) : min(blendExtreme, e);
    blendAny = true;
    return;
  }
  float crossed = 0.0;
  for (uint c = 0u; c < COMPONENTS; ++c)
    crossed = max(crossed, abs(sb[c] - sa[c]) * frame.f.componentScale[c]);
  const int pieces = int(clamp(ceil(crossed), 1.0, float(RQV_RENDER_MAX_PIECES)));
  const float piece = len / float(pieces);
  if (BLEND == RQV_BLEND_AVERAGE || BLEND == RQV_BLEND_ADDITIVE)
  {
    // VTK's image mappers weigh each sample's normalised scalar by its opacity: here each piece's, by its
    // length (per unit distance for the average, per sample distance for the sum, as theirs count samples).
    for (int j = 0; j < pieces; ++j)
    {
      const float sc = mix(sa.x, sb.x, (float(j) + 0.5) / float(pieces));
      const float opacity = clamp(componentTransfer(frame, 0u, sc).a * frame.f.opacityUnit, 0.0, 1.0);
      blendAny = true;
      if (BLEND == RQV_BLEND_ADDITIVE)
      {
        const float corrected = 1.0 - pow(1.0 - min(opacity, 0.999999), frame.f.sampleDistance / frame.f.opacityUnit);
        blendSum += corrected * normalised(frame, sc) * piece / frame.f.sampleDistance;
      }
      else if (sc >= frame.f.averageMin && sc <= frame.f.averageMax)
      {
        blendSum += opacity * normalised(frame, sc) * piece;
        blendLength += piece;
      }
    }
    return;
  }
  for (int j = 0; j < pieces; ++j)
  {
    const vec4 c = transferFunction(frame, mix(sa, sb, (float(j) + 0.5) / float(pieces)));
    const float a = 1.0 - exp(-c.a * (GRADIENT_OPACITY ? gradientFactor : 1.0) * piece);
    colour.rgb += (1.0 - colour.a) * a * (SHADE ? shaded(frame, c.rgb) : c.rgb);
    colour.a += (1.0 - colour.a) * a;
  }
}
