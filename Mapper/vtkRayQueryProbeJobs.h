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

// One array of the source filled into its output array for a block (same value type, AOS output: the
// field list creates it with vtkAbstractArray::CreateArray): zeros where no cell was found (vtkProbeFilter's
// Fill(0)), else Derived::Fill writes the point's tuple.
template <typename SrcArrayT, typename Derived>
struct ArrayJob : Job
{
  using T = vtk::GetAPIType<SrcArrayT>;
  SrcArrayT* Src;
  vtkAOSDataArrayTemplate<T>* Dst;
  int Components;

  ArrayJob(SrcArrayT* src, vtkAOSDataArrayTemplate<T>* dst)
    : Src(src)
    , Dst(dst)
    , Components(dst->GetNumberOfComponents())
  {
  }

  void Run(const Block& b) override
  {
    const auto src = vtk::DataArrayValueRange(this->Src);
    T* const base = this->Dst->GetPointer(0);
    for (vtkIdType i = 0; i < b.Count; ++i)
    {
      T* out = base + b.To[i] * this->Components;
      if (b.Corners[i] == 0)
        std::fill(out, out + this->Components, static_cast<T>(0));
      else
        static_cast<Derived*>(this)->Fill(src, b, i, out);
    }
  }
};

// A point array interpolated from the corners' weights; integers rounded as vtkGenericDataArray's
// InterpolateTuple rounds them, or (Nearest) the nearest corner's tuple.
template <typename SrcArrayT>
struct PointJob : ArrayJob<SrcArrayT, PointJob<SrcArrayT>>
{
  using Base = ArrayJob<SrcArrayT, PointJob<SrcArrayT>>;
  using T = typename Base::T;
  bool Nearest;

  PointJob(SrcArrayT* src, vtkAOSDataArrayTemplate<T>* dst, bool nearest)
    : Base(src, dst)
    , Nearest(nearest)
  {
  }

  template <typename Range>
  void Fill(const Range& src, const Block& b, vtkIdType i, T* out) const
  {
    const int nc = this->Components, n = b.Corners[i];
    const vtkIdType* ids = b.Ids + i * kMaxCorners;
    const double* w = b.Weights + i * kMaxCorners;
    if (this->Nearest)
    {
      const vtkIdType from = nearestCorner(ids, w, n) * nc;
      for (int c = 0; c < nc; ++c)
        out[c] = src[from + c];
      return;
    }
    for (int c = 0; c < nc; ++c)
    {
      double value = 0.0;
      for (int j = 0; j < n; ++j)
        value += w[j] * static_cast<double>(src[ids[j] * nc + c]);
      vtkMath::RoundDoubleToIntegralIfNecessary(value, out + c);
    }
  }
};

// A cell array copied from the cell that holds each point (vtkProbeFilter's CopyTuple).
template <typename SrcArrayT>
struct CellJob : ArrayJob<SrcArrayT, CellJob<SrcArrayT>>
{
  using Base = ArrayJob<SrcArrayT, CellJob<SrcArrayT>>;
  using T = typename Base::T;
  using Base::Base;

  template <typename Range>
  void Fill(const Range& src, const Block& b, vtkIdType i, T* out) const
  {
    const vtkIdType from = b.Cell[i] * this->Components;
    for (int c = 0; c < this->Components; ++c)
      out[c] = src[from + c];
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
