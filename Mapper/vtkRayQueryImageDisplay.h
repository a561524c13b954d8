// Draws the ray marcher's image into the renderer (the mapper's last step): premultiplied RGBA8 blended
// over what is already drawn, without writing depth, at a given depth so that opaque geometry in front
// still hides it. The image on screen is the one VTK's vtkRayCastImageDisplayHelper draws (the same
// texture coordinates, linear filtering), but only the rectangle around the pixels that are not fully
// transparent is uploaded and drawn: on llvmpipe the helper's whole-window textured quad costs a large
// share of an adaptive frame.
#pragma once

#include <cstdint>
#include <memory>

class vtkRenderer;
class vtkWindow;

class vtkRayQueryImageDisplay
{
public:
  vtkRayQueryImageDisplay();
  ~vtkRayQueryImageDisplay();

  // `rgba`: width x height pixels, row 0 at the bottom, covering the renderer's viewport (magnified
  // where the image is smaller than the viewport). ndcDepth: where the quad is drawn.
  // Returns the number of pixels drawn (0 when every pixel is transparent).
  std::size_t Draw(vtkRenderer* ren, const std::uint32_t* rgba, int width, int height, float ndcDepth);
  void ReleaseGraphicsResources(vtkWindow* window);

private:
  struct Internals;
  std::unique_ptr<Internals> Impl;
};
