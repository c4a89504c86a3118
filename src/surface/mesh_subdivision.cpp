#include <pcl_mchmm/surface/mesh_subdivision.h>

#include <vtkAdaptiveSubdivisionFilter.h>
#include <vtkCellArray.h>
#include <vtkIdList.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkSmartPointer.h>

#include <cmath>

namespace pcl_mchmm {
namespace surface {

bool
subdivideLongEdges (const mesh::TriangleMesh& mesh,
                    double max_edge_length,
                    mesh::TriangleMesh& out,
                    std::string* error)
{
  auto fail = [&] (const std::string& why) {
    if (error)
      *error = "subdivideLongEdges: " + why;
    return false;
  };
  if (mesh.empty() || mesh.numFaces() == 0)
    return fail ("the mesh is empty");
  if (!(max_edge_length > 0.0) || !std::isfinite (max_edge_length))
    return fail ("max_edge_length must be finite and > 0");

  auto points = vtkSmartPointer<vtkPoints>::New();
  points->SetDataTypeToDouble();
  points->SetNumberOfPoints (mesh.numVertices());
  for (int v = 0; v < mesh.numVertices(); ++v)
    points->SetPoint (v, mesh.vertex (v).data());
  auto polys = vtkSmartPointer<vtkCellArray>::New();
  for (int f = 0; f < mesh.numFaces(); ++f) {
    const Eigen::Vector3i& t = mesh.face (f);
    const vtkIdType ids[3] = {t[0], t[1], t[2]};
    polys->InsertNextCell (3, ids);
  }
  auto input = vtkSmartPointer<vtkPolyData>::New();
  input->SetPoints (points);
  input->SetPolys (polys);

  auto filter = vtkSmartPointer<vtkAdaptiveSubdivisionFilter>::New();
  filter->SetInputData (input);
  filter->SetMaximumEdgeLength (max_edge_length);
  filter->Update();
  vtkPolyData* result = filter->GetOutput();
  if (result == nullptr || result->GetNumberOfPolys() == 0)
    return fail ("VTK's subdivision gave no triangles");

  std::vector<Eigen::Vector3d> vertices (result->GetNumberOfPoints());
  for (vtkIdType v = 0; v < result->GetNumberOfPoints(); ++v)
    result->GetPoint (v, vertices[v].data());
  std::vector<Eigen::Vector3i> triangles;
  triangles.reserve (result->GetNumberOfPolys());
  auto ids = vtkSmartPointer<vtkIdList>::New();
  vtkCellArray* cells = result->GetPolys();
  cells->InitTraversal();
  while (cells->GetNextCell (ids))
    if (ids->GetNumberOfIds() == 3)
      triangles.emplace_back (static_cast<int> (ids->GetId (0)),
                              static_cast<int> (ids->GetId (1)),
                              static_cast<int> (ids->GetId (2)));
  // The input is already oriented (TriangleMesh::build did it) and VTK keeps each
  // triangle's winding, so no re-orientation: a scan-like model oriented towards its
  // sensor must not be flipped "outward".
  mesh::MeshBuildSettings settings;
  settings.orient_consistently = false;
  settings.orient_outward = false;
  mesh::TriangleMesh subdivided;
  std::string why;
  if (!subdivided.build (std::move (vertices), triangles, settings, &why))
    return fail (why);
  out = std::move (subdivided);
  return true;
}

} // namespace surface
} // namespace pcl_mchmm
