#include <pcl_mchmm/mesh/primitives.h>

#include <cmath>
#include <map>

namespace pcl_mchmm {
namespace mesh {

double
SplitMix64::normal()
{
  double u1 = uniform();
  while (u1 <= 0.0)
    u1 = uniform();
  const double u2 = uniform();
  return std::sqrt (-2.0 * std::log (u1)) * std::cos (2.0 * M_PI * u2);
}

namespace {

TriangleMesh
buildOrDie (std::vector<Eigen::Vector3d> v,
            const std::vector<Eigen::Vector3i>& f,
            bool outward)
{
  TriangleMesh mesh;
  MeshBuildSettings settings;
  settings.orient_outward = outward;
  mesh.build (std::move (v), f, settings);
  return mesh;
}

} // namespace

TriangleMesh
makeIcosphere (double radius, int subdivisions)
{
  const double t = (1.0 + std::sqrt (5.0)) / 2.0;
  std::vector<Eigen::Vector3d> v = {{-1, t, 0},
                                    {1, t, 0},
                                    {-1, -t, 0},
                                    {1, -t, 0},
                                    {0, -1, t},
                                    {0, 1, t},
                                    {0, -1, -t},
                                    {0, 1, -t},
                                    {t, 0, -1},
                                    {t, 0, 1},
                                    {-t, 0, -1},
                                    {-t, 0, 1}};
  std::vector<Eigen::Vector3i> f = {{0, 11, 5},  {0, 5, 1},  {0, 1, 7},  {0, 7, 10},
                                    {0, 10, 11}, {1, 5, 9},  {5, 11, 4}, {11, 10, 2},
                                    {10, 7, 6},  {7, 1, 8},  {3, 9, 4},  {3, 4, 2},
                                    {3, 2, 6},   {3, 6, 8},  {3, 8, 9},  {4, 9, 5},
                                    {2, 4, 11},  {6, 2, 10}, {8, 6, 7},  {9, 8, 1}};
  for (auto& p : v)
    p.normalize();
  for (int s = 0; s < subdivisions; ++s) {
    std::map<std::pair<int, int>, int> midpoint;
    auto mid = [&] (int a, int b) {
      const auto key = std::minmax (a, b);
      auto it = midpoint.find (key);
      if (it != midpoint.end())
        return it->second;
      v.push_back ((v[a] + v[b]).normalized());
      return midpoint[key] = static_cast<int> (v.size()) - 1;
    };
    std::vector<Eigen::Vector3i> g;
    g.reserve (4 * f.size());
    for (const auto& tri : f) {
      const int a = mid (tri[0], tri[1]), b = mid (tri[1], tri[2]),
                c = mid (tri[2], tri[0]);
      g.emplace_back (tri[0], a, c);
      g.emplace_back (tri[1], b, a);
      g.emplace_back (tri[2], c, b);
      g.emplace_back (a, b, c);
    }
    f.swap (g);
  }
  for (auto& p : v)
    p *= radius;
  return buildOrDie (std::move (v), f, true);
}

TriangleMesh
makeGridPlane (double half_size, int n, double jitter, std::uint64_t seed)
{
  SplitMix64 rng (seed);
  const double h = 2.0 * half_size / n;
  std::vector<Eigen::Vector3d> v;
  v.reserve ((n + 1) * (n + 1));
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) {
      Eigen::Vector3d p (-half_size + i * h, -half_size + j * h, 0.0);
      if (jitter > 0.0 && i > 0 && j > 0 && i < n && j < n) {
        p.x() += jitter * h * (2.0 * rng.uniform() - 1.0);
        p.y() += jitter * h * (2.0 * rng.uniform() - 1.0);
      }
      v.push_back (p);
    }
  std::vector<Eigen::Vector3i> f;
  auto id = [n] (int i, int j) { return j * (n + 1) + i; };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const int a = id (i, j), b = id (i + 1, j), c = id (i + 1, j + 1),
                d = id (i, j + 1);
      if ((i + j) % 2 == 0) {
        f.emplace_back (a, b, c);
        f.emplace_back (a, c, d);
      }
      else {
        f.emplace_back (a, b, d);
        f.emplace_back (b, c, d);
      }
    }
  TriangleMesh mesh;
  MeshBuildSettings settings;
  settings.orient_outward =
      false; // counter-clockwise in the xy plane: normals already +z
  mesh.build (std::move (v), f, settings);
  return mesh;
}

TriangleMesh
makeCylinder (double radius, double half_height, int around, int along)
{
  std::vector<Eigen::Vector3d> v;
  for (int j = 0; j <= along; ++j)
    for (int i = 0; i < around; ++i) {
      const double a = 2.0 * M_PI * i / around;
      v.emplace_back (radius * std::cos (a),
                      radius * std::sin (a),
                      -half_height + 2.0 * half_height * j / along);
    }
  std::vector<Eigen::Vector3i> f;
  for (int j = 0; j < along; ++j)
    for (int i = 0; i < around; ++i) {
      const int a = j * around + i, b = j * around + (i + 1) % around;
      const int c = (j + 1) * around + (i + 1) % around, d = (j + 1) * around + i;
      f.emplace_back (a, b, c);
      f.emplace_back (a, c, d);
    }
  // Counter-clockwise seen from outside: (a, b, c) with b further along +angle and c
  // above gives an outward normal; an open tube has no volume to vote with, so
  // orientation is fixed by construction.
  TriangleMesh mesh;
  MeshBuildSettings settings;
  settings.orient_outward = false;
  mesh.build (std::move (v), f, settings);
  return mesh;
}

TriangleMesh
makeTorus (double major_radius, double minor_radius, int nu, int nv)
{
  std::vector<Eigen::Vector3d> v;
  for (int j = 0; j < nv; ++j)
    for (int i = 0; i < nu; ++i) {
      const double u = 2.0 * M_PI * i / nu, w = 2.0 * M_PI * j / nv;
      const double rho = major_radius + minor_radius * std::cos (w);
      v.emplace_back (
          rho * std::cos (u), rho * std::sin (u), minor_radius * std::sin (w));
    }
  std::vector<Eigen::Vector3i> f;
  for (int j = 0; j < nv; ++j)
    for (int i = 0; i < nu; ++i) {
      const int a = j * nu + i, b = j * nu + (i + 1) % nu;
      const int c = ((j + 1) % nv) * nu + (i + 1) % nu, d = ((j + 1) % nv) * nu + i;
      f.emplace_back (a, b, c);
      f.emplace_back (a, c, d);
    }
  return buildOrDie (std::move (v), f, true);
}

TriangleMesh
makeBumpySphere (
    double radius, int subdivisions, int bumps, double amplitude, std::uint64_t seed)
{
  const TriangleMesh sphere = makeIcosphere (1.0, subdivisions);
  SplitMix64 rng (seed);
  std::vector<Eigen::Vector3d> centre (bumps);
  std::vector<double> width (bumps), height (bumps);
  for (int b = 0; b < bumps; ++b) {
    centre[b] = Eigen::Vector3d (rng.normal(), rng.normal(), rng.normal()).normalized();
    width[b] = 0.15 + 0.25 * rng.uniform();
    height[b] = amplitude * (rng.uniform() < 0.3 ? -1.0 : 1.0) * (0.5 + rng.uniform());
  }
  std::vector<Eigen::Vector3d> v = sphere.vertices();
  for (auto& p : v) {
    double r = 1.0;
    for (int b = 0; b < bumps; ++b) {
      const double d2 = (p - centre[b]).squaredNorm();
      r += height[b] * std::exp (-d2 / (2.0 * width[b] * width[b]));
    }
    p *= radius * r;
  }
  return buildOrDie (std::move (v), sphere.faces(), true);
}

TriangleMesh
addVertexNoise (const TriangleMesh& mesh, double sigma, std::uint64_t seed)
{
  SplitMix64 rng (seed);
  std::vector<Eigen::Vector3d> v = mesh.vertices();
  for (auto& p : v)
    for (int k = 0; k < 3; ++k)
      p[k] += sigma * rng.normal();
  TriangleMesh out;
  MeshBuildSettings settings = mesh.settings();
  out.build (std::move (v), mesh.faces(), settings);
  return out;
}

} // namespace mesh
} // namespace pcl_mchmm
