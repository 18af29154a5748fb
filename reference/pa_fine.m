function out = pa_fine(samples, site, timing, fs, sample_mode, C_c_i0, truth, opts)
% PA_FINE  Fine alignment: closed-loop error-state EKF, paper §3 Eq 16-21
%   (spec docs/algorithm.md §6).
%
%   out = pa_fine(samples, site, timing, fs, sample_mode, C_c_i0, truth, opts)
%
%   samples : struct t_s [K], w_cmd_rad_per_s [Kx3], f_p_mps2 [Kx3] (sample k at t_k = k T)
%   site    : struct latitude_rad, longitude_rad, omega_ie_rad_per_s, g_mps2
%   timing  : struct torque_period_s, filter_period_s, coarse_duration_s, total_duration_s
%   fs      : struct P0 [n x n] (attitude block already in c axes), sigma_g_rad_per_s,
%             q_drift, q_acc_bias (random-walk PSDs, scalar or 3-vector), R [3x3],
%             feedback_drift (logical), augment (optional: the augmented blocks, list of
%             {id, size, x0, sigma}, see pa_augment; absent or empty = the 9-state filter;
%             n = 9 + the sum of the sizes; a 9x9 P0 is extended by diag(sigma^2))
%   sample_mode : 'instantaneous' | 'period_mean'
%   C_c_i0  : computed frame at the start of the fine phase (coarse result C_c_i(T_c))
%   truth   : [] or struct fine_C_p_n [3x3xE], D_F_rad_per_s [3], K_a0_mps2 [3],
%             augmented [m] (optional; the true augmented states, state order)
%   opts    : feedback_sign (+1 spec; -1 = deliberately wrong, for the negative test)
%             phi_rate ('cmd+fb' default: w in Phi/Gamma is the rate the computed frame is
%                       propagated with, w_cmd + d_fb; 'cmd': w_cmd only, literal Eq 18)
%             alt_numerics (expm / inv: only to measure round-off-level agreement)
%
%   State X = [phi; D_F; K_a0], C_p_i = C_c_i exp([phi x]).
%   Per torque period k: C_c_i <- C_c_i exp([(w_cmd,k + d_fb) x] T); Phi_k, Gamma_k from
%   pa_phi_gamma; Qd_k = blkdiag(sigma_g^2 Gamma Gamma', q_D T I, q_K T I); composed
%   Phi <- Phi_k Phi, Qd <- Phi_k Qd Phi_k' + Qd_k.  Per filter epoch: P <- Phi P Phi' + Qd,
%   x <- Phi x; Z = f~ - g_c, g_c = C_n_c f_n, H = [[g_c x], 0, I] (Eq 19, consistent sign;
%   period_mean: g_c and H from pa_period_mean_meas, H_D nonzero);
%   Joseph update (pa_kf_update); closed loop (Eq 21, p-side form): C_c_i <- C_c_i exp([phi x]),
%   phi <- 0; with feedback_drift d_fb <- d_fb + D_F^, D_F^ <- 0.
%
%   Augmented filter (fs.augment non-empty, m extra states theta, random constants, no
%   process noise, x0 = their means, never reset):  phi' = -[w x] phi + D_F + b(t) theta.
%   Per torque period the phi rows gain B_k = int_0^T exp(-[w x](T-s)) b(s) ds
%   (pa_augment 'period': Gamma b(w_cmd) for the torquer blocks, 8-point Gauss-Legendre
%   over the specific force in c axes for the g-sensitive blocks); composed
%   A <- A_k A, G <- A_k G + Gamma_k, B <- A_k B + B_k; Phi = I except the phi rows
%   [A, G, 0, B]; Qd = the 9-state Qd in the top-left 9x9.  H = [[g_c x], 0, I, H_a],
%   H_a from pa_augment 'meas' (accelerometer blocks).  Instantaneous samples only.
%   With no augmented block the computation is exactly the 9-state one (same operations).
%
%   out.t [E], out.C_c_n [3x3xE] (after the feedback at the epoch), out.x [Ex9] (phi^ before
%   reset, total D_F^ = d_fb + D_F^, K_a0^), out.sigma [Ex9] (sqrt diag P after update),
%   out.abg [Ex3] (alpha beta gamma of C_c_n vs truth, NaN without truth),
%   out.sigma_abg [Ex3] (sqrt diag C_c_n P_phiphi C_n_c), out.state_err [Ex6]
%   (D_F,true - D_F^ total, K_a0,true - K_a0^), out.x_aug [Exm] (theta^ after the update),
%   out.sigma_aug [Exm] (sqrt diag P(10:end,10:end)), out.aug_err [Exm] (truth.augmented -
%   theta^; NaN without truth), out.P, out.C_c_i (final), out.blocks (pa_augment layout).
  if nargin < 7, truth = []; end
  if nargin < 8, opts = struct(); end
  fb_sign  = getopt(opts, 'feedback_sign', 1);
  phi_rate = getopt(opts, 'phi_rate', 'cmd+fb');
  alt      = getopt(opts, 'alt_numerics', false);
  kfopts   = struct('alt_numerics', alt);

  T  = timing.torque_period_s;
  Tf = timing.filter_period_s;
  Tc = timing.coarse_duration_s;
  nper = round(Tf / T);
  k0 = round(Tc / T);
  E  = round((timing.total_duration_s - Tc) / Tf);
  assert(abs(nper*T - Tf) < 1e-9 && abs(k0*T - Tc) < 1e-9, ...
         'pa_fine: filter period and coarse duration must be multiples of T');
  t = samples.t_s(:);
  assert(numel(t) >= k0 + E*nper && ...
         all(abs(t(k0+1:k0+E*nper) - (k0+1:k0+E*nper)'*T) < 1e-9), ...
         'pa_fine: sample times must be t_k = k T');
  w_cmd = samples.w_cmd_rad_per_s;
  f_p   = samples.f_p_mps2;
  f_n   = [0; site.g_mps2; 0];
  mid   = strcmp(sample_mode, 'period_mean');
  q_D = fs.q_drift(:) .* ones(3, 1);
  q_K = fs.q_acc_bias(:) .* ones(3, 1);
  sg2 = fs.sigma_g_rad_per_s^2;
  R = fs.R;
  if isfield(fs, 'augment'), blk = pa_augment('layout', fs.augment);
  else, blk = pa_augment('layout', []); end
  m = 0; if ~isempty(blk), m = blk(end).idx(end); end
  aug = m > 0;
  if aug && mid
    error('pa_fine: the augmented filter needs instantaneous samples');
  end
  C_c_i = C_c_i0;
  P = fs.P0;
  if aug && isequal(size(P), [9 9])
    P = blkdiag(P, diag(vertcat(blk.sigma).^2));
  end
  assert(isequal(size(P), [9+m, 9+m]), 'pa_fine: P0 is %dx%d, the state has %d', ...
         size(P, 1), size(P, 2), 9 + m);
  if aug
    x = [zeros(9, 1); vertcat(blk.x0)];
  else
    x = zeros(9, 1);
  end
  has_aug_truth = ~isempty(truth) && isfield(truth, 'augmented') && numel(truth.augmented) == m;
  d_fb = zeros(3, 1);
  out.t = zeros(E, 1);
  out.C_c_n = zeros(3, 3, E);
  out.x = zeros(E, 9);
  out.sigma = zeros(E, 9);
  out.abg = nan(E, 3);
  out.sigma_abg = zeros(E, 3);
  out.state_err = nan(E, 6);
  out.x_aug = zeros(E, m);
  out.sigma_aug = zeros(E, m);
  out.aug_err = nan(E, m);
  for j = 1:E
    % ---- propagate over the nper torque periods of this filter period ----
    Phi = eye(9); Qd = zeros(9);
    if aug, B = zeros(3, m); end
    for k = k0 + (j-1)*nper + (1:nper)
      w_c = w_cmd(k,:)' + d_fb;
      C_start = C_c_i;                       % C_c_i(t_k - T), for period_mean
      C_c_i = C_c_i * rexp(w_c * T, alt);
      if strcmp(phi_rate, 'cmd'), w_phi = w_cmd(k,:)'; else, w_phi = w_c; end
      if alt
        F = zeros(9); F(1:3,1:3) = -pa_skew(w_phi); F(1:3,4:6) = eye(3);
        Phi_k = expm(F * T); G = Phi_k(1:3, 4:6);
      else
        [Phi_k, G] = pa_phi_gamma(w_phi, T);
      end
      Qd_k = zeros(9);
      Qd_k(1:3,1:3) = sg2 * (G * G');
      Qd_k(4:6,4:6) = diag(q_D * T);
      Qd_k(7:9,7:9) = diag(q_K * T);
      if aug
        % phi <- theta block of this period (C_start = C_c_i(t_k - T), before this
        % period's propagation), then B <- A_k B + B_k
        B_k = pa_augment('period', blk, C_start, w_c, w_phi, w_cmd(k,:)', (k-1)*T, T, ...
                         site, G, alt);
        B = Phi_k(1:3,1:3) * B + B_k;
      end
      Phi = Phi_k * Phi;
      Qd = Phi_k * Qd * Phi_k' + Qd_k;
    end
    if aug
      Phi_a = eye(9 + m);
      Phi_a(1:9,1:9) = Phi;               % phi rows [A, G, 0]; D_F, K_a0 rows identity
      Phi_a(1:3,10:end) = B;
      Qd_a = zeros(9 + m);
      Qd_a(1:9,1:9) = Qd;
      P = Phi_a * P * Phi_a' + Qd_a;
      x = Phi_a * x;
    else
      P = Phi * P * Phi' + Qd;
      x = Phi * x;
    end
    tk = k * T;

    % ---- measurement (Eq 19, consistent form) ----
    if mid
      % period_mean over the last torque period (t_k - T, t_k] with its rate w_c:
      % 5-point Gauss-Legendre mean of g_c, H_phi and H_D with the within-period
      % rotation of phi and the drift (spec §6; pa_period_mean_meas)
      [g_c, H] = pa_period_mean_meas(C_start, w_c, tk, T, site, alt);
    else
      g_c = C_c_i' * (pa_C_i_n(tk, site)' * f_n);
      H = [pa_skew(g_c), zeros(3), eye(3)];
      if aug, H = [H, pa_augment('meas', blk, g_c)]; end
    end
    Z = f_p(k,:)' - g_c;
    [x, P] = pa_kf_update(x, P, Z, H, R, kfopts);

    % ---- record, then closed-loop feedback (Eq 21, consistent p-side form) ----
    out.t(j) = tk;
    out.x(j,:) = [x(1:3); x(4:6) + d_fb; x(7:9)]';
    sd = sqrt(diag(P));
    out.sigma(j,:) = sd(1:9)';
    if aug
      out.x_aug(j,:) = x(10:end)';
      out.sigma_aug(j,:) = sd(10:end)';
    end
    C_c_i = C_c_i * rexp(fb_sign * x(1:3), alt);
    x(1:3) = 0;
    if fs.feedback_drift
      d_fb = d_fb + x(4:6);
      x(4:6) = 0;
    end
    C_c_n = pa_C_i_n(tk, site) * C_c_i;
    out.C_c_n(:,:,j) = C_c_n;
    out.sigma_abg(j,:) = sqrt(diag(C_c_n * P(1:3,1:3) * C_c_n'))';
    if ~isempty(truth)
      out.abg(j,:) = pa_abg(C_c_n, truth.fine_C_p_n(:,:,j));
      out.state_err(j,:) = [truth.D_F_rad_per_s(:) - out.x(j,4:6)'; ...
                            truth.K_a0_mps2(:) - out.x(j,7:9)']';
      if has_aug_truth
        out.aug_err(j,:) = truth.augmented(:)' - out.x_aug(j,:);
      end
    end
  end
  out.P = P;
  out.C_c_i = C_c_i;
  out.d_fb = d_fb;
  out.blocks = blk;
end

function v = getopt(s, name, default)
  if isfield(s, name), v = s.(name); else, v = default; end
end

function C = rexp(phi, alt)
  if alt, C = expm(pa_skew(phi)); else, C = pa_expso3(phi); end
end

%!shared tr0
%! tr0 = pa_make_synthetic (struct ("seed", 4, "total_s", 70, "fill_cpp", false));
%!test
%! % closed loop with the spec's feedback sign: error shrinks to the arcsec level;
%! % with the opposite sign it grows (docs/conventions.md, Eq 21)
%! tr = tr0;
%! co = pa_coarse (tr.samples, tr.site, tr.timing, tr.coarse_settings, ...
%!                 tr.accelerometer.sample, tr.truth.coarse_C_p_n);
%! ok = pa_fine (tr.samples, tr.site, tr.timing, tr.fine_settings, ...
%!               tr.accelerometer.sample, co.C_c_i, tr.truth);
%! bad = pa_fine (tr.samples, tr.site, tr.timing, tr.fine_settings, ...
%!                tr.accelerometer.sample, co.C_c_i, tr.truth, struct ("feedback_sign", -1));
%! e0 = norm (pa_abg (co.C_p_n, tr.truth.fine_C_p_n(:,:,1)));
%! e_ok = abs (ok.abg(end,:)) * 180/pi*3600;
%! e_bad = norm (bad.abg(end,:));
%! assert (all (e_ok([1 3]) < 1));          % level < 1 arcsec
%! assert (e_ok(2) < 60);                    % azimuth improves on the coarse value
%! assert (norm (ok.abg(end,:)) < 0.5 * e0);
%! assert (e_bad > 10 * e0);
%!test
%! % synthetic truth (bias, drift, 0.1 ug noise): the filter is consistent at the end;
%! % accelerometer bias is estimated; state errors within 3 sigma at the end
%! tr = tr0;
%! co = pa_coarse (tr.samples, tr.site, tr.timing, tr.coarse_settings, ...
%!                 tr.accelerometer.sample, tr.truth.coarse_C_p_n);
%! o = pa_fine (tr.samples, tr.site, tr.timing, tr.fine_settings, ...
%!              tr.accelerometer.sample, co.C_c_i, tr.truth);
%! assert (all (abs (o.state_err(end, 4:6)) < 3 * o.sigma(end, 7:9)));
%! assert (all (abs (o.abg(end, :)) < 3 * o.sigma_abg(end, :)));
%! assert (size (o.x), [60, 9]);
%!test
%! % drift feedback: same filter, total drift estimate reported; errors stay consistent
%! tr = tr0; tr.fine_settings.feedback_drift = true;
%! co = pa_coarse (tr.samples, tr.site, tr.timing, tr.coarse_settings, ...
%!                 tr.accelerometer.sample, tr.truth.coarse_C_p_n);
%! a = pa_fine (tr.samples, tr.site, tr.timing, tr.fine_settings, "instantaneous", co.C_c_i, tr.truth);
%! tr.fine_settings.feedback_drift = false;
%! b = pa_fine (tr.samples, tr.site, tr.timing, tr.fine_settings, "instantaneous", co.C_c_i, tr.truth);
%! % first epoch: nothing fed back yet, identical
%! assert (a.x(1,:), b.x(1,:), 1e-20);
%! % both converge to similar attitudes (the two closed loops are equivalent to first order)
%! assert (norm (pa_abg (a.C_c_n(:,:,end), b.C_c_n(:,:,end))) < 1e-7);
%! assert (norm (a.d_fb) > 0);
%!test
%! % one update by hand at the first epoch (instantaneous): Z, H, Phi, Qd composition
%! tr = tr0; T = 0.1;
%! co = pa_coarse (tr.samples, tr.site, tr.timing, tr.coarse_settings, "instantaneous");
%! o = pa_fine (tr.samples, tr.site, tr.timing, tr.fine_settings, "instantaneous", co.C_c_i, []);
%! C = co.C_c_i; Phi = eye (9); Qd = zeros (9); k0 = 100;
%! for k = k0 + (1:10)
%!   w = tr.samples.w_cmd_rad_per_s(k,:)';
%!   C = C * expm (pa_skew (w*T));
%!   F = zeros (9); F(1:3,1:3) = -pa_skew (w); F(1:3,4:6) = eye (3); Pk = expm (F*T);
%!   Q = zeros (9); Q(1:3,1:3) = tr.fine_settings.sigma_g_rad_per_s^2 * Pk(1:3,4:6)*Pk(1:3,4:6)';
%!   Phi = Pk*Phi; Qd = Pk*Qd*Pk' + Q;
%! end
%! P = Phi*tr.fine_settings.P0*Phi' + Qd;
%! g_c = C' * pa_C_i_n (11, tr.site)' * [0; tr.site.g_mps2; 0];
%! H = [pa_skew(g_c), zeros(3), eye(3)];
%! K = P*H' * inv (H*P*H' + tr.fine_settings.R);
%! x = K * (tr.samples.f_p_mps2(110,:)' - g_c);
%! % Z = f~ - g_c cancels ~9.8 m/s^2: its rounding (~2e-15 m/s^2) bounds the agreement
%! assert (o.x(1,1:3)', x(1:3), 1e-15);
%! assert (o.x(1,4:6)', x(4:6), 1e-20);
%! assert (o.x(1,7:9)', x(7:9), 1e-14);
%! assert (norm (x(1:3)) > 1e-6);
%! Pp = (eye (9) - K*H) * P;
%! assert (o.sigma(1,:)', sqrt (diag (Pp)), 1e-9 * max (sqrt (diag (Pp))));
%! assert (o.C_c_n(:,:,1), pa_C_i_n (11, tr.site) * C * expm (pa_skew (x(1:3))), 1e-14);
%!test
%! % period_mean sampling (spec §6: H_phi, H_D with the within-period rotation): with
%! % period-mean truth samples the filter stays consistent (errors within 3 sigma)
%! tr = pa_make_synthetic (struct ("seed", 5, "total_s", 70, "fill_cpp", false, ...
%!                                 "sample", "period_mean"));
%! co = pa_coarse (tr.samples, tr.site, tr.timing, tr.coarse_settings, "period_mean", ...
%!                 tr.truth.coarse_C_p_n);
%! o = pa_fine (tr.samples, tr.site, tr.timing, tr.fine_settings, "period_mean", co.C_c_i, tr.truth);
%! assert (all (abs (o.state_err(end, 4:6)) < 3 * o.sigma(end, 7:9)));
%! assert (all (abs (o.abg(end, :)) < 3 * o.sigma_abg(end, :)));
%! assert (all (abs (o.abg(end, [1 3])) * 180/pi*3600 < 1));
%!test
%! % augmented filter, first epoch by hand (torquer and accelerometer blocks, nonzero x0):
%! % Phi over each torque period = expm of the continuous augmented system matrix, H with
%! % the accelerometer columns; the phi <- theta block and the x0 propagation included
%! tr = tr0; T = 0.1; k0 = 100;
%! aug = struct ("id", {"torquer_scale_factor", "acc_misalignment", "torquer_misalignment", "acc_scale_factor"}, ...
%!               "size", {3, 6, 6, 3});
%! for i = 1:4, aug(i).x0 = 1e-5 * (1:aug(i).size)'; aug(i).sigma = 2e-5 * ones (aug(i).size, 1); end
%! fs = tr.fine_settings; fs.augment = aug;                 % 9x9 P0: extended by sigma^2
%! co = pa_coarse (tr.samples, tr.site, tr.timing, tr.coarse_settings, "instantaneous");
%! o = pa_fine (tr.samples, tr.site, tr.timing, fs, "instantaneous", co.C_c_i, []);
%! blk = pa_augment ("layout", aug); n = 9 + 18;
%! C = co.C_c_i; Phi = eye (n); Qd = zeros (n);
%! for k = k0 + (1:10)
%!   w = tr.samples.w_cmd_rad_per_s(k,:)';
%!   C = C * expm (pa_skew (w*T));
%!   F = zeros (n); F(1:3,1:3) = -pa_skew (w); F(1:3,4:6) = eye (3);
%!   F(1:3,10:end) = pa_augment ("rate", blk, w, []);
%!   Pk = expm (F*T);
%!   Q = zeros (n); Q(1:3,1:3) = fs.sigma_g_rad_per_s^2 * Pk(1:3,4:6)*Pk(1:3,4:6)';
%!   Phi = Pk*Phi; Qd = Pk*Qd*Pk' + Q;
%! end
%! P0 = blkdiag (fs.P0, diag (vertcat (aug.sigma).^2));
%! x0 = [zeros(9,1); vertcat(aug.x0)];
%! P = Phi*P0*Phi' + Qd; xp = Phi*x0;
%! g_c = C' * pa_C_i_n (11, tr.site)' * [0; tr.site.g_mps2; 0];
%! M = @(v) [v(2) v(3) 0 0 0 0; 0 0 v(1) v(3) 0 0; 0 0 0 0 v(1) v(2)];
%! H = [pa_skew(g_c), zeros(3), eye(3), zeros(3), M(g_c), zeros(3,6), diag(g_c)];
%! K = P*H' * inv (H*P*H' + fs.R);
%! x = xp + K * (tr.samples.f_p_mps2(110,:)' - g_c - H*xp);
%! Pp = (eye (n) - K*H) * P;
%! assert (o.x(1,1:3)', x(1:3), 1e-15);
%! assert (o.x(1,7:9)', x(7:9), 1e-14);
%! assert (o.x_aug(1,:)', x(10:end), 1e-16);          % 5e-12 of the prior sigma
%! assert (norm (xp(1:3)) > 1e-6);                          % x0 reaches phi through B
%! assert (o.sigma_aug(1,:)', sqrt (diag (Pp(10:end,10:end))), 1e-9 * max (sqrt (diag (Pp))));
%! assert (o.sigma(1,:)', sqrt (diag (Pp(1:9,1:9))), 1e-9 * max (sqrt (diag (Pp))));
%! assert (size (o.x_aug), [60 18]); assert (all (isnan (o.aug_err(:))));
%!test
%! % augmented blocks with zero prior sigma: the filter equals the 9-state filter to rounding
%! tr = tr0;
%! co = pa_coarse (tr.samples, tr.site, tr.timing, tr.coarse_settings, "instantaneous");
%! a = pa_fine (tr.samples, tr.site, tr.timing, tr.fine_settings, "instantaneous", co.C_c_i, tr.truth);
%! aug = struct ("id", {"g_sensitive_drift", "acc_asymmetry", "torquer_scale_factor"}, "size", {9, 3, 3});
%! for i = 1:3, aug(i).x0 = zeros (aug(i).size, 1); aug(i).sigma = zeros (aug(i).size, 1); end
%! fs = tr.fine_settings; fs.augment = aug;
%! b = pa_fine (tr.samples, tr.site, tr.timing, fs, "instantaneous", co.C_c_i, tr.truth);
%! assert (b.x_aug, zeros (60, 15)); assert (b.sigma_aug, zeros (60, 15));
%! assert (b.sigma, a.sigma, 1e-12 * max (a.sigma(:)));
%! assert (max (abs (b.x - a.x) ./ a.sigma) < 1e-8);
%! assert (norm (pa_abg (a.C_c_n(:,:,end), b.C_c_n(:,:,end))) < 1e-14);
%!test
%! % (c) synthetic augmented run (every block, the case's sigmas, truth by the full sensor
%! % model): the 48-state filter stays consistent; several sensor errors are learned; the
%! % 9-state filter on the same samples is not consistent
%! % (level P0 25": the accelerometer misalignment adds ~5" to the coarse level error;
%! % measured over seeds 1-16: NEES of D_F, K_a0 and the 39 blocks 47.7 on average, 45 dof)
%! tr = pa_make_synthetic (struct ("seed", 3, "total_s", 70, "fill_cpp", false, "augment", "all", ...
%!                                 "sigma0_arcsec", [25 100 25]));
%! assert (size (tr.fine_settings.P0), [48 48]); assert (numel (tr.truth.augmented), 39);
%! co = pa_coarse (tr.samples, tr.site, tr.timing, tr.coarse_settings, "instantaneous", tr.truth.coarse_C_p_n);
%! o = pa_fine (tr.samples, tr.site, tr.timing, tr.fine_settings, "instantaneous", co.C_c_i, tr.truth);
%! ne = o.aug_err(end,:) ./ o.sigma_aug(end,:);
%! assert (all (abs (ne) < 4));
%! nees = sum (ne.^2) + sum ((o.state_err(end,:) ./ o.sigma(end,4:9)).^2);
%! assert (nees > 20 && nees < 80);                 % chi2, 45 dof: 99.9% in [19.4, 82.7]
%! assert (all (abs (o.abg(end,:)) < 3.5 * o.sigma_abg(end,:)));
%! assert (sum (o.sigma_aug(end,:) < 0.75 * vertcat (o.blocks.sigma)') >= 10);
%! fs9 = rmfield (tr.fine_settings, "augment"); fs9.P0 = fs9.P0(1:9,1:9);
%! o9 = pa_fine (tr.samples, tr.site, tr.timing, fs9, "instantaneous", co.C_c_i, tr.truth);
%! assert (max (abs (o9.state_err(end,4:6) ./ o9.sigma(end,7:9))) > 10);
