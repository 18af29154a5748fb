#include "fine_augmented.hpp"

#include <Eigen/Cholesky>
#include <stdexcept>

#include "earth.hpp"
#include "quadrature.hpp"

namespace platalign {

namespace u = units;

namespace {

constexpr AugmentBlockInfo kAugmentBlocks[] = {
    {AugmentKind::kTorquerScaleFactor, "torquer_scale_factor", "dK_G", "torquer scale factor", 3,
     "ppm", "ppm", u::ppm, true},
    {AugmentKind::kTorquerMisalignment, "torquer_misalignment", "E_G", "torquer misalignment", 6,
     "arcsec", "\u2033", u::arcsec, true},
    {AugmentKind::kGSensitiveDrift, "g_sensitive_drift", "k_g1", "g-sensitive drift", 9,
     "deg_per_h_per_g", "deg/h/g", u::deg_per_h_per_g, true},
    {AugmentKind::kDriftCrossTerms, "drift_cross_terms", "k_g3", "g\u00B2-sensitive drift", 9,
     "deg_per_h_per_g2", "deg/h/g\u00B2", u::deg_per_h_per_g2, true},
    {AugmentKind::kAccScaleFactor, "acc_scale_factor", "K_a1", "accelerometer scale factor", 3,
     "ppm", "ppm", u::ppm, false},
    {AugmentKind::kAccAsymmetry, "acc_asymmetry", "K_a1*", "accelerometer asymmetry", 3, "ppm",
     "ppm", u::ppm, false},
    {AugmentKind::kAccMisalignment, "acc_misalignment", "E_a", "accelerometer misalignment", 6,
     "arcsec", "\u2033", u::arcsec, false},
};

constexpr const char* kNames3[] = {"x", "y", "z"};
constexpr const char* kNames6[] = {"xy", "xz", "yx", "yz", "zx", "zy"};
constexpr const char* kNames9[] = {"xx", "xy", "xz", "yx", "yy", "yz", "zx", "zy", "zz"};

bool f_dependent(AugmentKind k) {
  return k == AugmentKind::kGSensitiveDrift || k == AugmentKind::kDriftCrossTerms;
}

/// [fx fy, fx fz, fy fz]: what k_g3 multiplies (Eq 17).
Vec3 cross_products(const Vec3& f) { return {f.x() * f.y(), f.x() * f.z(), f.y() * f.z()}; }

/// The block's columns of the attitude error rate (gyro blocks) at (w_cmd, f_c).
Eigen::MatrixXd block_rate(AugmentKind k, const Vec3& w_cmd, const Vec3& f_c) {
  switch (k) {
    case AugmentKind::kTorquerScaleFactor:
      return Mat3(w_cmd.asDiagonal());
    case AugmentKind::kTorquerMisalignment:
      return installation_jacobian(w_cmd);
    case AugmentKind::kGSensitiveDrift:
      return matrix_jacobian(f_c);
    case AugmentKind::kDriftCrossTerms:
      return matrix_jacobian(cross_products(f_c));
    default:
      return Eigen::MatrixXd::Zero(3, augment_info(k).size);
  }
}

/// The block's columns of H (accelerometer blocks) at the prediction g_c.
Eigen::MatrixXd block_measurement(AugmentKind k, const Vec3& g_c) {
  switch (k) {
    case AugmentKind::kAccScaleFactor:
      return Mat3(g_c.asDiagonal());
    case AugmentKind::kAccAsymmetry:
      return Mat3(g_c.cwiseAbs().asDiagonal());
    case AugmentKind::kAccMisalignment:
      return installation_jacobian(g_c);
    default:
      return Eigen::MatrixXd::Zero(3, augment_info(k).size);
  }
}

}  // namespace

std::span<const AugmentBlockInfo> augment_blocks() { return kAugmentBlocks; }

const AugmentBlockInfo& augment_info(AugmentKind k) {
  for (const AugmentBlockInfo& b : kAugmentBlocks)
    if (b.kind == k) return b;
  throw std::logic_error("augment_info: unknown block");
}

const char* component_name(int size, int i) {
  if (size == 3 && i >= 0 && i < 3) return kNames3[i];
  if (size == 6 && i >= 0 && i < 6) return kNames6[i];
  if (size == 9 && i >= 0 && i < 9) return kNames9[i];
  throw std::logic_error("component_name: no names for this block size");
}

FilterLayout FilterLayout::of(const FineSpec& f) {
  FilterLayout l;
  l.blocks.assign(kStateLayout.begin(), kStateLayout.end());
  for (const AugmentSpec& a : f.augment) {
    const AugmentBlockInfo& info = augment_info(a.kind);
    if (static_cast<int>(a.sigma.size()) != info.size || a.x0.size() != a.sigma.size())
      throw std::logic_error("FilterLayout: a block's prior does not have its size");
    l.blocks.push_back({info.id, info.symbol, info.title, l.n, info.size, info.unit,
                        info.unit_label, info.unit_si, false});
    l.kinds.push_back(a.kind);
    l.n += info.size;
  }
  return l;
}

FilterLayout FilterLayout::of_kinds(const std::vector<AugmentKind>& kinds) {
  FineSpec f;
  for (AugmentKind k : kinds) {
    const int size = augment_info(k).size;
    f.augment.push_back({k, std::vector<double>(size, 0.0), std::vector<double>(size, 1.0), ""});
  }
  return of(f);
}

Eigen::Matrix<double, 3, 6> installation_jacobian(const Vec3& v) {
  // (E v)_x = E_xy v_y + E_xz v_z, (E v)_y = E_yx v_x + E_yz v_z, (E v)_z = E_zx v_x + E_zy v_y
  Eigen::Matrix<double, 3, 6> M = Eigen::Matrix<double, 3, 6>::Zero();
  M(0, 0) = v.y();
  M(0, 1) = v.z();
  M(1, 2) = v.x();
  M(1, 3) = v.z();
  M(2, 4) = v.x();
  M(2, 5) = v.y();
  return M;
}

Eigen::Matrix<double, 3, 9> matrix_jacobian(const Vec3& v) {
  // (K v)_i = sum_j K(i, j) v_j: component 3 i + j multiplies v_j in row i.
  Eigen::Matrix<double, 3, 9> M = Eigen::Matrix<double, 3, 9>::Zero();
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) M(i, 3 * i + j) = v(j);
  return M;
}

Eigen::MatrixXd rate_coupling(const FilterLayout& layout, const Vec3& w_cmd, const Vec3& f_c) {
  Eigen::MatrixXd b = Eigen::MatrixXd::Zero(3, layout.augmented());
  for (std::size_t i = 0; i < layout.kinds.size(); ++i) {
    const StateBlock& blk = layout.blocks[kStateLayout.size() + i];
    b.middleCols(blk.offset - kStates, blk.size) = block_rate(layout.kinds[i], w_cmd, f_c);
  }
  return b;
}

Eigen::MatrixXd measurement_columns(const FilterLayout& layout, const Vec3& g_c) {
  Eigen::MatrixXd h = Eigen::MatrixXd::Zero(3, layout.augmented());
  for (std::size_t i = 0; i < layout.kinds.size(); ++i) {
    const StateBlock& blk = layout.blocks[kStateLayout.size() + i];
    h.middleCols(blk.offset - kStates, blk.size) = block_measurement(layout.kinds[i], g_c);
  }
  return h;
}

bool has_f_dependent_coupling(const FilterLayout& layout) {
  for (AugmentKind k : layout.kinds)
    if (f_dependent(k)) return true;
  return false;
}

Eigen::MatrixXd period_coupling(const FilterLayout& layout, const PeriodTransition& pt,
                                const Mat3& C_e_n, const Mat3& C_c_i_start, const Vec3& w,
                                const Vec3& w_cmd, double t0, double T, const Vec3& f_n) {
  Eigen::MatrixXd B = Eigen::MatrixXd::Zero(3, layout.augmented());
  for (std::size_t i = 0; i < layout.kinds.size(); ++i) {
    const AugmentKind k = layout.kinds[i];
    const StateBlock& blk = layout.blocks[kStateLayout.size() + i];
    if (!augment_info(k).gyro || f_dependent(k)) continue;
    // b constant over the period (the command is held): exactly Gamma b.
    B.middleCols(blk.offset - kStates, blk.size) = pt.Gamma * block_rate(k, w_cmd, Vec3::Zero());
  }
  if (!has_f_dependent_coupling(layout)) return B;
  // The specific force along the computed frame turns over the period (with the platform
  // and the earth): the integral by the project's Gauss-Legendre rule.
  for (std::size_t q = 0; q < kGauss5Nodes.size(); ++q) {
    const double tau = kGauss5Nodes[q] * T;
    const Mat3 C_c_i = C_c_i_start * exp_so3(w * tau);
    const Vec3 f_c = ((C_e_n * C_i_e(t0 + tau)) * C_c_i).transpose() * f_n;
    const Mat3 to_end = exp_so3(-w * (T - tau));  // exp(-[w x](T - tau))
    for (std::size_t i = 0; i < layout.kinds.size(); ++i) {
      const AugmentKind k = layout.kinds[i];
      if (!f_dependent(k)) continue;
      const StateBlock& blk = layout.blocks[kStateLayout.size() + i];
      B.middleCols(blk.offset - kStates, blk.size) +=
          (kGauss5Weights[q] * T) * to_end * block_rate(k, w_cmd, f_c);
    }
  }
  return B;
}

Eigen::MatrixXd augmented_initial_covariance(const FineSpec& f, const Mat3& C_c_n) {
  Eigen::MatrixXd P = Eigen::MatrixXd::Zero(f.states(), f.states());
  P.topLeftCorner<kStates, kStates>() = initial_covariance(f, C_c_n);
  int i = kStates;
  for (const AugmentSpec& a : f.augment)
    for (double s : a.sigma) {
      P(i, i) = s * s;
      ++i;
    }
  return P;
}

Eigen::VectorXd augmented_initial_state(const FineSpec& f) {
  Eigen::VectorXd x = Eigen::VectorXd::Zero(f.states());
  int i = kStates;
  for (const AugmentSpec& a : f.augment)
    for (double m : a.x0) x(i++) = m;
  return x;
}

void fine_align_augmented(const FineSetup& setup, const Measurements& meas, const Mat3& C_c_i_start,
                          FineResult& res, std::vector<AugmentedStep>* steps) {
  if (meas.sample != SampleKind::kInstantaneous)
    throw std::logic_error("fine_align_augmented: instantaneous samples only (case.cpp refuses)");
  const Timeline& tl = meas.timeline;
  const double T = tl.torque_period_s;
  const Vec3 f_n = f_static_n(setup.nav.g_mps2);
  const Mat3 C_e_n_site = C_e_n(setup.nav.site);
  const ProcessNoise q = ProcessNoise::of(setup.tuning);
  const Mat3 R = measurement_covariance(setup.tuning);
  const FilterLayout layout = FilterLayout::of(setup.tuning);
  const int n = layout.n, m = layout.augmented();
  const int ka = kAccBias;

  res.epochs.clear();
  res.diverged = false;
  res.reason.clear();
  res.augmented_kinds = layout.kinds;
  if (steps) steps->clear();
  res.epochs.reserve(tl.fine_epochs);
  Mat3 C_c_i = C_c_i_start;
  Eigen::VectorXd x = augmented_initial_state(setup.tuning);  // §4.1 and the blocks' means
  Eigen::MatrixXd P =
      augmented_initial_covariance(setup.tuning, C_i_n(setup.nav.site, tl.coarse_end_s()) * C_c_i);
  P = (0.5 * (P + P.transpose())).eval();
  Feedback fb{setup.tuning.feedback_sign, setup.tuning.feedback_drift, Vec3::Zero()};
  Eigen::MatrixXd Phi_top(3, n), Rows(3, n), H(3, n), HP(3, n), Kt(3, n), KHP(n, n);

  for (int j = 1; j <= tl.fine_epochs; ++j) {
    // Propagate over the filter period's torque periods (Eq 18, exact per period):
    // the phi rows compose as A <- A_k A, G <- A_k G + Gamma_k, B <- A_k B + B_k.
    const int k1 = tl.fine_epoch_period(j), k0 = k1 - tl.periods_per_filter + 1;
    FilterTransition ft;
    Eigen::MatrixXd B = Eigen::MatrixXd::Zero(3, m);
    for (int k = k0; k <= k1; ++k) {
      const Vec3& w_cmd = meas.w_cmd_p[k - 1];
      const Vec3 w = w_cmd + fb.drift_rad_per_s;  // the computed frame's rate (Eq 6-7)
      const PeriodTransition pt = period_transition(w, T);
      const Eigen::MatrixXd Bk =
          period_coupling(layout, pt, C_e_n_site, C_c_i, w, w_cmd, tl.t(k - 1), T, f_n);
      B = (pt.A * B + Bk).eval();
      C_c_i = C_c_i * pt.A.transpose();  // exp([w x] T)
      ft.append(pt, q, T);
    }
    // Predict: Phi = I but its phi rows [A, G, 0, B]; Qd as the 9-state filter's (the
    // blocks are constants: no noise of their own, and none reaches them).
    Phi_top.setZero();
    Phi_top.block<3, 3>(0, kPhi) = ft.A;
    Phi_top.block<3, 3>(0, kDrift) = ft.G;
    Phi_top.rightCols(m) = B;
    const Vec3 x_phi = Phi_top * x;
    x.segment<3>(kPhi) = x_phi;
    Rows.noalias() = Phi_top * P;                  // phi rows of Phi P
    const Mat3 P_pp = Rows * Phi_top.transpose();  // Phi P Phi^T, phi-phi
    P.topRows(3) = Rows;
    P.leftCols(3) = Rows.transpose();
    P.topLeftCorner<3, 3>() = 0.5 * (P_pp + P_pp.transpose());
    P.topLeftCorner<kStates, kStates>() += ft.Qd();

    // Measurement (Eq 19) with the accelerometer blocks' columns.
    const int k_e = k1;
    const double t_e = tl.t(k_e);
    const Mat3 C_i_n_e = C_e_n_site * C_i_e(t_e);  // C_i_n(t_e), Eq 4
    const Vec3 g_c = (C_i_n_e * C_c_i).transpose() * f_n;
    H.setZero();
    H.block<3, 3>(0, kPhi) = skew(g_c);
    H.block<3, 3>(0, ka) = Mat3::Identity();
    H.rightCols(m) = measurement_columns(layout, g_c);
    const Vec3 z = meas.f_meas_p[k_e - 1] - g_c;
    if (steps) {
      AugmentedStep& st = steps->emplace_back();
      st.Phi = Eigen::MatrixXd::Identity(n, n);
      st.Phi.topRows(3) = Phi_top;
      st.H = H;
    }

    // Joseph-form update, as fine_kernel.hpp: P - K HP - (K HP)^T + K S K^T.
    HP.noalias() = H * P;
    Mat3 S = HP * H.transpose() + R;
    S = (0.5 * (S + S.transpose())).eval();
    const Eigen::LLT<Mat3> llt(S);
    if (llt.info() != Eigen::Success) {
      res.diverged = true;
      res.reason =
          "innovation covariance not positive definite at t = " + std::to_string(t_e) + " s";
      return;
    }
    Kt = llt.solve(HP);  // K^T = S^-1 H P
    const Vec3 innovation = z - H * x;
    const double nis = innovation.dot(llt.solve(innovation));
    x.noalias() += Kt.transpose() * innovation;
    KHP.noalias() = Kt.transpose() * HP;
    const Eigen::MatrixXd SKt = S * Kt;
    P -= KHP;
    P -= KHP.transpose();
    P.noalias() += Kt.transpose() * SKt;
    P = (0.5 * (P + P.transpose())).eval();

    FineEpoch& ep = res.epochs.emplace_back();
    ep.t_s = t_e;
    ep.period = k_e;
    ep.nis = nis;
    ep.x = x.head<kStates>();
    ep.x.segment<3>(kDrift) += fb.drift_rad_per_s;  // total drift estimate
    ep.x_aug = x.tail(m);
    fb.apply(x, C_c_i);  // Eq 21
    ep.C_c_n = C_i_n_e * C_c_i;
    ep.C_c_i = C_c_i;
    ep.P = P.topLeftCorner<kStates, kStates>();
    ep.P_full = P;
    if (!x.allFinite() || !P.allFinite()) {
      res.diverged = true;
      res.reason = "state or covariance not finite at t = " + std::to_string(t_e) + " s";
      return;
    }
  }
}

}  // namespace platalign
