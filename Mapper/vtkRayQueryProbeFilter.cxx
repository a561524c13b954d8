#include "vtkRayQueryProbeFilter.h"

#include "vtkRayQueryLocator.h"
#include "vtkRayQueryLocatorInternals.h"
#include "vtkRayQueryProbeJobs.h"

#include "Kernels/Morton.h"
#include "Kernels/Prefetch.h"
#include "Kernels/Stopwatch.h"

#include <vtkAOSDataArrayTemplate.h>
#include <vtkAppendFilter.h>
#include <vtkArrayDispatch.h>
#include <vtkBoundingBox.h>
#include <vtkCallbackCommand.h>
#include <vtkCellArray.h>
#include <vtkCellData.h>
#include <vtkCellType.h>
#include <vtkCellTypes.h>
#include <vtkCharArray.h>
#include <vtkCommand.h>
#include <vtkCompositeDataIterator.h>
#include <vtkCompositeDataSet.h>
#include <vtkDataArrayRange.h>
#include <vtkDataObject.h>
#include <vtkDataSetAttributes.h>
#include <vtkDataSetAttributesFieldList.h>
#include <vtkDoubleArray.h>
#include <vtkGenericCell.h>
#include <vtkHexahedron.h>
#include <vtkIdList.h>
#include <vtkIdTypeArray.h>
#include <vtkInformation.h>
#include <vtkInformationVector.h>
#include <vtkMath.h>
#include <vtkNew.h>
#include <vtkObjectFactory.h>
#include <vtkPointData.h>
#include <vtkPointSet.h>
#include <vtkPoints.h>
#include <vtkPyramid.h>
#include <vtkSMPTools.h>
#include <vtkSmartPointer.h>
#include <vtkStaticCellLocator.h>
#include <vtkTetra.h>
#include <vtkTypeInt32Array.h>
#include <vtkTypeInt64Array.h>
#include <vtkUnsignedCharArray.h>
#include <vtkUnstructuredGrid.h>
#include <vtkVoxel.h>
#include <vtkWeakPointer.h>
#include <vtkWedge.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <memory>
#include <string>
#include <vector>

vtkStandardNewMacro(vtkRayQueryProbeFilter);

using namespace rqv_probe;

namespace
{


// The index of `array` in `dsa`, -1 if absent.
int indexOf(vtkFieldData* dsa, vtkAbstractArray* array)
{
  for (int i = 0; i < dsa->GetNumberOfArrays(); ++i)
    if (dsa->GetAbstractArray(i) == array)
      return i;
  return -1;
}

} // namespace

struct vtkRayQueryProbeFilter::Internals
{
  vtkNew<vtkRayQueryLocator> Locator;
  vtkNew<vtkCallbackCommand> LocatorProgress;
  bool FastInitialize = false; // InitializeOutputArrays: sizes only (every tuple is written later)
  double KernelSeconds = 0, LocateSeconds = 0, InterpolationSeconds = 0, PreparationSeconds = 0;
  vtkIdType Corrected = 0;
  double CorrectionSeconds = 0;
  std::string LastPath, ResolvedMethod;
  std::string LocatorMethod; // the method the locator runs: Method, with "auto" resolved (RequestData)
  // Per-point scratch of the last run, kept for the next: fresh pages of this size cost more than the sort.
  struct
  {
    std::vector<std::int64_t> Cells;
    std::vector<std::uint32_t> Order, Buckets; // the queries' order (query k is point Order[k]); the sort's scratch
    std::vector<std::vector<std::uint32_t>> BucketCounts;
    std::vector<double> Pcoords, SortedXyz;
    std::vector<std::uint32_t> Local; // host: each query's cell in the host locator's own mesh
  } Scratch;
  vtkRayQueryCompositeMerge Merge; // a composite source as one grid
  double ProgressBase = 0, ProgressScale = 0;
};

vtkRayQueryProbeFilter::vtkRayQueryProbeFilter()
  : Impl(new Internals)
{
  this->SetMethod("auto");
  this->SetCellIdArrayName("vtkCellId");
  // The locator's preparation progress becomes the filter's, scaled into its stage.
  this->Impl->LocatorProgress->SetClientData(this);
  this->Impl->LocatorProgress->SetCallback([](vtkObject*, unsigned long, void* client, void* data) {
    auto* self = static_cast<vtkRayQueryProbeFilter*>(client);
    const double f = data ? *static_cast<double*>(data) : 0.0;
    self->UpdateProgress(self->Impl->ProgressBase + self->Impl->ProgressScale * f);
  });
  this->Impl->Locator->AddObserver(vtkCommand::ProgressEvent, this->Impl->LocatorProgress);
  // The filter reports its locator's errors itself, once (vtkErrorMacro prints only where nothing observes).
  vtkNew<vtkCallbackCommand> quiet;
  this->Impl->Locator->AddObserver(vtkCommand::ErrorEvent, quiet);
}

vtkRayQueryProbeFilter::~vtkRayQueryProbeFilter()
{
  this->SetMethod(nullptr);
  this->SetCellIdArrayName(nullptr);
}

int vtkRayQueryProbeFilter::FillInputPortInformation(int port, vtkInformation* info)
{
  if (!this->Superclass::FillInputPortInformation(port, info))
    return 0;
  if (port == 1)
  {
    info->Set(vtkAlgorithm::INPUT_REQUIRED_DATA_TYPE(), "vtkDataSet");
    info->Append(vtkAlgorithm::INPUT_REQUIRED_DATA_TYPE(), "vtkCompositeDataSet");
  }
  return 1;
}

void vtkRayQueryProbeFilter::InitializeOutputArrays(vtkPointData* outPD, vtkIdType numPts)
{
  if (!this->Impl->FastInitialize)
  {
    this->Superclass::InitializeOutputArrays(outPD, numPts);
    return;
  }
  // Sizes only: the probing writes every tuple of the arrays it handles (zeros outside) and fills the
  // others itself.
  for (int i = 0; i < outPD->GetNumberOfArrays(); ++i)
    if (vtkDataArray* da = outPD->GetArray(i))
      da->SetNumberOfTuples(numPts);
}

vtkUnstructuredGrid* vtkRayQueryProbeFilter::MergedSource(vtkDataObject* object)
{
  return this->Impl->Merge.Merge(object);
}

int vtkRayQueryProbeFilter::FallBack(
  const char* why, vtkInformation* request, vtkInformationVector** inputVector, vtkInformationVector* outputVector)
{
  this->Impl->LastPath = std::string("vtkProbeFilter (") + why + ")";
  vtkDataObject* source = inputVector[1]->GetInformationObject(0)->Get(vtkDataObject::DATA_OBJECT());
  if (!vtkCompositeDataSet::SafeDownCast(source))
    return this->Superclass::RequestData(request, inputVector, outputVector);
  // vtkProbeFilter cannot take the composite itself: its steps, on the merged grid.
  vtkDataSet* input = vtkDataSet::GetData(inputVector[0]);
  vtkDataSet* output = vtkDataSet::GetData(outputVector);
  vtkUnstructuredGrid* grid = this->MergedSource(source);
  output->CopyStructure(input);
  if (grid && this->CategoricalData == 1 && !this->CheckCategorical(grid, output))
    return 1;
  if (grid)
    this->Probe(input, grid, output);
  this->PassAttributeData(input, grid, output);
  return 1;
}

int vtkRayQueryProbeFilter::RequestData(
  vtkInformation* request, vtkInformationVector** inputVector, vtkInformationVector* outputVector)
{
  // A failed update leaves an empty output, as VTK's filters do, never points with arrays half written.
  // The failure was reported once (vtkErrorMacro, with why); returning 1 keeps the executive from
  // reporting it a second time, without the why.
  if (this->RequestProbe(request, inputVector, outputVector))
    return 1;
  if (vtkDataSet* output = vtkDataSet::GetData(outputVector))
    output->Initialize();
  this->Impl->LastPath.clear();
  return 1;
}

int vtkRayQueryProbeFilter::RequestProbe(
  vtkInformation* request, vtkInformationVector** inputVector, vtkInformationVector* outputVector)
{
  Internals& impl = *this->Impl;
  impl.KernelSeconds = impl.LocateSeconds = impl.InterpolationSeconds = impl.PreparationSeconds = 0;
  impl.Corrected = 0;
  impl.CorrectionSeconds = 0;
  impl.ResolvedMethod.clear();
  vtkDataSet* input = vtkDataSet::GetData(inputVector[0]);
  vtkDataSet* output = vtkDataSet::GetData(outputVector);
  vtkDataObject* sourceObject = inputVector[1]->GetInformationObject(0)->Get(vtkDataObject::DATA_OBJECT());
  if (!input || !output)
  {
    vtkErrorMacro(<< "no input or output data set");
    return 0;
  }

  vtkUnstructuredGrid* grid = nullptr;
  if (vtkCompositeDataSet::SafeDownCast(sourceObject))
  {
    grid = this->MergedSource(sourceObject);
    if (!grid)
    {
      vtkErrorMacro(<< "the composite source holds no data set with cells");
      impl.LastPath.clear();
      return 0;
    }
  }
  else
  {
    grid = vtkUnstructuredGrid::SafeDownCast(sourceObject);
    if (!grid)
      return this->FallBack(
        sourceObject ? "the source is not an unstructured grid" : "no source", request, inputVector, outputVector);
  }
  if (this->SnapToCellWithClosestPoint)
    return this->FallBack("SnapToCellWithClosestPoint", request, inputVector, outputVector);

  // Cells the kernels cannot take: vtkProbeFilter's path, with a warning (unsupported 3D types) or
  // without (a grid with no 3D cell is a surface or line probe, which is vtkProbeFilter's business).
  {
    vtkUnsignedCharArray* types = grid->GetDistinctCellTypesArray();
    bool any3D = false;
    std::string unsupported, higher;
    for (vtkIdType i = 0; types && i < types->GetNumberOfTuples(); ++i)
    {
      const int type = types->GetValue(i);
      if (higherOrder(type))
        higher += std::string(higher.empty() ? "" : ", ") + vtkCellTypes::GetClassNameFromTypeId(type);
      if (linearType(type) != Linear::None || (decomposedType(type) && grid->GetMaxCellSize() <= kMaxCorners))
        any3D = true;
      else if (vtkCellTypes::GetDimension(type) == 3 || type == VTK_POLYHEDRON)
        unsupported += std::string(unsupported.empty() ? "" : ", ") + vtkCellTypes::GetClassNameFromTypeId(type);
    }
    if (!unsupported.empty())
    {
      vtkWarningMacro(<< "the source has cells the ray-query kernels cannot take (" << unsupported
                      << "): probing with vtkProbeFilter's CPU path");
      return this->FallBack("unsupported cells", request, inputVector, outputVector);
    }
    if (!any3D)
      return this->FallBack("no 3D cells", request, inputVector, outputVector);
    if (!higher.empty())
    {
      vtkWarningMacro(<< "the source has higher-order cells (" << higher
                      << "), which the ray-query kernels take by their corners: probing with vtkProbeFilter's CPU path");
      return this->FallBack("higher-order cells", request, inputVector, outputVector);
    }
  }
  std::string method = this->Method ? this->Method : "auto";
  const bool onHost = method == "host" || method == "reference";
  if (method == "auto" && impl.Locator->GetInternals().AutoRunsHost())
    method = "host"; // the locator's rule: no Vulkan device, or only a CPU one
  else if (!onHost && !*impl.Locator->GetDeviceDescription())
  {
    vtkWarningMacro(<< "no usable Vulkan device (" << impl.Locator->GetLastError()
                    << "): probing with vtkProbeFilter's CPU path");
    return this->FallBack("no Vulkan device", request, inputVector, outputVector);
  }
  impl.LocatorMethod = method;

  impl.LastPath = method == "host" || onHost ? "host" : "ray-query";
  output->CopyStructure(input);
  if (this->CategoricalData == 1 && !this->CheckCategorical(grid, output))
    return 1;
  if (!this->ProbeWithRayQueries(input, grid, output))
    return 0;
  this->PassAttributeData(input, grid, output);
  return 1;
}

bool vtkRayQueryProbeFilter::CheckCategorical(vtkDataSet* source, vtkDataSet* output)
{
  // As vtkProbeFilter: nearest-neighbour "interpolation" of one-component scalars.
  if (!source->GetPointData()->GetScalars())
  {
    vtkErrorMacro(<< "No input scalars!");
    return false;
  }
  if (source->GetPointData()->GetScalars()->GetNumberOfComponents() != 1)
  {
    vtkErrorMacro(<< "Source scalars have more than one component! Cannot categorize!");
    return false;
  }
  output->GetPointData()->SetCopyAttribute(vtkDataSetAttributes::SCALARS, 2, vtkDataSetAttributes::INTERPOLATE);
  return true;
}

bool vtkRayQueryProbeFilter::ProbeWithRayQueries(vtkDataSet* input, vtkUnstructuredGrid* source, vtkDataSet* output)
{
  Internals& impl = *this->Impl;
  vtkRayQueryLocator* locator = impl.Locator;
  const vtkIdType n = input->GetNumberOfPoints();

  // The output arrays exactly as vtkProbeFilter allocates them (its field lists), sized, not filled.
  this->BuildFieldList(source);
  impl.FastInitialize = true;
  this->InitializeForProbing(input, output);
  impl.FastInitialize = false;
  vtkPointData* outPD = output->GetPointData();
  char* mask = this->MaskPoints->GetPointer(0);
  vtkSmartPointer<vtkIdTypeArray> cellIdArray;
  if (this->ComputeCellIds)
  {
    cellIdArray = vtkSmartPointer<vtkIdTypeArray>::New();
    cellIdArray->SetName(this->CellIdArrayName ? this->CellIdArrayName : "vtkCellId");
    cellIdArray->SetNumberOfTuples(n);
    outPD->AddArray(cellIdArray);
  }

  // Locate every point: cell ids and parametric coordinates, in batches (progress, abort).
  if (impl.Scratch.Cells.capacity() > 2 * static_cast<std::size_t>(n) + 65536)
    impl.Scratch = {}; // far fewer points than last time: give the scratch back
  std::vector<std::int64_t>& cells = impl.Scratch.Cells; // (the host's type; VTK ids fit it)
  std::vector<double>& pcoords = impl.Scratch.Pcoords;
  // Sized, not filled (a fill is 32 bytes a point, on one thread): every located point's answer is written
  // below, and the points left unlocated (no overlap, an abort) get cell -1 there.
  cells.resize(static_cast<std::size_t>(n));
  pcoords.resize(3 * static_cast<std::size_t>(n));
  vtkBoundingBox sourceBox(source->GetBounds()), inputBox(input->GetBounds());
  const double* xyz = nullptr; // the points as contiguous doubles: the input's own buffer, else converted
  std::vector<double> converted;
  // Queries go along the Morton curve, in buckets of about eight points (Kernels/Morton.h,
  // mortonBucketOrder: one scatter where a full radix sort takes two). Neighbouring invocations of a kernel (lanes of one SIMD group on lavapipe, of one
  // warp on a GPU) then walk the same part of the BVH or meet the same faces, the host's walks start near
  // the last point's cell, and the interpolation reads the source's cells and points in a coherent order.
  // `cells` and `pcoords` are in query order; query k is input point order[k] (the identity when `order`
  // is empty).
  std::vector<std::uint32_t>& order = impl.Scratch.Order;
  std::vector<double>& sortedXyz = impl.Scratch.SortedXyz;
  bool sortedQueries = false; // order and sortedXyz hold this run's sort (else stale scratch, unread)
  bool hostLocal = false;     // Scratch.Local holds this run's host cells (else stale, unread)
  const double* queries = nullptr;
  if (n > 0 && sourceBox.Intersects(inputBox))
  {
    const rqv::Stopwatch preparation;
    locator->SetDataSet(source);
    locator->SetMethod(impl.LocatorMethod.c_str());
    auto* pointSet = vtkPointSet::SafeDownCast(input);
    auto* doubles = pointSet && pointSet->GetPoints()
      ? vtkAOSDataArrayTemplate<double>::FastDownCast(pointSet->GetPoints()->GetData())
      : nullptr;
    if (doubles && doubles->GetNumberOfComponents() == 3)
      xyz = doubles->GetPointer(0);
    else
    {
      converted.resize(3 * static_cast<std::size_t>(n));
      double first[3];
      input->GetPoint(0, first); // vtkDataSet::GetPoint is thread safe after a first call
      vtkSMPTools::For(0, n, [&](vtkIdType b, vtkIdType e) {
        for (vtkIdType i = b; i < e; ++i)
          input->GetPoint(i, converted.data() + 3 * i);
      });
      xyz = converted.data();
    }

    // Preparation (conversion, scene, the method's structures and kernel), timed apart from the queries.
    impl.ProgressBase = 0.0;
    impl.ProgressScale = 0.2;
    this->UpdateProgress(0.0);
    vtkNew<vtkPoints> one;
    one->SetDataTypeToDouble();
    one->InsertNextPoint(xyz);
    vtkNew<vtkIdTypeArray> batchCells;
    vtkNew<vtkDoubleArray> batchPcoords;
    if (!locator->FindCellsAndParametricCoordinates(one, batchCells, batchPcoords))
    {
      vtkErrorMacro(<< "point location failed: " << locator->GetLastError());
      return false;
    }
    impl.PreparationSeconds = preparation.seconds();
    impl.ResolvedMethod = locator->GetResolvedMethod();

    const rqv::Stopwatch locating;
    queries = xyz;
    if (this->SortPoints && n >= 2 * kBlock && n <= vtkIdType(std::numeric_limits<std::uint32_t>::max()))
    {
      double lo[3], hi[3], scale[3];
      inputBox.GetMinPoint(lo);
      inputBox.GetMaxPoint(hi);
      for (int a = 0; a < 3; ++a)
        scale[a] = hi[a] > lo[a] ? 1.0 / (hi[a] - lo[a]) : 0.0;
      order.resize(static_cast<std::size_t>(n));
      sortedXyz.resize(3 * static_cast<std::size_t>(n));
      rqv::mortonBucketOrder(xyz, std::size_t(n), lo, scale, rqv::mortonBucketBits(std::size_t(n)), order.data(), sortedXyz.data(),
        impl.Scratch.Buckets, impl.Scratch.BucketCounts,
        static_cast<unsigned>(std::max(1, vtkSMPTools::GetEstimatedNumberOfThreads())));
      queries = sortedXyz.data();
      sortedQueries = true;
    }
    const vtkIdType batch = std::max<vtkIdType>(1, this->BatchSize);
    // A source without point arrays is probed by cells alone: the host then needs no parametric
    // coordinates (and a hex or wedge mostly no Newton solve); the weights below stay unused.
    const bool interpolates = source->GetPointData()->GetNumberOfArrays() > 0;
    if (impl.LocatorMethod == "host")
    {
      impl.Scratch.Local.resize(static_cast<std::size_t>(n));
      hostLocal = true;
    }
    for (vtkIdType first = 0; first < n; first += batch)
    {
      this->UpdateProgress(0.2 + 0.7 * double(first) / double(n));
      if (this->GetAbortExecute())
      {
        std::fill(cells.begin() + first, cells.end(), -1); // the rest stays outside (zeros, mask 0)
        break;
      }
      const vtkIdType count = std::min(batch, n - first);
      if (impl.LocatorMethod == "host")
      {
        // The host locator without the locator's copy of the points, and no second sort where they are sorted.
        // Its answers are mesh cells, written in place; they become VTK ids in parallel where the two differ.
        auto& internals = locator->GetInternals();
        std::int64_t* found = cells.data() + first;
        internals.HostQuery(queries + 3 * first, std::size_t(count), found,
          interpolates ? pcoords.data() + 3 * first : nullptr, nullptr, sortedQueries,
          impl.Scratch.Local.data() + first);
        if (!interpolates) // no parametric coordinates asked for (nor used: no point arrays)
          std::fill_n(pcoords.data() + 3 * first, 3 * count, 0.0);
        impl.KernelSeconds += internals.HostSeconds;
        if (!internals.IdentityCells)
          vtkSMPTools::For(0, count, [&](vtkIdType b, vtkIdType e) {
            for (vtkIdType i = b; i < e; ++i)
              found[i] = internals.VTKCell(found[i]);
          });
        continue;
      }
      vtkNew<vtkDoubleArray> slice;
      slice->SetNumberOfComponents(3);
      slice->SetArray(const_cast<double*>(queries) + 3 * first, 3 * count, 1); // read only, not owned
      vtkNew<vtkPoints> points;
      points->SetData(slice);
      if (!locator->FindCellsAndParametricCoordinates(points, batchCells, batchPcoords))
      {
        vtkErrorMacro(<< "point location failed: " << locator->GetLastError());
        return false;
      }
      impl.KernelSeconds += locator->GetLastKernelSeconds();
      impl.Corrected += locator->GetLastCorrectedCount();
      impl.CorrectionSeconds += locator->GetLastCorrectionSeconds();
      std::copy_n(batchCells->GetPointer(0), count, cells.data() + first);
      std::copy_n(batchPcoords->GetPointer(0), 3 * count, pcoords.data() + 3 * first);
    }
    impl.LocateSeconds = locating.seconds();
  }
  else
    std::fill(cells.begin(), cells.end(), -1); // nothing to locate: every point outside
  if (queries)
    preferVisibleCells(source, queries, cells.data(), pcoords.data(), n);
  this->UpdateProgress(0.9);

  // Interpolate: the (source, output) array pairs vtkProbeFilter would fill, as typed jobs.
  const rqv::Stopwatch interpolation;
  vtkPointData* sourcePD = source->GetPointData();
  vtkCellData* sourceCD = source->GetCellData();
  std::vector<std::unique_ptr<Job>> jobs;
  std::vector<std::pair<vtkAbstractArray*, vtkAbstractArray*>> slowPoint, slowCell; // (from, to)
  std::vector<vtkAbstractArray*> handled;
  this->PointList->TransformData(0, sourcePD, outPD, [&](vtkAbstractArray* from, vtkAbstractArray* to) {
    handled.push_back(to);
    bool nearest = false;
    const int attribute = sourcePD->IsArrayAnAttribute(indexOf(sourcePD, from));
    if (attribute >= 0 && outPD->GetCopyAttribute(attribute, vtkDataSetAttributes::INTERPOLATE) == 2)
      nearest = true;
    MakeJob make{ to, false, nearest, nullptr };
    auto* fromData = vtkDataArray::SafeDownCast(from);
    if (fromData && vtkArrayDispatch::Dispatch::Execute(fromData, make) && make.Result)
      jobs.push_back(std::move(make.Result));
    else
      slowPoint.emplace_back(from, to);
  });
  // The rest of the output's arrays (but the mask and the cell ids) are the source's cell arrays that
  // vtkProbeFilter added by name.
  for (int i = 0; i < outPD->GetNumberOfArrays(); ++i)
  {
    vtkAbstractArray* to = outPD->GetAbstractArray(i);
    if (to == this->MaskPoints || to == cellIdArray.GetPointer() ||
      std::find(handled.begin(), handled.end(), to) != handled.end())
      continue;
    vtkDataArray* from = to->GetName() ? sourceCD->GetArray(to->GetName()) : nullptr;
    if (!from)
    {
      if (auto* da = vtkDataArray::SafeDownCast(to))
        da->Fill(0);
      continue;
    }
    MakeJob make{ to, true, false, nullptr };
    if (vtkArrayDispatch::Dispatch::Execute(from, make) && make.Result)
      jobs.push_back(std::move(make.Result));
    else
      slowCell.emplace_back(from, to);
  }
  for (auto& pair : slowPoint)
    if (auto* da = vtkDataArray::SafeDownCast(pair.second))
      da->Fill(0);
  for (auto& pair : slowCell)
    if (auto* da = vtkDataArray::SafeDownCast(pair.second))
      da->Fill(0);

  // The host methods' parametric coordinates are the double-precision solve itself, and so are the
  // kernels' once the locator has checked them: nothing to refine then.
  const CellAccess access(source, this->RefineParametricCoordinates != 0 && impl.LastPath != "host" &&
      !locator->GetInternals().Correct);
  vtkIdType* cellIdOut = cellIdArray ? cellIdArray->GetPointer(0) : nullptr;
  const vtkIdType nCells = source->GetNumberOfCells();
  // Hints ahead of the reads at random: the offset first, then (once it has come) what it points to.
  constexpr vtkIdType kAheadOffset = 16, kAheadCorners = 8; // 32/16 and 48/24 were level
  auto located = [&](vtkIdType k) { return k < n && cells[std::size_t(k)] >= 0 && cells[std::size_t(k)] < nCells; };
  // The host's answers read their corners from its own table of them, in the queries' Morton order
  // (the grid's connectivity, read in that order, stalled most of the interpolation). Not where blanked
  // cells may have been swapped for visible ones (preferVisibleCells): the host's cell is then another.
  rqv::HostLocator* host = hostLocal && !access.Ghosts && locator->GetInternals().UseHost
    ? locator->GetInternals().Host.get() : nullptr;
  const std::uint32_t* local = host ? impl.Scratch.Local.data() : nullptr;
  const std::uint32_t* hostCorners = host ? host->originalCorners() : nullptr;
  constexpr std::size_t kSlots = rqv::HostLocator::kCornerSlots;
  auto hostCell = [&](vtkIdType k) {
    return local && k < n && cells[std::size_t(k)] >= 0 && local[k] != rqv::HostLocator::kNoCell;
  };
  vtkSMPTools::For(0, n, 4 * kBlock, [&](vtkIdType begin, vtkIdType end) {
    Block b;
    for (vtkIdType first = begin; first < end; first += kBlock)
    {
      b.Count = std::min(kBlock, end - first);
      for (vtkIdType i = 0; i < b.Count; ++i)
      {
        const vtkIdType k = first + i;
        if (local)
        {
          if (hostCell(k + kAheadOffset)) // LinearCorners reads the grid's cell type by VTK id, at random
            access.PrefetchType(vtkIdType(cells[std::size_t(k + kAheadOffset)]));
          if (hostCell(k + kAheadCorners)) // (a cell's 32 bytes may straddle two lines: both)
          {
            const std::uint32_t* corners = hostCorners + kSlots * local[k + kAheadCorners];
            rqv::prefetchLine(corners);
            rqv::prefetchLine(corners + kSlots - 1);
          }
        }
        else
        {
          if (located(k + kAheadOffset))
            access.PrefetchOffset(cells[std::size_t(k + kAheadOffset)]);
          if (located(k + kAheadCorners))
            access.PrefetchCorners(cells[std::size_t(k + kAheadCorners)]);
        }
        const vtkIdType p = sortedQueries ? vtkIdType(order[std::size_t(k)]) : k;
        vtkIdType cell = vtkIdType(cells[std::size_t(k)]);
        int corners = 0;
        if (cell >= 0 && cell < nCells)
        {
          if (hostCell(k))
            corners = access.LinearCorners(cell, hostCorners + kSlots * local[k], pcoords.data() + 3 * k,
              b.Ids + i * kMaxCorners, b.Weights + i * kMaxCorners);
          if (corners == 0)
            corners = access.Corners(cell, queries + 3 * k, pcoords.data() + 3 * k, b.Ids + i * kMaxCorners,
              b.Weights + i * kMaxCorners);
        }
        if (corners == 0)
          cell = -1;
        b.To[i] = p;
        b.Cell[i] = cell;
        b.Corners[i] = corners;
        mask[p] = corners > 0 ? 1 : 0;
        if (cellIdOut)
          cellIdOut[p] = cell;
      }
      for (auto& job : jobs)
        job->Run(b);
    }
  });

  // Arrays no typed job handles (bit, string and variant arrays, ...): vtkProbeFilter's own calls, in order.
  if (!slowPoint.empty() || !slowCell.empty())
  {
    vtkNew<vtkIdList> ids;
    ids->SetNumberOfIds(kMaxCorners);
    double w[kMaxCorners];
    vtkIdType corner[kMaxCorners];
    std::vector<vtkIdType> queryOf(sortedQueries ? static_cast<std::size_t>(n) : 0); // input point -> query
    for (std::size_t k = 0; k < queryOf.size(); ++k)
      queryOf[std::size_t(order[k])] = static_cast<vtkIdType>(k);
    for (vtkIdType p = 0; p < n; ++p)
    {
      if (!mask[p])
        continue;
      const vtkIdType k = queryOf.empty() ? p : queryOf[std::size_t(p)];
      const vtkIdType cell = vtkIdType(cells[std::size_t(k)]);
      // (pcoords were refined in place by the parallel pass: refining again changes nothing.)
      const int corners = access.Corners(cell, queries + 3 * k, pcoords.data() + 3 * k, corner, w);
      ids->SetNumberOfIds(corners);
      for (int k = 0; k < corners; ++k)
        ids->SetId(k, corner[k]);
      for (auto& pair : slowPoint)
      {
        const int attribute = sourcePD->IsArrayAnAttribute(indexOf(sourcePD, pair.first));
        if (attribute >= 0 && outPD->GetCopyAttribute(attribute, vtkDataSetAttributes::INTERPOLATE) == 2)
          pair.second->InsertTuple(p, nearestCorner(corner, w, corners), pair.first);
        else
          pair.second->InterpolateTuple(p, ids, pair.first, w);
      }
      for (auto& pair : slowCell)
        pair.second->InsertTuple(p, cell, pair.first);
    }
  }
  this->MaskPoints->Modified();
  impl.InterpolationSeconds = interpolation.seconds();
  this->UpdateProgress(1.0);
  return true;
}

const char* vtkRayQueryProbeFilter::GetResolvedMethod()
{
  return this->Impl->ResolvedMethod.c_str();
}

vtkIdType vtkRayQueryProbeFilter::GetLastCorrectedCount()
{
  return this->Impl->Corrected;
}

double vtkRayQueryProbeFilter::GetLastCorrectionSeconds()
{
  return this->Impl->CorrectionSeconds;
}

double vtkRayQueryProbeFilter::GetLastKernelSeconds()
{
  return this->Impl->KernelSeconds;
}

double vtkRayQueryProbeFilter::GetLastLocateSeconds()
{
  return this->Impl->LocateSeconds;
}

double vtkRayQueryProbeFilter::GetLastInterpolationSeconds()
{
  return this->Impl->InterpolationSeconds;
}

double vtkRayQueryProbeFilter::GetLastPreparationSeconds()
{
  return this->Impl->PreparationSeconds;
}

const char* vtkRayQueryProbeFilter::GetLastPath()
{
  return this->Impl->LastPath.c_str();
}

vtkRayQueryLocator* vtkRayQueryProbeFilter::GetLocator()
{
  return this->Impl->Locator;
}

void vtkRayQueryProbeFilter::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  os << indent << "Method: " << (this->Method ? this->Method : "(none)") << "\n";
  os << indent << "ResolvedMethod: " << this->GetResolvedMethod() << "\n";
  os << indent << "ComputeCellIds: " << (this->ComputeCellIds ? "On" : "Off") << "\n";
  os << indent << "CellIdArrayName: " << (this->CellIdArrayName ? this->CellIdArrayName : "(none)") << "\n";
  os << indent << "RefineParametricCoordinates: " << (this->RefineParametricCoordinates ? "On" : "Off") << "\n";
  os << indent << "SortPoints: " << (this->SortPoints ? "On" : "Off") << "\n";
  os << indent << "BatchSize: " << this->BatchSize << "\n";
  os << indent << "LastPath: " << this->Impl->LastPath << "\n";
  os << indent << "LastKernelSeconds: " << this->Impl->KernelSeconds << "\n";
  os << indent << "LastLocateSeconds: " << this->Impl->LocateSeconds << "\n";
  os << indent << "LastInterpolationSeconds: " << this->Impl->InterpolationSeconds << "\n";
  os << indent << "LastPreparationSeconds: " << this->Impl->PreparationSeconds << "\n";
}
