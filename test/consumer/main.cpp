// Links against the installed library and uses both the core and the PCL glue.
#include <pcl_mchmm/io/mesh_io.h>
#include <pcl_mchmm/mesh/primitives.h>

#include <iostream>

int
main ()
{
  const pcl_mchmm::mesh::TriangleMesh sphere = pcl_mchmm::mesh::makeIcosphere (1.0, 2);
  pcl::PolygonMesh polygon_mesh;
  pcl_mchmm::io::fromTriangleMesh (sphere, polygon_mesh);
  pcl_mchmm::mesh::TriangleMesh back;
  if (!pcl_mchmm::io::toTriangleMesh (polygon_mesh, back) || back.numFaces() != 320) {
    std::cerr << "consumer: round trip failed\n";
    return 1;
  }
  std::cout << "consumer: " << back.numVertices() << " vertices, " << back.numFaces()
            << " faces\n";
  return 0;
}
