#include "vtkRayQueryProbeCells.h"

#include <vtkStaticCellLocator.h>
#include <vtkSmartPointer.h>
#include <vtkIdList.h>
#include <algorithm>
#include <cmath>

namespace rqv_probe
{

void preferVisibleCells(vtkUnstructuredGrid* grid, const double* xyz, std::int64_t* cells, double* pcoords, vtkIdType n)
{
  auto* ghostArray =
    vtkUnsignedCharArray::SafeDownCast(grid->GetCellData()->GetArray(vtkDataSetAttributes::GhostArrayName()));
  if (!ghostArray || ghostArray->GetNumberOfTuples() != grid->GetNumberOfCells())
    return;
  const unsigned char* ghosts = ghostArray->GetPointer(0);
  const unsigned char blanked = vtkDataSetAttributes::HIDDENCELL | vtkDataSetAttributes::DUPLICATECELL;
  const vtkIdType nCells = grid->GetNumberOfCells();
  vtkSmartPointer<vtkStaticCellLocator> search;
  vtkNew<vtkGenericCell> cell;
  vtkNew<vtkIdList> candidates;
  std::vector<double> weights(static_cast<std::size_t>(std::max(8, grid->GetMaxCellSize())));
  const double pad = 1e-9 * std::sqrt(grid->GetLength2());
  for (vtkIdType k = 0; k < n; ++k)
  {
    const std::int64_t answer = cells[k];
    if (answer < 0 || answer >= nCells || !(ghosts[answer] & blanked))
      continue;
    if (!search)
    {
      search = vtkSmartPointer<vtkStaticCellLocator>::New();
      search->SetDataSet(grid);
      search->BuildLocator();
    }
    const double* x = xyz + 3 * k;
    double box[6] = { x[0] - pad, x[0] + pad, x[1] - pad, x[1] + pad, x[2] - pad, x[2] + pad };
    search->FindCellsWithinBounds(box, candidates);
    for (vtkIdType c = 0; c < candidates->GetNumberOfIds(); ++c)
    {
      const vtkIdType candidate = candidates->GetId(c);
      if (ghosts[candidate] & blanked || vtkCellTypes::GetDimension(grid->GetCellType(candidate)) != 3)
        continue;
      grid->GetCell(candidate, cell);
      double closest[3], pc[3], distance2 = 0;
      int sub = 0;
      if (cell->EvaluatePosition(x, closest, sub, pc, distance2, weights.data()) == 1)
      {
        cells[k] = candidate;
        std::copy_n(pc, 3, pcoords + 3 * k);
        break;
      }
    }
  }
}

} // namespace rqv_probe
