#pragma once

#include <pcl_mchmm/mesh/triangle_mesh.h>

#include <cstdint>

namespace pcl_mchmm {
namespace mesh {

/** \brief Analytic test surfaces, triangulated. Each returns a built TriangleMesh
 * (outward / +z normals).
 *
 * They are the fixtures of the test suite (curvature, geodesics, matching) and of the
 * benchmarks, so that everything can be checked against closed-form truth without
 * external data.
 */

/// Icosphere of `radius` centred at the origin, `subdivisions` 1->4 refinements (0 =
/// icosahedron).
TriangleMesh
makeIcosphere (double radius, int subdivisions);

/// Square grid plane z = 0 over [-half_size, half_size]^2 with `n` cells per side.
/// `jitter` moves interior vertices in-plane by up to jitter * spacing (seeded), giving
/// an irregular triangulation; diagonals alternate direction.
TriangleMesh
makeGridPlane (double half_size, int n, double jitter = 0.0, std::uint64_t seed = 1);

/// Height field z = f(x, y) on the grid of makeGridPlane (normals towards +z).
template <typename HeightFunction>
TriangleMesh
makeHeightField (double half_size,
                 int n,
                 HeightFunction f,
                 double jitter = 0.0,
                 std::uint64_t seed = 1)
{
  TriangleMesh plane = makeGridPlane (half_size, n, jitter, seed);
  std::vector<Eigen::Vector3d> v = plane.vertices();
  for (auto& p : v)
    p.z() = f (p.x(), p.y());
  TriangleMesh out;
  MeshBuildSettings settings;
  settings.orient_outward = false;
  settings.viewpoint = Eigen::Vector3d (0.0, 0.0, 1e6);
  out.build (std::move (v), plane.faces(), settings);
  return out;
}

/// Open cylinder of `radius` about the z axis, z in [-half_height, half_height],
/// `around` x `along` quads split into triangles. Outward normals.
TriangleMesh
makeCylinder (double radius, double half_height, int around, int along);

/// Torus about the z axis (major radius R, minor radius r), `nu` x `nv` quads. Outward
/// normals.
TriangleMesh
makeTorus (double major_radius, double minor_radius, int nu, int nv);

/// Icosphere whose radius is modulated by a few seeded Gaussian bumps of relative
/// height `amplitude`: a closed surface with distinct, asymmetric local shapes (used
/// for matching tests).
TriangleMesh
makeBumpySphere (
    double radius, int subdivisions, int bumps, double amplitude, std::uint64_t seed);

/// Adds i.i.d. Gaussian noise of standard deviation `sigma` to every vertex (seeded,
/// platform-independent).
TriangleMesh
addVertexNoise (const TriangleMesh& mesh, double sigma, std::uint64_t seed);

/// Platform-independent seeded generator (splitmix64) used by the primitives and the
/// noise; the standard distributions are implementation-defined, so tests that must be
/// reproducible everywhere use this.
class SplitMix64 {
public:
  explicit SplitMix64 (std::uint64_t seed) : state_ (seed) {}
  std::uint64_t
  next ()
  {
    std::uint64_t z = (state_ += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }
  /// Uniform in [0, 1).
  double
  uniform ()
  {
    return (next() >> 11) * (1.0 / 9007199254740992.0);
  }
  /// Standard normal (Box-Muller).
  double
  normal ();

private:
  std::uint64_t state_;
};

} // namespace mesh
} // namespace pcl_mchmm
