#include <pcl_mchmm/geometry/curvature.h>
#include <pcl_mchmm/mesh/neighborhood.h>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>

#ifdef _OPENMP
#include <omp.h>
#endif

namespace pcl_mchmm {
namespace geometry {

namespace {

/// Right-handed tangent frame (e1, e2, n) from a unit normal. A fixed function of n, so
/// the estimate of a vertex never depends on which thread computed it.
void
tangentFrame (const Eigen::Vector3d& n, Eigen::Vector3d& e1, Eigen::Vector3d& e2)
{
  // Cross with the coordinate axis least aligned with n: well conditioned for every n.
  const Eigen::Vector3d a = n.cwiseAbs();
  Eigen::Vector3d axis = Eigen::Vector3d::Zero();
  if (a.x() <= a.y() && a.x() <= a.z())
    axis.x() = 1.0;
  else if (a.y() <= a.z())
    axis.y() = 1.0;
  else
    axis.z() = 1.0;
  e1 = axis.cross (n).normalized();
  e2 = n.cross (e1);
}

/// Closed-form eigenvalues (max, min) of the symmetric 2x2 [[a, b], [b, c]].
void
symmetricEigenvalues2 (double a, double b, double c, double& hi, double& lo)
{
  const double mean = 0.5 * (a + c);
  const double rad = std::hypot (0.5 * (a - c), b);
  hi = mean + rad;
  lo = mean - rad;
}

template <typename Body>
void
parallelFor (int n, int threads, Body&& body)
{
#ifdef _OPENMP
#pragma omp parallel for schedule(dynamic, 256) num_threads(threads)
  for (int i = 0; i < n; ++i)
    body (i);
#else
  (void)threads;
  for (int i = 0; i < n; ++i)
    body (i);
#endif
}

// === Quadric fit (method.md §3.3)
// ===================================================================

struct QuadricResult {
  double k1 = 0.0, k2 = 0.0; ///< convex-positive w.r.t. `normal`
  Eigen::Vector3d normal =
      Eigen::Vector3d::Zero(); ///< fitted quadric normal at the seed, world frame
  double gradient =
      0.0; ///< |(d, e)|: tilt of the fitted normal against the frame normal
  /// Unit tangent direction of k1 (world frame), zero at an umbilic.
  Eigen::Vector3d direction = Eigen::Vector3d::Zero();
};

/// Solves the leading M x M block of the normal equations (the solver reads the upper
/// triangle).
template <int M>
bool
solveNormalEquations (const Eigen::Matrix<double, 6, 6>& ata,
                      const Eigen::Matrix<double, 6, 1>& atb,
                      Eigen::Matrix<double, 6, 1>& s)
{
  const Eigen::Matrix<double, M, M> a = ata.template topLeftCorner<M, M>();
  Eigen::LDLT<Eigen::Matrix<double, M, M>, Eigen::Upper> ldlt (a);
  // rcond <= 1e-10: collinear / too few points; the fit would amplify rounding into
  // curvature.
  if (ldlt.info() != Eigen::Success || !ldlt.isPositive() || !(ldlt.rcond() > 1e-10))
    return false;
  s.template head<M>() = ldlt.solve (atb.template head<M>());
  return s.allFinite();
}

/// The quadratic monomials ψ(q) = (a², b², c², ab, ac, bc, a, b, c, 1) of a point
/// q = (a, b, c), as exponent triples.
constexpr int kPsiExponents[10][3] = {{2, 0, 0},
                                      {0, 2, 0},
                                      {0, 0, 2},
                                      {1, 1, 0},
                                      {1, 0, 1},
                                      {0, 1, 1},
                                      {1, 0, 0},
                                      {0, 1, 0},
                                      {0, 0, 1},
                                      {0, 0, 0}};

/// Σ_k w_k ψ(q_k) ψ(q_k)^T over a vertex's ball, q_k = (x_k - seed) / scale (the ball
/// radius, so the normal matrix is well conditioned whatever the mesh units).
///
/// Every fit frame (e1, e2, n) gives x, y, z as linear and x², xy, y² as quadratic
/// forms of q, i.e. φ = (x², xy, y², x, y, 1) = P ψ and z = c^T ψ, so the fit's normal
/// equations are P G P^T and P G c. Both fits of a vertex (method.md §3.3 and its
/// re-fit in the fitted frame) then cost one pass over the ball instead of two, and the
/// pass accumulates the 35 distinct moments of degree <= 4 rather than a 6 x 6 outer
/// product per point and frame.
struct BallMoments {
  Eigen::Matrix<double, 10, 10> gram;
  double scale = 1.0;

  /// points: offsets x_k - seed; weights aligned with them.
  void
  compute (const std::vector<Eigen::Vector3d>& points,
           const std::vector<double>& weights,
           double ball_scale)
  {
    scale = ball_scale;
    const double inv_scale = 1.0 / ball_scale;
    // moment[p][q][r] = Σ w a^p b^q c^r, p + q + r <= 4 (the rest stay 0).
    double moment[5][5][5] = {};
    for (std::size_t k = 0; k < points.size(); ++k) {
      const Eigen::Vector3d q = points[k] * inv_scale;
      double pa[5], pb[5], pc[5];
      pa[0] = pb[0] = pc[0] = 1.0;
#pragma GCC unroll 4
      for (int e = 1; e < 5; ++e) {
        pa[e] = pa[e - 1] * q.x();
        pb[e] = pb[e - 1] * q.y();
        pc[e] = pc[e - 1] * q.z();
      }
#pragma GCC unroll 5
      for (int i = 0; i < 5; ++i) {
        const double wa = weights[k] * pa[i];
#pragma GCC unroll 5
        for (int j = 0; i + j < 5; ++j) {
          const double wab = wa * pb[j];
#pragma GCC unroll 5
          for (int l = 0; i + j + l < 5; ++l)
            moment[i][j][l] += wab * pc[l];
        }
      }
    }
    for (int i = 0; i < 10; ++i)
      for (int j = 0; j < 10; ++j)
        gram (i, j) = moment[kPsiExponents[i][0] + kPsiExponents[j][0]]
                            [kPsiExponents[i][1] + kPsiExponents[j][1]]
                            [kPsiExponents[i][2] + kPsiExponents[j][2]];
  }
};

/// Coefficients of the quadratic form (u·q)(v·q) on ψ's quadratic part (entries 0-5).
void
quadraticRow (const Eigen::Vector3d& u,
              const Eigen::Vector3d& v,
              Eigen::Matrix<double, 1, 10>& row)
{
  row.setZero();
  row[0] = u.x() * v.x();
  row[1] = u.y() * v.y();
  row[2] = u.z() * v.z();
  row[3] = u.x() * v.y() + u.y() * v.x();
  row[4] = u.x() * v.z() + u.z() * v.x();
  row[5] = u.y() * v.z() + u.z() * v.y();
}

/// Weighted least-squares fit of z = a x^2 + b x y + c y^2 + d x + e y (+ f) in the
/// frame (e1, e2, n) at the ball's seed. Returns false when the normal matrix is
/// (numerically) singular.
bool
fitQuadric (const BallMoments& ball,
            const Eigen::Vector3d& n,
            bool fit_offset,
            QuadricResult& result)
{
  Eigen::Vector3d e1, e2;
  tangentFrame (n, e1, e2);
  Eigen::Matrix<double, 6, 10> to_design;
  Eigen::Matrix<double, 1, 10> row;
  quadraticRow (e1, e1, row);
  to_design.row (0) = row;
  quadraticRow (e1, e2, row);
  to_design.row (1) = row;
  quadraticRow (e2, e2, row);
  to_design.row (2) = row;
  to_design.bottomRows<3>().setZero();
  to_design.block<2, 3> (3, 6) << e1.transpose(), e2.transpose();
  to_design (5, 9) = 1.0;
  Eigen::Matrix<double, 10, 1> height = Eigen::Matrix<double, 10, 1>::Zero();
  height.segment<3> (6) = n;
  const Eigen::Matrix<double, 6, 10> pg = to_design.lazyProduct (ball.gram);
  const Eigen::Matrix<double, 6, 6> ata = pg.lazyProduct (to_design.transpose());
  const Eigen::Matrix<double, 6, 1> atb = pg * height;
  Eigen::Matrix<double, 6, 1> s = Eigen::Matrix<double, 6, 1>::Zero();
  if (!(fit_offset ? solveNormalEquations<6> (ata, atb, s)
                   : solveNormalEquations<5> (ata, atb, s)))
    return false;
  // Back to mesh units: second-order coefficients scale by 1/scale, slopes are
  // unitless.
  const double inv_scale = 1.0 / ball.scale;
  const double qa = s[0] * inv_scale, qb = s[1] * inv_scale, qc = s[2] * inv_scale;
  const double qd = s[3], qe = s[4];
  // First (E, F, G) and second (L, M, N) fundamental forms of the height function at x
  // = y = 0.
  const double big_e = 1.0 + qd * qd, big_f = qd * qe, big_g = 1.0 + qe * qe;
  const double det_i = big_e * big_g - big_f * big_f; // = 1 + d^2 + e^2 > 0
  const double inv_w = 1.0 / std::sqrt (det_i);
  const double big_l = 2.0 * qa * inv_w, big_m = qb * inv_w, big_n = 2.0 * qc * inv_w;
  // Eigenvalues of the Weingarten map I^-1 II; positive = bending towards +n (method.md
  // §3.3 step 3).
  const double gauss = (big_l * big_n - big_m * big_m) / det_i;
  const double mean =
      (big_e * big_n - 2.0 * big_f * big_m + big_g * big_l) / (2.0 * det_i);
  const double disc = std::sqrt (std::max (mean * mean - gauss, 0.0));
  // Step 5: kappa = -k' makes convex (bending away from the normal) positive.
  result.k1 = -(mean - disc);
  result.k2 = -(mean + disc);
  result.normal = (n - qd * e1 - qe * e2).normalized();
  result.gradient = std::hypot (qd, qe);
  // Principal direction of k1: the eigenvector of W = I^-1 II for its eigenvalue
  // mean - disc, in the parameter plane, mapped to the surface tangent (1, 0, d),
  // (0, 1, e). Undefined at an umbilic (disc ~ 0).
  result.direction.setZero();
  if (disc > 1e-6 * (std::abs (mean) + disc)) {
    const double w11 = (big_g * big_l - big_f * big_m) / det_i;
    const double w12 = (big_g * big_m - big_f * big_n) / det_i;
    const double w21 = (big_e * big_m - big_f * big_l) / det_i;
    const double w22 = (big_e * big_n - big_f * big_m) / det_i;
    const double lambda = mean - disc;
    Eigen::Vector2d a (w12, lambda - w11), b (lambda - w22, w21);
    const Eigen::Vector2d uv = a.squaredNorm() >= b.squaredNorm() ? a : b;
    const Eigen::Vector3d t = uv[0] * (e1 + qd * n) + uv[1] * (e2 + qe * n);
    if (t.norm() > 0.0)
      result.direction = t.normalized();
  }
  return std::isfinite (result.k1) && std::isfinite (result.k2) &&
         result.normal.allFinite();
}

struct VertexEstimate {
  double k1 = 0.0, k2 = 0.0;
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();
  Eigen::Vector3d direction = Eigen::Vector3d::Zero(); ///< k1's; quadric only
  bool ok = false;
};

class QuadricEstimator {
public:
  QuadricEstimator (const mesh::TriangleMesh& mesh,
                    const CurvatureSettings& settings,
                    double radius)
  : mesh_ (mesh), settings_ (settings), radius_ (radius), collector_ (mesh)
  {}

  VertexEstimate
  estimate (int v)
  {
    VertexEstimate out;
    const Eigen::Vector3d& n0 = mesh_.vertexNormals()[v];
    if (mesh_.vertexFaces().degree (v) == 0 || !(n0.squaredNorm() > 0.5))
      return out;
    const int min_n = std::max (settings_.min_neighbors, 6);
    double r = radius_;
    collector_.collect (v, r, ball_, &d2_);
    for (int step = 0; step < 8 && static_cast<int> (ball_.size()) < min_n; ++step) {
      r *= 1.5;
      collector_.collect (v, r, ball_, &d2_);
    }
    // Gaussian weights with sigma = r / 2 (method.md §3.3), on the radius actually
    // used.
    const Eigen::Vector3d& p = mesh_.vertex (v);
    offsets_.resize (ball_.size());
    weights_.resize (ball_.size());
    const double inv_two_sigma2 = 1.0 / (2.0 * 0.25 * r * r);
    for (std::size_t k = 0; k < ball_.size(); ++k) {
      offsets_[k] = mesh_.vertex (ball_[k]) - p;
      weights_[k] = std::exp (-d2_[k] * inv_two_sigma2);
    }
    moments_.compute (offsets_, weights_, r);

    // Initial frame. With noise of a fraction of the edge length single vertex normals
    // can be off by more than 60 degrees (even flipped, where triangles fold over), and
    // a height function fitted in such a frame returns the curvature with the wrong
    // sign. The ball's weighted mean normal is a far more reliable start; the re-fit
    // below then removes its residual tilt.
    Eigen::Vector3d n_init = n0;
    if (settings_.smooth_initial_normal) {
      Eigen::Vector3d sum = Eigen::Vector3d::Zero();
      for (std::size_t k = 0; k < ball_.size(); ++k)
        sum += weights_[k] * mesh_.vertexNormals()[ball_[k]];
      if (sum.norm() > 1e-6 * weights_[0])
        n_init = sum.normalized();
    }
    QuadricResult fit;
    if (!fitQuadric (moments_, n_init, settings_.fit_offset, fit))
      return out;
    if (settings_.refine_normals) {
      // Step 4: the mesh normal is tilted against the fitted surface: re-fit in the
      // fitted frame, whose height function is closer to a graph of small slope (better
      // conditioned curvature).
      if (fit.gradient > 0.05) {
        QuadricResult refit;
        if (fitQuadric (moments_, fit.normal, settings_.fit_offset, refit))
          fit = refit;
      }
      out.normal = fit.normal;
    }
    else
      out.normal = n0;
    // Curvature signs refer to the fitted normal, which stays within 90 degrees of n0
    // by construction, so they also refer to the (outward) mesh normal.
    out.k1 = fit.k1;
    out.k2 = fit.k2;
    out.direction = fit.direction;
    out.ok = true;
    return out;
  }

private:
  const mesh::TriangleMesh& mesh_;
  const CurvatureSettings& settings_;
  double radius_;
  mesh::EuclideanBallCollector collector_;
  std::vector<int> ball_;
  std::vector<double> d2_, weights_;
  std::vector<Eigen::Vector3d> offsets_;
  BallMoments moments_;
};

// === Corner angles / areas shared by the 1-ring methods
// ===========================================

struct FaceCorners {
  std::array<double, 3> angle{}; ///< interior angle at each corner
  std::array<double, 3> area{};  ///< mixed Voronoi corner area (Meyer et al. 2003)
  std::array<double, 3> cot{};   ///< cotangent of each corner angle
};

FaceCorners
faceCorners (const mesh::TriangleMesh& mesh, int f)
{
  FaceCorners c;
  const Eigen::Vector3i& t = mesh.face (f);
  const Eigen::Vector3d p[3] = {
      mesh.vertex (t[0]), mesh.vertex (t[1]), mesh.vertex (t[2])};
  for (int k = 0; k < 3; ++k) {
    const Eigen::Vector3d u = p[(k + 1) % 3] - p[k], w = p[(k + 2) % 3] - p[k];
    const double cross = u.cross (w).norm(), dot = u.dot (w);
    c.angle[k] = std::atan2 (cross, dot);
    c.cot[k] = cross > 0.0 ? dot / cross : 0.0;
  }
  const double area = mesh.faceAreas()[f];
  const int obtuse = c.angle[0] > M_PI_2   ? 0
                     : c.angle[1] > M_PI_2 ? 1
                     : c.angle[2] > M_PI_2 ? 2
                                           : -1;
  for (int k = 0; k < 3; ++k) {
    if (obtuse < 0) {
      const int i = (k + 1) % 3, j = (k + 2) % 3;
      // Edge k-i is opposite corner j, edge k-j opposite corner i.
      c.area[k] = ((p[i] - p[k]).squaredNorm() * c.cot[j] +
                   (p[j] - p[k]).squaredNorm() * c.cot[i]) /
                  8.0;
    }
    else
      c.area[k] = area * (k == obtuse ? 0.5 : 0.25);
  }
  return c;
}

int
cornerOf (const Eigen::Vector3i& face, int v)
{
  return face[0] == v ? 0 : face[1] == v ? 1 : 2;
}

// === Rusinkiewicz 2004
// ===============================================================================

/// Per-face second fundamental form [[L, M], [M, N]] in the face frame (t, b): the
/// least-squares fit of II (e.t, e.b) = (dn.t, dn.b) over the three edges e with normal
/// differences dn. dn = e / R on a sphere with outward normals, so convex is positive.
struct FaceTensor {
  Eigen::Vector3d t, b, n;
  double l = 0.0, m = 0.0, nn = 0.0;
  bool ok = false;
};

FaceTensor
faceTensor (const mesh::TriangleMesh& mesh, int f)
{
  FaceTensor ft;
  const Eigen::Vector3i& tri = mesh.face (f);
  const auto& normals = mesh.vertexNormals();
  const Eigen::Vector3d p[3] = {
      mesh.vertex (tri[0]), mesh.vertex (tri[1]), mesh.vertex (tri[2])};
  const Eigen::Vector3d nv[3] = {normals[tri[0]], normals[tri[1]], normals[tri[2]]};
  ft.n = mesh.faceNormals()[f];
  if (!(ft.n.squaredNorm() > 0.5))
    return ft;
  ft.t = (p[2] - p[1]).normalized();
  ft.b = ft.n.cross (ft.t);
  Eigen::Matrix3d a = Eigen::Matrix3d::Zero();
  Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
  for (int k = 0; k < 3; ++k) {
    const int i = (k + 1) % 3, j = (k + 2) % 3;
    const Eigen::Vector3d e = p[j] - p[i], dn = nv[j] - nv[i];
    const double u = e.dot (ft.t), v = e.dot (ft.b), du = dn.dot (ft.t),
                 dv = dn.dot (ft.b);
    // Rows (u, v, 0) -> du and (0, u, v) -> dv for the unknowns (L, M, N).
    a (0, 0) += u * u;
    a (0, 1) += u * v;
    a (1, 1) += u * u + v * v;
    a (1, 2) += u * v;
    a (2, 2) += v * v;
    rhs[0] += du * u;
    rhs[1] += du * v + dv * u;
    rhs[2] += dv * v;
  }
  a (1, 0) = a (0, 1);
  a (2, 1) = a (1, 2);
  Eigen::LDLT<Eigen::Matrix3d> ldlt (a);
  if (ldlt.info() != Eigen::Success || !(ldlt.rcond() > 1e-12))
    return ft;
  const Eigen::Vector3d s = ldlt.solve (rhs);
  if (!s.allFinite())
    return ft;
  ft.l = s[0];
  ft.m = s[1];
  ft.nn = s[2];
  ft.ok = true;
  return ft;
}

/// Rotation taking unit `from` onto unit `to`, applied to x (Rodrigues in the form
/// x + w x x + w x (w x x) / (1 + c), w = from x to, c = from . to). Antipodal normals:
/// the tensor projection below only needs the plane, so negating x is enough.
Eigen::Vector3d
rotateOnto (const Eigen::Vector3d& from,
            const Eigen::Vector3d& to,
            const Eigen::Vector3d& x)
{
  const double c = from.dot (to);
  if (c <= -1.0 + 1e-12)
    return -x;
  const Eigen::Vector3d w = from.cross (to);
  const Eigen::Vector3d wx = w.cross (x);
  return x + wx + w.cross (wx) / (1.0 + c);
}

VertexEstimate
rusinkiewiczVertex (const mesh::TriangleMesh& mesh,
                    const std::vector<FaceTensor>& tensors,
                    const std::vector<FaceCorners>& corners,
                    int v)
{
  VertexEstimate out;
  const Eigen::Vector3d& nv = mesh.vertexNormals()[v];
  if (mesh.vertexFaces().degree (v) == 0 || !(nv.squaredNorm() > 0.5))
    return out;
  Eigen::Vector3d u, w;
  tangentFrame (nv, u, w);
  double s_uu = 0.0, s_uv = 0.0, s_vv = 0.0, total = 0.0;
  const auto& vf = mesh.vertexFaces();
  for (const int* it = vf.begin (v); it != vf.end (v); ++it) {
    const FaceTensor& ft = tensors[*it];
    if (!ft.ok)
      continue;
    const double weight = corners[*it].area[cornerOf (mesh.face (*it), v)];
    // Rotate the vertex frame into the face plane, then read the face tensor in it.
    const Eigen::Vector3d ur = rotateOnto (nv, ft.n, u), wr = rotateOnto (nv, ft.n, w);
    const double ut = ur.dot (ft.t), ub = ur.dot (ft.b), wt = wr.dot (ft.t),
                 wb = wr.dot (ft.b);
    s_uu += weight * (ft.l * ut * ut + 2.0 * ft.m * ut * ub + ft.nn * ub * ub);
    s_uv += weight * (ft.l * ut * wt + ft.m * (ut * wb + ub * wt) + ft.nn * ub * wb);
    s_vv += weight * (ft.l * wt * wt + 2.0 * ft.m * wt * wb + ft.nn * wb * wb);
    total += weight;
  }
  if (!(total > 0.0))
    return out;
  // Sorted by signed value (trimesh2's diagonalize_curv orders by |k|; method.md §3.2
  // gotcha).
  symmetricEigenvalues2 (s_uu / total, s_uv / total, s_vv / total, out.k1, out.k2);
  out.normal = nv;
  out.ok = std::isfinite (out.k1) && std::isfinite (out.k2);
  return out;
}

// === Meyer et al. 2003
// ===============================================================================

VertexEstimate
meyerVertex (const mesh::TriangleMesh& mesh,
             const std::vector<FaceCorners>& corners,
             int v)
{
  VertexEstimate out;
  const Eigen::Vector3d& nv = mesh.vertexNormals()[v];
  const double area = mesh.vertexAreas()[v];
  if (mesh.vertexFaces().degree (v) == 0 || mesh.isBoundaryVertex (v) ||
      !(nv.squaredNorm() > 0.5) || !(area > 0.0))
    return out;
  const Eigen::Vector3d& p = mesh.vertex (v);
  Eigen::Vector3d laplace = Eigen::Vector3d::Zero();
  double angle_sum = 0.0;
  const auto& vf = mesh.vertexFaces();
  for (const int* it = vf.begin (v); it != vf.end (v); ++it) {
    const Eigen::Vector3i& tri = mesh.face (*it);
    const int k = cornerOf (tri, v), i = (k + 1) % 3, j = (k + 2) % 3;
    const FaceCorners& c = corners[*it];
    // Edge v-tri[i] is opposite corner j and vice versa.
    laplace +=
        c.cot[j] * (p - mesh.vertex (tri[i])) + c.cot[i] * (p - mesh.vertex (tri[j]));
    angle_sum += c.angle[k];
  }
  // K(x) = (1 / 2A) sum (cot a + cot b)(x_i - x_j) = 2 H n, H > 0 on a sphere with
  // outward n.
  const double mean = 0.5 * laplace.dot (nv) / (2.0 * area);
  const double gauss = (2.0 * M_PI - angle_sum) / area;
  const double disc = std::sqrt (std::max (mean * mean - gauss, 0.0));
  out.k1 = mean + disc;
  out.k2 = mean - disc;
  out.normal = nv;
  out.ok = std::isfinite (out.k1) && std::isfinite (out.k2);
  return out;
}

/// Spreads the low 10 bits of v to every third bit (Morton code helper).
std::uint32_t
spreadBits3 (std::uint32_t v)
{
  v &= 0x3ffu;
  v = (v | (v << 16)) & 0x030000ffu;
  v = (v | (v << 8)) & 0x0300f00fu;
  v = (v | (v << 4)) & 0x030c30c3u;
  v = (v | (v << 2)) & 0x09249249u;
  return v;
}

/// `vertices` sorted along a Morton (Z-order) curve of their positions. Visiting
/// seeds in this order makes consecutive balls overlap, so their vertices are still in
/// cache; a file's vertex order can be far from spatial (the ball walk was
/// memory-bound). Ties by index keep the order deterministic; it only changes which
/// vertex is computed when, never a result. O(k log k) in the vertices given.
std::vector<int>
spatialOrder (const mesh::TriangleMesh& mesh, const std::vector<int>& vertices)
{
  if (vertices.empty())
    return {};
  Eigen::Vector3d lo = mesh.vertex (vertices.front()), hi = lo;
  for (const int v : vertices) {
    lo = lo.cwiseMin (mesh.vertex (v));
    hi = hi.cwiseMax (mesh.vertex (v));
  }
  const double extent = (hi - lo).maxCoeff();
  const double to_cell = extent > 0.0 ? 1023.0 / extent : 0.0;
  std::vector<std::pair<std::uint32_t, int>> keyed;
  keyed.reserve (vertices.size());
  for (const int v : vertices) {
    const Eigen::Vector3d c = (mesh.vertex (v) - lo) * to_cell;
    keyed.push_back ({spreadBits3 (static_cast<std::uint32_t> (c.x())) |
                          (spreadBits3 (static_cast<std::uint32_t> (c.y())) << 1) |
                          (spreadBits3 (static_cast<std::uint32_t> (c.z())) << 2),
                      v});
  }
  std::sort (keyed.begin(), keyed.end());
  std::vector<int> order (keyed.size());
  for (std::size_t k = 0; k < keyed.size(); ++k)
    order[k] = keyed[k].second;
  return order;
}

bool
fail (std::string* error, const std::string& message)
{
  if (error != nullptr)
    *error = "computeCurvature: " + message;
  return false;
}

} // namespace

double
shapeIndex (double k1, double k2)
{
  if (k1 < k2)
    std::swap (k1, k2);
  if (!std::isfinite (k1) || !std::isfinite (k2))
    return 0.0;
  return (2.0 / M_PI) * std::atan2 (k1 + k2, k1 - k2);
}

namespace {

/// The checks and the fit radius shared by computeCurvature and computeCurvatureAt.
bool
resolveRadius (const mesh::TriangleMesh& mesh,
               const CurvatureSettings& settings,
               double& mr,
               double& radius,
               std::string* error)
{
  if (mesh.empty() || mesh.numVertices() == 0)
    return fail (error, "empty mesh");
  mr = mesh.meanEdgeLength();
  if (!(mr > 0.0) || !std::isfinite (mr))
    return fail (error, "mesh has no edge of positive length");
  if (!std::isfinite (settings.radius) || settings.radius < 0.0)
    return fail (error, "radius must be finite and >= 0");
  if (!std::isfinite (settings.radius_factor) || settings.radius_factor < 0.0)
    return fail (error, "radius_factor must be finite and >= 0");
  if (!std::isfinite (settings.planar_guard) || settings.planar_guard < 0.0)
    return fail (error, "planar_guard must be finite and >= 0");
  radius = 0.0;
  if (settings.method == CurvatureMethod::Quadric) {
    radius = settings.radius > 0.0 ? settings.radius : settings.radius_factor * mr;
    if (!(radius > 0.0))
      return fail (error, "the quadric fit needs radius > 0 or radius_factor > 0");
  }
  return true;
}

/// A field of `mesh` with nothing computed yet: every vertex as a failed one (zero
/// curvature, the mesh normal), valid = computed = 0.
void
resetField (const mesh::TriangleMesh& mesh, double radius, CurvatureField& out)
{
  const int nv = mesh.numVertices();
  out = CurvatureField();
  out.k1.assign (nv, 0.0);
  out.k2.assign (nv, 0.0);
  out.normals = mesh.vertexNormals();
  out.directions.assign (nv, Eigen::Vector3d::Zero());
  out.shape_index.assign (nv, 0.0);
  out.valid.assign (nv, 0);
  out.computed.assign (nv, 0);
  out.radius = radius;
}

/// Estimates `vertices` (distinct, not yet computed) and stores them in `out` (sized
/// by resetField). Each vertex's result depends on the vertex only, so neither the
/// subset nor the thread count changes it.
void
estimateInto (const mesh::TriangleMesh& mesh,
              const CurvatureSettings& settings,
              double mr,
              double radius,
              const std::vector<int>& vertices,
              CurvatureField& out)
{
  const int threads = std::max (settings.num_threads, 1);
  // Seeds in Morton order (cache locality of the quadric ball walks).
  const std::vector<int> order = spatialOrder (mesh, vertices);
  const int n = static_cast<int> (order.size());
  std::vector<VertexEstimate> est (n);

  if (settings.method == CurvatureMethod::Quadric) {
#ifdef _OPENMP
#pragma omp parallel num_threads(threads)
#endif
    {
      // One estimator (ball collector + scratch) per thread.
      QuadricEstimator estimator (mesh, settings, radius);
#ifdef _OPENMP
#pragma omp for schedule(dynamic, 256)
#endif
      for (int k = 0; k < n; ++k)
        est[k] = estimator.estimate (order[k]);
    }
  }
  else {
    // The 1-ring methods are cheap: every face's terms, then the vertices asked for.
    const int nf = mesh.numFaces();
    std::vector<FaceCorners> corners (nf);
    parallelFor (nf, threads, [&] (int f) { corners[f] = faceCorners (mesh, f); });
    if (settings.method == CurvatureMethod::Rusinkiewicz) {
      std::vector<FaceTensor> tensors (nf);
      parallelFor (nf, threads, [&] (int f) { tensors[f] = faceTensor (mesh, f); });
      // Gather per vertex (not scatter per face) so the summation order is fixed.
      parallelFor (n, threads, [&] (int k) {
        est[k] = rusinkiewiczVertex (mesh, tensors, corners, order[k]);
      });
    }
    else
      parallelFor (
          n, threads, [&] (int k) { est[k] = meyerVertex (mesh, corners, order[k]); });
  }

  const double kappa_min = settings.planar_guard / mr;
  for (int k = 0; k < n; ++k) {
    const int v = order[k];
    const VertexEstimate& e = est[k];
    out.computed[v] = 1;
    if (!e.ok) {
      ++out.failed_vertices; // stays as resetField left it
      continue;
    }
    out.k1[v] = e.k1;
    out.k2[v] = e.k2;
    out.normals[v] = e.normal;
    out.valid[v] = 1;
    const bool planar = std::max (std::abs (e.k1), std::abs (e.k2)) < kappa_min;
    out.shape_index[v] = planar ? 0.0 : shapeIndex (e.k1, e.k2);
    if (!planar)
      out.directions[v] = e.direction;
  }
}

} // namespace

bool
computeCurvature (const mesh::TriangleMesh& mesh,
                  const CurvatureSettings& settings,
                  CurvatureField& out,
                  std::string* error)
{
  out = CurvatureField();
  double mr = 0.0, radius = 0.0;
  if (!resolveRadius (mesh, settings, mr, radius, error))
    return false;
  resetField (mesh, radius, out);
  std::vector<int> every (mesh.numVertices());
  std::iota (every.begin(), every.end(), 0);
  estimateInto (mesh, settings, mr, radius, every, out);
  return true;
}

bool
computeCurvatureAt (const mesh::TriangleMesh& mesh,
                    const CurvatureSettings& settings,
                    const std::vector<int>& vertices,
                    CurvatureField& out,
                    std::string* error)
{
  double mr = 0.0, radius = 0.0;
  if (!resolveRadius (mesh, settings, mr, radius, error))
    return false;
  const int nv = mesh.numVertices();
  for (int v : vertices)
    if (v < 0 || v >= nv)
      return fail (error, "vertex " + std::to_string (v) + " is not in the mesh");
  if (out.computed.size() != static_cast<std::size_t> (nv) || out.radius != radius)
    resetField (mesh, radius, out);
  // The vertices not computed yet, each once.
  std::vector<int> todo;
  for (const int v : vertices)
    if (!out.computed[v])
      todo.push_back (v);
  std::sort (todo.begin(), todo.end());
  todo.erase (std::unique (todo.begin(), todo.end()), todo.end());
  if (!todo.empty())
    estimateInto (mesh, settings, mr, radius, todo, out);
  return true;
}

} // namespace geometry
} // namespace pcl_mchmm
