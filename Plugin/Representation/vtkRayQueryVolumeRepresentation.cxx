#include "vtkRayQueryVolumeRepresentation.h"

#include "vtkAlgorithmOutput.h"
#include "vtkBoundingBox.h"
#include "vtkColorTransferFunction.h"
#include "vtkCommunicator.h"
#include "vtkCompositeDataSet.h"
#include "vtkDataObject.h"
#include "vtkExtractBlockUsingDataAssembly.h"
#include "vtkInformation.h"
#include "vtkInformationVector.h"
#include "vtkMath.h"
#include "vtkMergeBlocks.h"
#include "vtkMultiProcessController.h"
#include "vtkObjectFactory.h"
#include "vtkPiecewiseFunction.h"
#include "vtkPVLODVolume.h"
#include "vtkPVRenderView.h"
#include "vtkPVRenderViewDataDeliveryManager.h"
#include "vtkScalarsToColors.h"
#include "vtkUnstructuredGrid.h"
#include "vtkUnstructuredGridVolumeRayQueryMapper.h"
#include "vtkVolumeProperty.h"
#include "vtkVolumeRepresentationPreprocessor.h"

#include <algorithm>

vtkStandardNewMacro(vtkRayQueryVolumeRepresentation);

vtkRayQueryVolumeRepresentation::vtkRayQueryVolumeRepresentation()
{
  this->AddVolumeMapper(GetRayQueryMapperName(), this->RayQueryMapper);
  this->SetActiveVolumeMapper(GetRayQueryMapperName());
  // The whole hierarchy until the BlockSelectors property says otherwise (its default is "/" too).
  this->BlockExtractor->AddSelector("/");
  this->Property->SetDisableGradientOpacity(1); // UseGradientOpacity's default
}

vtkRayQueryVolumeRepresentation::~vtkRayQueryVolumeRepresentation() = default;

bool vtkRayQueryVolumeRepresentation::UsingRayQueryMapper()
{
  return this->GetActiveVolumeMapper() == this->RayQueryMapper.GetPointer();
}

void vtkRayQueryVolumeRepresentation::SetMethod(const char* method)
{
  // Rendering only: the next render uses it (the mapper keeps what it has prepared per method).
  this->RayQueryMapper->SetMethod(method);
}

const char* vtkRayQueryVolumeRepresentation::GetMethod()
{
  return this->RayQueryMapper->GetMethod();
}

void vtkRayQueryVolumeRepresentation::SetSampleDistance(double distance)
{
  this->RayQueryMapper->SetSampleDistance(distance);
}

double vtkRayQueryVolumeRepresentation::GetSampleDistance()
{
  return this->RayQueryMapper->GetSampleDistance();
}

void vtkRayQueryVolumeRepresentation::SetShade(bool shade)
{
  this->Property->SetShade(shade ? 1 : 0);
}

void vtkRayQueryVolumeRepresentation::SetCropping(bool cropping)
{
  this->RayQueryMapper->SetCropping(cropping ? 1 : 0);
}

void vtkRayQueryVolumeRepresentation::SetCroppingRegionPlanes(
  double xmin, double xmax, double ymin, double ymax, double zmin, double zmax)
{
  this->RayQueryMapper->SetCroppingRegionPlanes(xmin, xmax, ymin, ymax, zmin, zmax);
}

void vtkRayQueryVolumeRepresentation::SetUseGradientOpacity(bool use)
{
  this->Property->SetDisableGradientOpacity(use ? 0 : 1);
}

void vtkRayQueryVolumeRepresentation::SetGradientOpacityFunction(vtkPiecewiseFunction* function)
{
  if (function)
    this->Property->SetGradientOpacity(function);
  else
    this->Property->SetDisableGradientOpacity(1); // no function: none, as if off
}

void vtkRayQueryVolumeRepresentation::SetBlendMode(int mode)
{
  this->RayQueryMapper->SetBlendMode(mode);
}

int vtkRayQueryVolumeRepresentation::GetBlendMode()
{
  return this->RayQueryMapper->GetBlendMode();
}

void vtkRayQueryVolumeRepresentation::SetAdaptiveBlockSize(int block)
{
  this->RayQueryMapper->SetAdaptiveBlockSize(block);
}

int vtkRayQueryVolumeRepresentation::GetAdaptiveBlockSize()
{
  return this->RayQueryMapper->GetAdaptiveBlockSize();
}

void vtkRayQueryVolumeRepresentation::SetAdaptiveTolerance(double tolerance)
{
  this->RayQueryMapper->SetAdaptiveTolerance(tolerance);
}

double vtkRayQueryVolumeRepresentation::GetAdaptiveTolerance()
{
  return this->RayQueryMapper->GetAdaptiveTolerance();
}

void vtkRayQueryVolumeRepresentation::SetActiveAssembly(const char* name)
{
  this->BlockExtractor->SetAssemblyName(name);
  this->Superclass::SetActiveAssembly(name); // marks the representation modified
}

void vtkRayQueryVolumeRepresentation::AddBlockSelector(const char* selector)
{
  this->BlockExtractor->AddSelector(selector);
  this->Superclass::AddBlockSelector(selector);
}

void vtkRayQueryVolumeRepresentation::RemoveAllBlockSelectors()
{
  this->BlockExtractor->ClearSelectors();
  this->Superclass::RemoveAllBlockSelectors();
}

bool vtkRayQueryVolumeRepresentation::PrepareMixedGrid(vtkDataObject* input, vtkUnstructuredGrid* output)
{
  output->Initialize();
  if (!input)
  {
    return true;
  }
  vtkSmartPointer<vtkDataObject> data = input;
  if (auto composite = vtkCompositeDataSet::SafeDownCast(input))
  {
    this->BlockExtractor->SetInputData(composite);
    this->BlockExtractor->Update();
    this->BlockExtractor->SetInputData(nullptr);
    // One grid for the mapper, as the superclass makes it: blocks appended, points not merged (coincident
    // points may carry different values, e.g. across a material interface). Rays that leave one block
    // find the next by a point query, so the picture does not depend on it.
    vtkNew<vtkMergeBlocks> merge;
    merge->SetInputData(this->BlockExtractor->GetOutputDataObject(0));
    merge->SetMergePoints(false);
    merge->Update();
    data = merge->GetOutputDataObject(0);
  }
  if (auto grid = vtkUnstructuredGrid::SafeDownCast(data))
  {
    output->ShallowCopy(grid);
    output->RemoveGhostCells(); // a ghost cell is drawn by the rank that owns it
    return true;
  }
  if (data && vtkDataSet::SafeDownCast(data) && vtkDataSet::SafeDownCast(data)->GetNumberOfCells() == 0)
  {
    return true; // e.g. an empty composite dataset: nothing to draw
  }
  vtkErrorMacro("Ray Query Volume renders unstructured grids (or composite datasets of them), not "
    << (data ? data->GetClassName() : "nothing"));
  return false;
}

int vtkRayQueryVolumeRepresentation::RequestData(
  vtkInformation* request, vtkInformationVector** inputVector, vtkInformationVector* outputVector)
{
  if (!this->UsingRayQueryMapper())
  {
    // ParaView's tetrahedra-only mappers: the superclass tetrahedralises, as they need.
    return this->Superclass::RequestData(request, inputVector, outputVector);
  }

  vtkMath::UninitializeBounds(this->DataBounds);
  vtkNew<vtkUnstructuredGrid> grid;
  bool prepared = true;
  if (inputVector[0]->GetNumberOfInformationObjects() == 1)
  {
    prepared = this->PrepareMixedGrid(vtkDataObject::GetData(inputVector[0], 0), grid);
    if (prepared && grid->GetNumberOfCells() > 0)
    {
      grid->GetBounds(this->DataBounds);
    }
    if (prepared && this->UseSeparateOpacityArray)
    {
      this->AppendOpacityComponent(grid);
    }
  }
  // Every rank, even one that failed, takes part: the whole data set's bounds and cell sizes.
  this->MeasureWhole(prepared ? grid.Get() : nullptr);
  if (!prepared)
  {
    return 0;
  }

  // The superclass's view requests read the prepared data from the preprocessor's output (SetPiece in
  // REQUEST_UPDATE): put the mixed grid there. The preprocessor itself does not run on this path.
  vtkUnstructuredGrid* output = vtkUnstructuredGrid::SafeDownCast(this->Preprocessor->GetOutputDataObject(0));
  if (!output)
  {
    vtkErrorMacro("the volume representation's preprocessor has no unstructured-grid output");
    return 0;
  }
  output->ShallowCopy(grid);

  // Skip vtkUnstructuredGridVolumeRepresentation::RequestData (it would tetrahedralise).
  return this->vtkVolumeRepresentation::RequestData(request, inputVector, outputVector);
}

void vtkRayQueryVolumeRepresentation::MeasureWhole(vtkUnstructuredGrid* grid)
{
  // This rank's part: its bounds (the lows negated, so that one maximum reduces all six) and cell sizes.
  double local[6] = { -VTK_DOUBLE_MAX, -VTK_DOUBLE_MAX, -VTK_DOUBLE_MAX, -VTK_DOUBLE_MAX, -VTK_DOUBLE_MAX,
    -VTK_DOUBLE_MAX };
  double sizes[2] = { 0, 0 };
  if (grid && grid->GetNumberOfCells() > 0)
  {
    double b[6];
    grid->GetBounds(b);
    for (int a = 0; a < 3; ++a)
    {
      local[2 * a] = -b[2 * a];
      local[2 * a + 1] = b[2 * a + 1];
    }
    vtkIdType counted = 0;
    sizes[0] = vtkUnstructuredGridVolumeRayQueryMapper::MeasureCellSizes(grid, counted);
    sizes[1] = static_cast<double>(counted);
  }
  double whole[6], wholeSizes[2];
  std::copy(local, local + 6, whole);
  std::copy(sizes, sizes + 2, wholeSizes);
  auto* controller = vtkMultiProcessController::GetGlobalController();
  if (controller && controller->GetNumberOfProcesses() > 1)
  {
    controller->AllReduce(local, whole, 6, vtkCommunicator::MAX_OP);
    controller->AllReduce(sizes, wholeSizes, 2, vtkCommunicator::SUM_OP);
  }
  for (int a = 0; a < 3; ++a)
  {
    this->WholeBounds[2 * a] = -whole[2 * a];
    this->WholeBounds[2 * a + 1] = whole[2 * a + 1];
  }
  this->WholeMeanCellSize = wholeSizes[1] > 0 ? wholeSizes[0] / wholeSizes[1] : 0;
}

int vtkRayQueryVolumeRepresentation::ProcessViewRequest(
  vtkInformationRequestKey* request_type, vtkInformation* inInfo, vtkInformation* outInfo)
{
  if (!this->Superclass::ProcessViewRequest(request_type, inInfo, outInfo))
  {
    return 0;
  }
  if (request_type == vtkPVView::REQUEST_UPDATE() && this->UsingRayQueryMapper())
  {
    // In parallel, every rank gets each cell that meets its region of the view's kd-tree (cells across a
    // cut go to both), and draws exactly its region's stretch of every ray (the mapper's Region, below):
    // the ranks' images then blend in the regions' order into the serial image. (The superclass assigns
    // each boundary cell to one rank, whose piece then steps across the cut.)
    vtkPVRenderView::SetRedistributionModeToDuplicateBoundaryCells(inInfo, this);
  }
  if (request_type == vtkPVView::REQUEST_RENDER() && this->UsingRayQueryMapper())
  {
    auto* view = vtkPVRenderView::SafeDownCast(this->GetView());
    auto* delivery = view ? vtkPVRenderViewDataDeliveryManager::SafeDownCast(view->GetDeliveryManager()) : nullptr;
    auto* controller = vtkMultiProcessController::GetGlobalController();
    bool region = false;
    if (delivery && controller && controller->GetNumberOfProcesses() > 1 && view->GetUseOrderedCompositing())
    {
      const std::vector<vtkBoundingBox>& cuts = delivery->GetCuts();
      const int rank = controller->GetLocalProcessId();
      if (rank < static_cast<int>(cuts.size()) && cuts[static_cast<std::size_t>(rank)].IsValid())
      {
        double bounds[6];
        cuts[static_cast<std::size_t>(rank)].GetBounds(bounds);
        this->RayQueryMapper->SetRegion(bounds);
        region = true;
      }
    }
    this->RayQueryMapper->SetUseRegion(region);
    // ... and samples where the serial render does: along the lattice of the whole data set's box, at
    // the whole data set's default step.
    const bool whole = region && this->WholeBounds[0] <= this->WholeBounds[1];
    this->RayQueryMapper->SetUseWholeBounds(whole);
    this->RayQueryMapper->SetWholeBounds(this->WholeBounds);
    this->RayQueryMapper->SetWholeMeanCellSize(whole ? this->WholeMeanCellSize : 0.0);
    // A rank whose piece has no cells (in parallel, or an empty selection) draws nothing, rather than
    // asking the mapper, which reports an empty grid as an error.
    vtkAlgorithmOutput* producer = vtkPVRenderView::GetPieceProducer(inInfo, this);
    auto grid =
      producer ? vtkUnstructuredGrid::SafeDownCast(producer->GetProducer()->GetOutputDataObject(producer->GetIndex()))
               : nullptr;
    if (!grid || grid->GetNumberOfCells() == 0)
    {
      this->Actor->SetMapper(nullptr);
    }
  }
  return 1;
}

void vtkRayQueryVolumeRepresentation::UpdateMapperParameters()
{
  this->Superclass::UpdateMapperParameters();
  if (!this->UsingRayQueryMapper())
  {
    return;
  }
  // The superclass passes the colour map's vector mode only to ParaView's own mappers: a map by one
  // component of a vector array renders that component, a map by magnitude the magnitude; with Map
  // Scalars off (IndependentComponents off) the components are the colours themselves.
  using Mapper = vtkUnstructuredGridVolumeRayQueryMapper;
  int mode = Mapper::MAGNITUDE;
  vtkColorTransferFunction* lut = this->Property->GetRGBTransferFunction(0);
  if (!this->Property->GetIndependentComponents())
  {
    mode = Mapper::DISABLED;
  }
  else if (lut && lut->GetVectorMode() == vtkScalarsToColors::COMPONENT)
  {
    mode = Mapper::COMPONENT;
    this->RayQueryMapper->SetVectorComponent(lut->GetVectorComponent());
  }
  this->RayQueryMapper->SetVectorMode(mode);
}

void vtkRayQueryVolumeRepresentation::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  os << indent << "RayQueryMapper:\n";
  this->RayQueryMapper->PrintSelf(os, indent.GetNextIndent());
}
