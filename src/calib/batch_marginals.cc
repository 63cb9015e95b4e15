#include "batch_problem.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <unordered_map>

#include <Eigen/Dense>
#include <Eigen/SparseCholesky>
#include <ceres/covariance.h>

#include "lvicalib/units.h"

namespace lvicalib {
namespace {

const char* DofName(int i) {
  static const char* kNames[6] = {"rotation about x", "rotation about y", "rotation about z",
                                  "translation along x", "translation along y", "translation along z"};
  return kNames[i];
}

}  // namespace

std::vector<double*> BatchProblem::NuisanceBlocks(State* s) const {
  std::vector<double*> out;
  for (size_t k = 0; k < s->pose.size(); ++k) {
    for (double* b : {s->pose[k].data(), s->vb[k].data()}) {
      if (problem_->HasParameterBlock(b)) out.push_back(b);
    }
  }
  for (auto& d : s->drift) {
    if (problem_->HasParameterBlock(d.data())) out.push_back(d.data());
  }
  for (double* b : {s->g.data(), &s->dt_I_C, &s->dt_I_L}) {
    if (problem_->HasParameterBlock(b)) out.push_back(b);
  }
  return out;
}

bool BatchProblem::SparseJacobian(const std::vector<double*>& order, const std::vector<ceres::ResidualBlockId>& residual_blocks,
                    Eigen::SparseMatrix<double>* J, bool apply_loss) const {
  ceres::Problem::EvaluateOptions eo;
  eo.parameter_blocks = order;
  eo.residual_blocks = residual_blocks;
  eo.apply_loss_function = apply_loss;
  eo.num_threads = Threads();
  ceres::CRSMatrix crs;
  if (!problem_->Evaluate(eo, nullptr, nullptr, nullptr, &crs)) return false;
  std::vector<Eigen::Triplet<double>> trips;
  trips.reserve(crs.values.size());
  for (int r = 0; r < crs.num_rows; ++r) {
    for (int k = crs.rows[r]; k < crs.rows[r + 1]; ++k) trips.emplace_back(r, crs.cols[k], crs.values[k]);
  }
  J->resize(crs.num_rows, crs.num_cols);
  J->setFromTriplets(trips.begin(), trips.end());
  return true;
}

std::vector<BatchProblem::Slot> BatchProblem::Slots(State* s) const {
  const bool cam = UsesCamera(mode_), lidar = UsesLidar(mode_);
  std::vector<Slot> slots;
  if (cam) slots.push_back({s->T_I_C.data(), 0, 6});
  if (lidar) slots.push_back({s->T_I_L.data(), 6, 6});
  if (cam && !problem_->IsParameterBlockConstant(&s->dt_I_C)) slots.push_back({&s->dt_I_C, 12, 1});
  if (lidar && !problem_->IsParameterBlockConstant(&s->dt_I_L)) slots.push_back({&s->dt_I_L, 13, 1});
  return slots;
}

void BatchProblem::ScatterSlots(const std::vector<Slot>& slots, const Eigen::MatrixXd& M, Mat14* out) {
  out->setZero();
  for (size_t i = 0, ri = 0; i < slots.size(); ri += slots[i].size, ++i) {
    for (size_t j = 0, rj = 0; j < slots.size(); rj += slots[j].size, ++j) {
      out->block(slots[i].offset, slots[j].offset, slots[i].size, slots[j].size) =
          M.block(ri, rj, slots[i].size, slots[j].size);
    }
  }
}

Eigen::VectorXd BatchProblem::FamilyRowWeights(const FamilyScales& scales) const {
  std::unordered_map<ceres::ResidualBlockId, double> weight;
  auto put = [&](const std::vector<ceres::ResidualBlockId>& blocks, double scale) {
    for (ceres::ResidualBlockId b : blocks) weight[b] = 1.0 / std::sqrt(scale);
  };
  put(corner_blocks_, scales.corners);
  put(pose_blocks_, scales.scan_poses);
  put(plane_blocks_, scales.planes);
  put(imu_blocks_, scales.imu);
  put(bias_blocks_, scales.bias_walk);
  std::vector<double> rows;
  for (ceres::ResidualBlockId b : data_blocks_) {
    const int n = problem_->GetCostFunctionForResidualBlock(b)->num_residuals();
    const auto it = weight.find(b);
    rows.insert(rows.end(), n, it == weight.end() ? 1.0 : it->second);
  }
  return Eigen::Map<const Eigen::VectorXd>(rows.data(), static_cast<Eigen::Index>(rows.size()));
}

BatchProblem::Marginals BatchProblem::ComputeMarginals(State* s, const Eigen::VectorXd* row_weights) const {
  Marginals m;
  const bool cam = UsesCamera(mode_), lidar = UsesLidar(mode_);
  const std::vector<Slot> slots = Slots(s);
  const int n_ext = 6 * ((cam ? 1 : 0) + (lidar ? 1 : 0));
  auto is_slot = [&](const double* b) {
    return std::any_of(slots.begin(), slots.end(), [&](const Slot& sl) { return sl.block == b; });
  };
  std::vector<double*> order;
  for (double* b : NuisanceBlocks(s)) {
    if (!is_slot(b) && !problem_->IsParameterBlockConstant(b)) order.push_back(b);
  }
  if (cam != lidar) {
    // The other sensor's extrinsic, unused in an individual mode, if present.
    double* other = cam ? s->T_I_L.data() : s->T_I_C.data();
    if (problem_->HasParameterBlock(other) && !problem_->IsParameterBlockConstant(other)) order.push_back(other);
  }
  std::vector<double*> slot_blocks;
  int ns = 0;
  for (const Slot& sl : slots) {
    order.push_back(sl.block);
    slot_blocks.push_back(sl.block);
    ns += sl.size;
  }
  Eigen::SparseMatrix<double> J;
  if (!SparseJacobian(order, data_blocks_, &J)) {
    m.failure = "the Jacobian could not be evaluated";
    m.weak_directions = {m.failure};
    return m;
  }
  if (row_weights != nullptr) {
    if (row_weights->size() != J.rows()) {
      m.failure = "the row weights do not match the Jacobian's rows";
      m.weak_directions = {m.failure};
      return m;
    }
    J = row_weights->asDiagonal() * J;
  }
  const Eigen::SparseMatrix<double> H = J.transpose() * J;
  const int nn = static_cast<int>(H.cols()) - ns;
  Eigen::SparseMatrix<double> Hnn = H.topLeftCorner(nn, nn);
  const Eigen::MatrixXd Hns = Eigen::MatrixXd(H.topRightCorner(nn, ns));
  const Eigen::MatrixXd Hss = Eigen::MatrixXd(H.bottomRightCorner(ns, ns));
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(Hnn);
  bool nuisance_ok = ldlt.info() == Eigen::Success && ldlt.vectorD().minCoeff() > 0;
  if (!nuisance_ok) {
    // An unobservable nuisance direction: no covariance. For the weak
    // directions only, H_nn gets 1e-12 of its largest diagonal, so that it
    // shows as an unbounded extrinsic direction.
    m.failure = "the trajectory's information (nodes, velocities, biases, gravity) is not positive definite";
    double max_diag = 0;
    for (int i = 0; i < nn; ++i) max_diag = std::max(max_diag, Hnn.coeff(i, i));
    for (int i = 0; i < nn; ++i) Hnn.coeffRef(i, i) += 1e-12 * max_diag + 1e-12;
    ldlt.compute(Hnn);
    if (ldlt.info() != Eigen::Success) {
      m.weak_directions = {m.failure};
      return m;
    }
  }
  Eigen::MatrixXd S = Hss - Hns.transpose() * ldlt.solve(Hns);
  S = (0.5 * (S + S.transpose())).eval();  // eval: the transpose aliases S

  // The weak directions: the data's information on the extrinsics alone.
  {
    Eigen::MatrixXd See = S.topLeftCorner(n_ext, n_ext);
    const int nd = ns - n_ext;
    if (nd > 0) {
      Eigen::MatrixXd Sdd = S.bottomRightCorner(nd, nd);
      // The same relative 1e-12 as H_nn's fallback, so that an offset the
      // data do not fix marginalises to nothing instead of to a NaN.
      Sdd.diagonal().array() += 1e-12 * Sdd.diagonal().maxCoeff() + 1e-30;
      See -= S.topRightCorner(n_ext, nd) * Sdd.ldlt().solve(S.bottomLeftCorner(nd, n_ext));
    }
    m.weak_directions = WeakDirectionsOf(See, cam, &m.directions);
  }

  // The covariance: the whole problem's marginal information, with the priors.
  if (!nuisance_ok) return m;
  if (!prior_blocks_.empty()) {
    Eigen::SparseMatrix<double> Jp;
    if (!SparseJacobian(slot_blocks, prior_blocks_, &Jp)) {
      m.failure = "the priors' Jacobian could not be evaluated";
      return m;
    }
    S += Eigen::MatrixXd(Jp.transpose() * Jp);
  }
  const Eigen::LDLT<Eigen::MatrixXd> s_ldlt(S);
  if (s_ldlt.info() != Eigen::Success || !(s_ldlt.vectorD().minCoeff() > 0)) {
    m.failure = "the extrinsics' marginal information is not positive definite (an unobservable extrinsic or "
                "offset direction)";
    return m;
  }
  Eigen::MatrixXd M = s_ldlt.solve(Eigen::MatrixXd::Identity(ns, ns));
  M = (0.5 * (M + M.transpose())).eval();  // eval: the transpose aliases M
  ScatterSlots(slots, M, &m.covariance);
  if (!m.covariance.allFinite()) {
    m.failure = "the covariance is not finite";
    return m;
  }
  m.covariance_ok = true;
  return m;
}

double BatchProblem::Redundancy(State* s, const std::vector<ceres::ResidualBlockId>& family) const {
  if (family.empty()) return 0;
  std::vector<double*> order;
  for (double* b : NuisanceBlocks(s)) {
    if (!problem_->IsParameterBlockConstant(b)) order.push_back(b);
  }
  for (double* b : {s->T_I_C.data(), s->T_I_L.data()}) {
    if (problem_->HasParameterBlock(b) && !problem_->IsParameterBlockConstant(b)) order.push_back(b);
  }
  std::vector<ceres::ResidualBlockId> all = data_blocks_;
  all.insert(all.end(), prior_blocks_.begin(), prior_blocks_.end());
  Eigen::SparseMatrix<double> J, Jf;
  if (!SparseJacobian(order, all, &J, false) || !SparseJacobian(order, family, &Jf, false)) return -1;
  const double rows = static_cast<double>(Jf.rows());
  const Eigen::SparseMatrix<double> H = J.transpose() * J;
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(H);
  if (ldlt.info() != Eigen::Success || !(ldlt.vectorD().minCoeff() > 0)) return rows;
  // tr(H^-1 Jf^T Jf) = sum over Jf's entries of Jf(r, c) (H^-1 Jf^T)(c, r),
  // solved a few hundred columns at a time.
  const Eigen::SparseMatrix<double, Eigen::ColMajor> JfT = Jf.transpose();
  const Eigen::SparseMatrix<double, Eigen::RowMajor> Jf_rows = Jf;
  double absorbed = 0;
  constexpr int kColumns = 256;
  for (int c0 = 0; c0 < JfT.cols(); c0 += kColumns) {
    const int nc = std::min<int>(kColumns, static_cast<int>(JfT.cols()) - c0);
    const Eigen::MatrixXd X = ldlt.solve(Eigen::MatrixXd(JfT.middleCols(c0, nc)));
    for (int r = 0; r < nc; ++r) {
      for (Eigen::SparseMatrix<double, Eigen::RowMajor>::InnerIterator it(Jf_rows, c0 + r); it; ++it) {
        absorbed += it.value() * X(it.col(), r);
      }
    }
  }
  return rows - absorbed;
}

bool BatchProblem::CeresCovariance(State* s, Mat14* out) {
  ceres::Covariance::Options co;
  co.num_threads = Threads();
  co.algorithm_type = ceres::SPARSE_QR;
  ceres::Covariance cov(co);
  const std::vector<Slot> slots = Slots(s);
  std::vector<std::pair<const double*, const double*>> pairs;
  for (size_t i = 0; i < slots.size(); ++i)
    for (size_t j = i; j < slots.size(); ++j) pairs.push_back({slots[i].block, slots[j].block});
  if (!cov.Compute(pairs, problem_.get())) return false;
  out->setZero();
  std::vector<const double*> list;
  int n = 0;
  for (const Slot& sl : slots) {
    list.push_back(sl.block);
    n += sl.size;
  }
  std::vector<double> b(n * n);
  if (!cov.GetCovarianceMatrixInTangentSpace(list, b.data())) return false;
  const Eigen::MatrixXd M =
      Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(b.data(), n, n);
  ScatterSlots(slots, M, out);
  return out->allFinite();
}

std::vector<std::string> BatchProblem::WeakDirectionsOf(const Eigen::MatrixXd& S, bool cam,
                                                        std::vector<ObservabilityDirection>* directions) const {
  const int ne = static_cast<int>(S.rows());
  // In units of the thresholds: a direction is weak when its sigma there exceeds 1.
  Eigen::VectorXd D(ne);
  for (int i = 0; i < ne; ++i) D(i) = (i % 6) < 3 ? o_.weak_rotation_deg * kRadPerDeg : o_.weak_translation_m;
  const Eigen::MatrixXd Ss = D.asDiagonal() * S * D.asDiagonal();
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(0.5 * (Ss + Ss.transpose()));
  std::vector<std::string> weak;
  if (directions) directions->clear();
  // Eigenvalues ascend: the weakest direction first.
  for (int i = 0; i < ne; ++i) {
    const double lambda = es.eigenvalues()(i);
    const Eigen::VectorXd v = es.eigenvectors().col(i);
    int dom = 0;
    v.cwiseAbs().maxCoeff(&dom);
    const bool is_C = cam && dom < 6;
    const std::string name = std::string(is_C ? "T_I_C " : "T_I_L ") + DofName(dom % 6) +
                             ((dom % 6) < 3 ? (is_C ? " of C" : " of L") : " of I");
    const double sigma = lambda > 0 ? 1.0 / std::sqrt(lambda) : INFINITY;
    if (directions) directions->push_back({name, sigma, v(dom) * v(dom)});
    if (lambda >= 1.0) continue;
    char buf[256];
    std::snprintf(buf, sizeof(buf), "%s: 1-sigma from the data %s the %s threshold (share %.0f%%)", name.c_str(),
                  std::isfinite(sigma) ? (std::to_string(sigma) + " x").c_str() : "unbounded,",
                  (dom % 6) < 3 ? (std::to_string(o_.weak_rotation_deg) + " deg").c_str()
                                : (std::to_string(o_.weak_translation_m) + " m").c_str(),
                  100.0 * v(dom) * v(dom));
    weak.push_back(buf);
  }
  return weak;
}

}  // namespace lvicalib
