// The probe filter's interpolation jobs: one per output array, each filling its array for blocks of
// located points (point arrays from the weights, cell arrays from the cell). Private to
// vtkRayQueryProbeFilter.
#pragma once

#include "vtkRayQueryProbeCells.h"

#include <vtkAOSDataArrayTemplate.h>
#include <vtkArrayDispatch.h>
#include <vtkDataArrayRange.h>
#include <cmath>
#include <limits>
#include <memory>

namespace rqv_probe
{

// Points handled together by one thread: their weights and point ids stay in cache while every array
// is interpolated from them.
constexpr vtkIdType kBlock = 256;

// What a block of points found: per point its cell (-1: nothing to interpolate), corner count, ids, weights.
struct Block
{
  vtkIdType Count = 0;
  vtkIdType To[kBlock]; // the output tuple of each point
  vtkIdType Cell[kBlock];
  int Corners[kBlock];
  vtkIdType Ids[kBlock * kMaxCorners];
  double Weights[kBlock * kMaxCorners];
};

// vtkDataSetAttributesFieldList's nearest-neighbour choice for categorical data (CategoricalData): it
// keeps the running maximum in a vtkIdType, so the last corner whose weight exceeds the truncated maximum
// wins. Reproduced as is, so that outputs are equal.
inline vtkIdType nearestCorner(const vtkIdType* ids, const double* weights, int n)
{
  vtkIdType maxId = ids[0];
  vtkIdType maxWeight = 0;
  for (int j = 0; j < n; ++j)
    if (weights[j] > maxWeight)
    {
      maxWeight = static_cast<vtkIdType>(weights[j]);
      maxId = ids[j];
    }
  return maxId;
}

struct Job
{
  virtual ~Job() = default;
  virtual void Run(const Block& block) = 0;
};

// One point array of the source interpolated into its output array (same value type, AOS output: the
// field list creates it with vtkAbstractArray::CreateArray). Integers rounded as vtkGenericDataArray's
// InterpolateTuple rounds them; zeros where no cell was found (vtkProbeFilter's Fill(0)).
template <typename SrcArrayT>
struct PointJob : Job
{
  using T = vtk::GetAPIType<SrcArrayT>;
  SrcArrayT* Src;
  vtkAOSDataArrayTemplate<T>* Dst;
  int Components;
  bool Nearest;

  PointJob(SrcArrayT* src, vtkAOSDataArrayTemplate<T>* dst, bool nearest)
    : Src(src)
    , Dst(dst)
    , Components(dst->GetNumberOfComponents())
    , Nearest(nearest)
  {
  }

  void Run(const Block& b) override
  {
    const auto src = vtk::DataArrayValueRange(this->Src);
    const int nc = this->Components;
    T* const base = this->Dst->GetPointer(0);
    for (vtkIdType i = 0; i < b.Count; ++i)
    {
      T* out = base + b.To[i] * nc;
      const int n = b.Corners[i];
      const vtkIdType* ids = b.Ids + i * kMaxCorners;
      const double* w = b.Weights + i * kMaxCorners;
      if (n == 0)
      {
        std::fill(out, out + nc, static_cast<T>(0));
      }
      else if (this->Nearest)
      {
        const vtkIdType from = nearestCorner(ids, w, n) * nc;
        for (int c = 0; c < nc; ++c)
          out[c] = src[from + c];
      }
      else
      {
        for (int c = 0; c < nc; ++c)
        {
          double value = 0.0;
          for (int j = 0; j < n; ++j)
            value += w[j] * static_cast<double>(src[ids[j] * nc + c]);
          vtkMath::RoundDoubleToIntegralIfNecessary(value, out + c);
        }
      }
    }
  }
};

// One cell array of the source copied from the cell that holds each point (vtkProbeFilter's CopyTuple).
template <typename SrcArrayT>
struct CellJob : Job
{
  using T = vtk::GetAPIType<SrcArrayT>;
  SrcArrayT* Src;
  vtkAOSDataArrayTemplate<T>* Dst;
  int Components;

  CellJob(SrcArrayT* src, vtkAOSDataArrayTemplate<T>* dst)
    : Src(src)
    , Dst(dst)
    , Components(dst->GetNumberOfComponents())
  {
  }

  void Run(const Block& b) override
  {
    const auto src = vtk::DataArrayValueRange(this->Src);
    const int nc = this->Components;
    T* const base = this->Dst->GetPointer(0);
    for (vtkIdType i = 0; i < b.Count; ++i)
    {
      T* out = base + b.To[i] * nc;
      if (b.Corners[i] == 0)
      {
        std::fill(out, out + nc, static_cast<T>(0));
        continue;
      }
      const vtkIdType from = b.Cell[i] * nc;
      for (int c = 0; c < nc; ++c)
        out[c] = src[from + c];
    }
  }
};

struct MakeJob
{
  vtkAbstractArray* Dst;
  bool Cell;
  bool Nearest;
  std::unique_ptr<Job> Result;

  template <typename SrcArrayT>
  void operator()(SrcArrayT* src)
  {
    using T = vtk::GetAPIType<SrcArrayT>;
    auto* dst = vtkAOSDataArrayTemplate<T>::FastDownCast(this->Dst);
    if (!dst || dst->GetDataType() != src->GetDataType() ||
      dst->GetNumberOfComponents() != src->GetNumberOfComponents())
      return;
    if (this->Cell)
      this->Result.reset(new CellJob<SrcArrayT>(src, dst));
    else
      this->Result.reset(new PointJob<SrcArrayT>(src, dst, this->Nearest));
  }
};

} // namespace rqv_probe
