#pragma once
/// \file observability.hpp
/// Observability of the fine filter's linearised error model (docs/algorithm.md §10):
/// x_j = Phi_j x_{j-1} (Eq 18 over filter period j), z_j = H_j x_j + v_j, v_j ~ N(0, R)
/// (Eq 19) at the filter epochs j = 1 ... E of the case's schedule, on its nominal run.
///
/// Everything is said about x_0, the error state at the start of the fine phase:
///  * the observability Gramian W(t_j) = sum_{i<=j} Psi_i^T H_i^T R^-1 H_i Psi_i with
///    Psi_i = Phi_i ... Phi_1 (the information the measurements up to t_j carry on x_0);
///  * its generalised eigenpairs against the prior's information P0^-1: W v = lambda P0^-1 v.
///    lambda is the measurements' information along v relative to the prior's
///    (independent of units and scaling); in the prior's whitened metric the posterior
///    variance along it is 1/(1 + lambda) of the prior's (the plain posterior/prior
///    variance ratio of u^T x when the prior is uncorrelated). A direction with lambda < 1 is one
///    the alignment learns less about than it knew before it started: "not observable in this
///    alignment";
///  * per state, the degree of observability d_i(t) = 1 - [(P0^-1 + W(t))^-1]_ii / P0_ii,
///    the fraction of its prior variance the measurements have removed (no process noise:
///    observability is the deterministic property), and the first epoch at which
///    d_i >= 1/2 (the measurements' information equals the prior's).
/// The structural rank counts lambda above kRankTolerance * lambda_max (about 4500 times
/// the rounding of the eigen-decomposition): on a model without earth rotation (the
/// analytic cases of the tests) the static base loses 4 directions, rotation about the
/// vertical 4, a multi-axis schedule 1 (the azimuth, which only the earth rate shows).
#include <string>
#include <vector>

#include "case.hpp"
#include "fine_model.hpp"

namespace platalign {

using MatX = Eigen::MatrixXd;
using VecX = Eigen::VectorXd;

/// A direction given a name: what the state blocks are compared with.
struct NamedAxis {
  std::string name;  ///< e.g. "the rotation axis (platform y)", "the vertical"
  Vec3 u_p;          ///< unit vector, platform (= computed) axes
};

/// A linear model over epochs: what the analysis needs, independent of where it came from.
struct ObservabilityModel {
  double t0_s = 0.0;               ///< time of x_0, s
  std::vector<double> t_s;         ///< epoch j's time, s
  std::vector<MatX> Phi;           ///< [j]: x_{j-1} -> x_j
  std::vector<MatX> H;             ///< [j]: measurement Jacobian at epoch j
  MatX R;                          ///< measurement covariance (the same at every epoch)
  MatX P0;                         ///< prior covariance of x_0 (positive definite)
  std::vector<StateBlock> blocks;  ///< the state layout (ids, titles, offsets, units)
  std::vector<NamedAxis> axes;     ///< named directions for the eigenvectors, most specific first
  int states() const { return static_cast<int>(P0.rows()); }
};

/// Relative tolerance of the structural rank (lambda_k > tol * lambda_max).
inline constexpr double kRankTolerance = 1e-12;
/// lambda below this: not observable in this alignment (posterior sigma > prior / sqrt 2).
inline constexpr double kObservableInformationRatio = 1.0;

/// One generalised eigen-direction of the Gramian at the end.
struct ObservabilityDirection {
  double lambda = 0.0;     ///< measurement information / prior information along it
  double sigma_ratio = 1;  ///< 1 / sqrt(1 + lambda): posterior / prior sigma, whitened metric
  VecX u;                  ///< unit vector in prior-sigma units (x_i / sigma0_i)
  std::string name;        ///< e.g. "gyro drift along the rotation axis (platform y)"
};

struct ObservabilityResult {
  std::vector<double> t_s;   ///< epochs
  std::vector<VecX> degree;  ///< [epoch]: d_i per state
  std::vector<VecX> lambda;  ///< [epoch]: generalised eigenvalues, descending
  std::vector<double>
      t_observable_s;  ///< per state: first epoch (case time) with d_i >= 1/2; NaN: never
  std::vector<ObservabilityDirection> directions;  ///< at the last epoch, lambda descending
  int structural_rank = 0;        ///< lambda > kRankTolerance * lambda_max at the end
  int observable_directions = 0;  ///< lambda >= kObservableInformationRatio at the end
  /// Names of the directions with lambda < kObservableInformationRatio (weakest first).
  std::vector<std::string> unobservable;
};

/// The analysis of a model. Throws std::invalid_argument for inconsistent sizes or a P0
/// that is not positive definite.
ObservabilityResult analyse_observability(const ObservabilityModel& m);

/// A name for a unit direction u (prior-sigma units): its dominant block and, for a
/// 3-component block, the best-matching named axis ("gyro drift along the vertical"), or
/// its mixture ("attitude error 61 % + accelerometer bias 39 %").
/// prior_sigma (the prior's sigmas, SI): a block's direction is compared with the axes in
/// physical units (S u); empty: in the units of u.
std::string name_direction(const VecX& u, const std::vector<StateBlock>& blocks,
                           const std::vector<NamedAxis>& axes, const VecX& prior_sigma = VecX());

/// The fine filter's model of a case on its nominal run (the centre of the initial-attitude
/// dispersion, no sensor error, no noise; covariance_analysis.hpp's nominal run): the
/// filter's own Phi and H per epoch, its P0 and R, the case's rotation axes and the vertical.
ObservabilityModel observability_model(const Case& c);

/// A name for the rotation axes of a schedule ("single-axis about platform y", ...).
std::string describe_schedule(const Schedule& s);

}  // namespace platalign
