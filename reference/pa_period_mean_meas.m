function [g_c, H] = pa_period_mean_meas(C_c_i_start, w, t_e, T, site, alt)
% PA_PERIOD_MEAN_MEAS  Predicted specific force and measurement matrix of a period_mean
%   accelerometer sample in the fine phase (spec docs/algorithm.md §6, period_mean).
%
%   [g_c, H] = pa_period_mean_meas(C_c_i_start, w, t_e, T, site, alt)
%
%   C_c_i_start : computed frame at t_e - T (start of the last torque period)
%   w           : the computed frame's rate over that period, w_cmd,k + d_fb [rad/s]
%   t_e         : filter epoch [s];  T: torque period [s];  site: pa_C_i_n site struct
%   alt         : expm instead of Rodrigues (round-off studies only; default false)
%
%   5-point Gauss-Legendre nodes on (t_e - T, t_e]: tau_q = t_e - T + x_q T, weights w_q
%   (x_q in (0,1), sum w_q = 1), Delta_q = t_e - tau_q;
%   C_c_i(tau_q) = C_c_i(t_e - T) exp([w x] x_q T),  g_q = C_n_c(tau_q) f_n;
%   with phi(tau) = exp([w x] Delta) (phi(t_e) - Gamma(w, Delta) D_F):
%     g_c = sum w_q g_q
%     H_phi = sum w_q [g_q x] exp([w x] Delta_q)
%     H_D   = -sum w_q [g_q x] exp([w x] Delta_q) Gamma(w, Delta_q)
%     H_K   = I,    H = [H_phi, H_D, H_K]  (3x9)
  if nargin < 6, alt = false; end
  w = w(:);
  f_n = [0; site.g_mps2; 0];
  r = sqrt(5 - 2*sqrt(10/7)) / 3; s = sqrt(5 + 2*sqrt(10/7)) / 3;
  xq = ([-s, -r, 0, r, s] + 1) / 2;                          % nodes on (0, 1)
  wq = [322 - 13*sqrt(70), 322 + 13*sqrt(70), 512, ...
        322 + 13*sqrt(70), 322 - 13*sqrt(70)] / 1800;        % weights, sum 1
  g_c = zeros(3, 1); Hphi = zeros(3); HD = zeros(3);
  for q = 1:5
    tau = t_e - T + xq(q) * T;
    Dq = (1 - xq(q)) * T;                                     % t_e - tau_q
    Cq = C_c_i_start * rexp(w * (xq(q) * T), alt);
    gq = Cq' * (pa_C_i_n(tau, site)' * f_n);
    [~, Gq] = pa_phi_gamma(w, Dq);
    Gx = pa_skew(gq) * rexp(w * Dq, alt);
    g_c  = g_c  + wq(q) * gq;
    Hphi = Hphi + wq(q) * Gx;
    HD   = HD   - wq(q) * (Gx * Gq);
  end
  H = [Hphi, HD, eye(3)];
end

function C = rexp(phi, alt)
  if alt, C = expm(pa_skew(phi)); else, C = pa_expso3(phi); end
end

%!function h = nonlinear_mean (x, C_c_i_start, w, t_e, T, site)
%!  % independent nonlinear model of the period-mean sample for the state x = [phi(t_e);
%!  % D_F; K_a0]: true frame C_p_i(t_e) = C_c_i(t_e) exp([phi x]); the platform turns at
%!  % w + D_F, so C_p_i(tau) = C_p_i(t_e) exp(-[(w + D_F) x] (t_e - tau)); mean over the
%!  % same 5 Gauss-Legendre nodes of f_p = C_i_p C_n_i f_n, plus K_a0.  expm throughout.
%!  xg = [-0.9061798459386640, -0.5384693101056831, 0, 0.5384693101056831, 0.9061798459386640];
%!  cg = [0.2369268850561891, 0.4786286704993665, 0.5688888888888889, 0.4786286704993665, 0.2369268850561891];
%!  C_e = C_c_i_start * expm (pa_skew (w * T));
%!  C_pe = C_e * expm (pa_skew (x(1:3)));
%!  h = x(7:9);
%!  for q = 1:5
%!    D = T/2 * (1 - xg(q)); tau = t_e - D;
%!    Cp = C_pe * expm (-pa_skew ((w + x(4:6)) * D));
%!    h = h + cg(q)/2 * (Cp' * (pa_C_i_n (tau, site)' * [0; site.g_mps2; 0]));
%!  end
%!shared site, C0, w, te, T
%! site = struct ("latitude_rad", 0.49, "longitude_rad", 1.97, ...
%!                "omega_ie_rad_per_s", 7.292115e-5, "g_mps2", 9.79);
%! C0 = pa_expso3 ([0.3; -1.2; 2.1]); w = [0.3; -0.5; 0.2]; te = 37.4; T = 0.1;
%!test
%! % H against central finite differences of the nonlinear period-mean measurement
%! [g_c, H] = pa_period_mean_meas (C0, w, te, T, site);
%! h0 = nonlinear_mean (zeros (9, 1), C0, w, te, T, site);
%! assert (g_c, h0, 1e-14);
%! Hn = zeros (3, 9); st = [1e-5 * ones(1, 3), 1e-4 * ones(1, 3), 1e-3 * ones(1, 3)];
%! for i = 1:9
%!   e = zeros (9, 1); e(i) = st(i);
%!   Hn(:, i) = (nonlinear_mean (e, C0, w, te, T, site) - nonlinear_mean (-e, C0, w, te, T, site)) / (2 * st(i));
%! end
%! err = max (abs (H - Hn), [], 1);
%! printf ("      [period_mean H vs finite differences: phi %.1e, D_F %.1e, K %.1e]\n", ...
%!         max (err(1:3)), max (err(4:6)), max (err(7:9)));
%! assert (err(1:3) < 1e-8 * site.g_mps2);
%! assert (err(4:6) < 1e-8 * site.g_mps2 * T);
%! assert (err(7:9) < 1e-10);
%! % the literal H = [[g_bar x], 0, I] is wrong by far more than the check resolves
%! assert (norm (H(:,1:3) - pa_skew (g_c)) > 1e-3 * site.g_mps2);
%! assert (norm (H(:,4:6)) > 0.3 * site.g_mps2 * T);
%!test
%! % zero rate: H_phi = mean [g x] over the period (earth rate only), H_D = -mean [g x] Delta
%! [g_c, H] = pa_period_mean_meas (C0, zeros (3, 1), te, T, site);
%! assert (H(:,1:3), pa_skew (g_c), 1e-15);
%! assert (H(:,4:6), -pa_skew (g_c) * T/2, 2e-6);   % g_q turns at earth rate: ~g Omega T^2/12
%! % Rodrigues and expm variants agree at round-off level
%! [g2, H2] = pa_period_mean_meas (C0, w, te, T, site, true);
%! [g1, H1] = pa_period_mean_meas (C0, w, te, T, site);
%! assert (g2, g1, 1e-14); assert (H2, H1, 1e-14);
