#include "vtkRayQueryImageDisplay.h"

#include <vtkOpenGLRenderUtilities.h>
#include <vtkOpenGLRenderWindow.h>
#include <vtkOpenGLShaderCache.h>
#include <vtkOpenGLState.h>
#include <vtkOpenGLVertexArrayObject.h>
#include <vtkRenderer.h>
#include <vtkShaderProgram.h>
#include <vtkSmartPointer.h>
#include <vtkTextureObject.h>
#include <vtk_glew.h>

#include <algorithm>
#include <vector>

namespace
{
const char* const vertexShader = R"(//VTK::System::Dec
in vec4 vertexMC;
in vec2 tcoordMC;
out vec2 tcoordVC;
void main()
{
  tcoordVC = tcoordMC;
  gl_Position = vertexMC;
}
)";

const char* const fragmentShader = R"(//VTK::System::Dec
//VTK::Output::Dec
in vec2 tcoordVC;
uniform sampler2D source;
void main()
{
  gl_FragData[0] = texture2D(source, tcoordVC);
}
)";
} // namespace

struct vtkRayQueryImageDisplay::Internals
{
  vtkSmartPointer<vtkTextureObject> Texture = vtkSmartPointer<vtkTextureObject>::New();
  vtkSmartPointer<vtkOpenGLVertexArrayObject> Vao = vtkSmartPointer<vtkOpenGLVertexArrayObject>::New();
  vtkShaderProgram* Program = nullptr; // owned by the window's shader cache
  std::vector<std::uint32_t> Footprint;
};

vtkRayQueryImageDisplay::vtkRayQueryImageDisplay()
  : Impl(new Internals)
{
}

vtkRayQueryImageDisplay::~vtkRayQueryImageDisplay() = default;

std::size_t vtkRayQueryImageDisplay::Draw(
  vtkRenderer* ren, const std::uint32_t* rgba, int width, int height, float ndcDepth)
{
  auto* window = vtkOpenGLRenderWindow::SafeDownCast(ren->GetRenderWindow());
  if (!window || width <= 0 || height <= 0)
    return 0;
  // The rectangle around the pixels that are not fully transparent: with premultiplied colours a zero
  // pixel leaves the frame as it was. One transparent pixel is kept around it, so that its edges are
  // filtered as they are with every pixel drawn.
  int lo[2] = { width, height }, hi[2] = { -1, -1 };
  for (int j = 0; j < height; ++j)
  {
    const std::uint32_t* row = rgba + std::size_t(j) * width;
    int first = 0, last = width - 1;
    while (first < width && row[first] == 0)
      ++first;
    if (first == width)
      continue;
    while (row[last] == 0)
      --last;
    lo[0] = std::min(lo[0], first);
    hi[0] = std::max(hi[0], last);
    lo[1] = std::min(lo[1], j);
    hi[1] = j;
  }
  if (hi[1] < 0)
    return 0;
  const int size[2] = { width, height };
  for (int a = 0; a < 2; ++a)
  {
    lo[a] = std::max(0, lo[a] - 1);
    hi[a] = std::min(size[a] - 1, hi[a] + 1);
  }
  const int w = hi[0] - lo[0] + 1, h = hi[1] - lo[1] + 1;
  Internals& impl = *this->Impl;
  impl.Footprint.resize(std::size_t(w) * h);
  for (int j = 0; j < h; ++j)
    std::copy_n(rgba + std::size_t(lo[1] + j) * width + lo[0], w, impl.Footprint.data() + std::size_t(j) * w);

  impl.Texture->SetContext(window);
  impl.Texture->SetMinificationFilter(vtkTextureObject::Linear);
  impl.Texture->SetMagnificationFilter(vtkTextureObject::Linear);
  impl.Texture->SetWrapS(vtkTextureObject::ClampToEdge);
  impl.Texture->SetWrapT(vtkTextureObject::ClampToEdge);
  impl.Texture->Create2DFromRaw(w, h, 4, VTK_UNSIGNED_CHAR, impl.Footprint.data());

  vtkShaderProgram* program = window->GetShaderCache()->ReadyShaderProgram(vertexShader, fragmentShader, "");
  if (!program)
    return 0;
  if (program != impl.Program)
  {
    impl.Program = program;
    impl.Vao->ShaderProgramChanged();
  }
  vtkOpenGLState* state = window->GetState();
  vtkOpenGLState::ScopedglDepthMask depthMask(state);
  vtkOpenGLState::ScopedglEnableDisable blend(state, GL_BLEND);
  vtkOpenGLState::ScopedglBlendFuncSeparate blendFunction(state);
  state->vtkglDepthMask(GL_FALSE);
  state->vtkglEnable(GL_BLEND);
  state->vtkglBlendFunc(GL_ONE, GL_ONE_MINUS_SRC_ALPHA);

  // The quad covers the rectangle's pixels. Its texture coordinates sample the image where VTK's
  // vtkRayCastImageDisplayHelper samples the whole image, whose quad edges fall on the first and last
  // texel centres: window position f (in image pixels) reads texel position 0.5 + f (n - 1) / n. So the
  // image on screen is the helper's, with only the rectangle drawn.
  float ndc[2][2], texture[2][2];
  for (int a = 0; a < 2; ++a)
  {
    const int n = size[a], extent = hi[a] - lo[a] + 1;
    for (int side = 0; side < 2; ++side)
    {
      const double f = side ? hi[a] + 1 : lo[a];
      ndc[a][side] = static_cast<float>(2.0 * f / n - 1.0);
      texture[a][side] = static_cast<float>((0.5 + f * (n - 1) / n - lo[a]) / extent);
    }
  }
  float verts[12] = { ndc[0][0], ndc[1][0], ndcDepth, ndc[0][1], ndc[1][0], ndcDepth, ndc[0][1], ndc[1][1], ndcDepth,
    ndc[0][0], ndc[1][1], ndcDepth };
  float tcoords[8] = { texture[0][0], texture[1][0], texture[0][1], texture[1][0], texture[0][1], texture[1][1],
    texture[0][0], texture[1][1] };
  impl.Texture->Activate();
  program->SetUniformi("source", impl.Texture->GetTextureUnit());
  vtkOpenGLRenderUtilities::RenderQuad(verts, tcoords, program, impl.Vao);
  impl.Texture->Deactivate();
  return std::size_t(w) * h;
}

void vtkRayQueryImageDisplay::ReleaseGraphicsResources(vtkWindow* window)
{
  this->Impl->Texture->ReleaseGraphicsResources(window);
  this->Impl->Vao->ReleaseGraphicsResources();
  this->Impl->Program = nullptr;
}
