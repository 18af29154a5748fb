function out = pa_coarse(samples, site, timing, cs, sample_mode, truth_hist_C_p_n, opts)
% PA_COARSE  Analytic coarse alignment, paper §2 Eq 5-15 (spec docs/algorithm.md §5).
%
%   out = pa_coarse(samples, site, timing, cs, sample_mode, truth_hist_C_p_n, opts)
%
%   samples : struct t_s [K], w_cmd_rad_per_s [Kx3], f_p_mps2 [Kx3] (sample k at t_k = k T)
%   site    : struct latitude_rad, longitude_rad, omega_ie_rad_per_s, g_mps2
%   timing  : struct torque_period_s, coarse_duration_s
%   cs      : struct solver ('paper'|'triad'|'optimal'), epoch_a_s, epoch_b_s, stride,
%             min_separation_rad, history_t_s [J]
%   sample_mode : 'instantaneous' (default) | 'period_mean' (z, r at the period mid-point)
%   truth_hist_C_p_n : 3x3xJ truth C_p_n at history_t_s, or [] (history errors then NaN)
%   opts.alt_numerics : use expm / inv instead of Rodrigues / mrdivide (only to measure
%                       round-off-level agreement between implementations)
%   opts.gn_steps     : Gauss-Newton polish steps after the 'optimal' SVD (default 2 = the
%                       spec; 0 exists only so the tests can show the SVD alone is worse).
%                       The plain SVD of B = sum r z' is ill-conditioned for a short window:
%                       B's second singular value is ~ K sep^2/12 (sep = angle swept by r),
%                       so its rounding error is ~ 12 eps/sep^2 rad (~1e-9 rad for a 10 s
%                       window); the polished optimum is accurate to ~ eps/sep.
%   'optimal' sample set: window samples 1, 1+stride, 1+2 stride, ... plus the last sample
%   of the window (or of the history window up to t_j) if the stride skips it (spec §5).
%
%   out.C_ip0_i  (Eq 14-15 solved with the named solver; C_ip0_i z ~ r)
%   out.C_c_i    = C_ip0_i C_p_ip0(T_c)       (computed frame handed to the fine phase)
%   out.C_p_n    = C_i_n(T_c) C_ip0_i C_p_ip0(T_c)
%   out.history_C_p_n (3x3xJ), out.history_abg (Jx3, rad; NaN where degenerate)
%
%   Eq 6-7: C_p_ip0(t_k) = C_p_ip0(t_{k-1}) exp([w_cmd,k x] T), integrated from commands.
%   Eq 13:  z_k = C_p_ip0(t_k) f~_k,  r_k = C_n_i(t_k) f_n,  f_n = [0 g 0]'.
%   Eq 15 is implemented in the consistent order C = N M^-1 (paper prints M N^-1).
%   Degenerate geometry (reference directions closer than min_separation_rad) raises
%   error 'pa_coarse:degenerate'.
  if nargin < 5 || isempty(sample_mode), sample_mode = 'instantaneous'; end
  if nargin < 6, truth_hist_C_p_n = []; end
  if nargin < 7, opts = struct(); end
  alt = isfield(opts, 'alt_numerics') && opts.alt_numerics;
  T  = timing.torque_period_s;
  Tc = timing.coarse_duration_s;
  Kc = round(Tc / T);
  t  = samples.t_s(:);
  assert(numel(t) >= Kc && all(abs(t(1:Kc) - (1:Kc)'*T) < 1e-9), ...
         'pa_coarse: sample times must be t_k = k T');
  w_cmd = samples.w_cmd_rad_per_s;
  f_p   = samples.f_p_mps2;
  f_n   = [0; site.g_mps2; 0];
  mid   = strcmp(sample_mode, 'period_mean');

  % --- Eq 6-7: computer's C_p_ip0 from commands; z_k and r_k (Eq 13) ---
  C_p_ip0 = zeros(3, 3, Kc + 1);         % index k+1 <-> t_k, t_0 = 0
  C_p_ip0(:,:,1) = eye(3);
  z = zeros(3, Kc); r = zeros(3, Kc);
  for k = 1:Kc
    C_prev = C_p_ip0(:,:,k);
    C_p_ip0(:,:,k+1) = C_prev * rexp(w_cmd(k,:)' * T, alt);
    if mid
      tk = t(k) - T/2;
      C_z = C_prev * rexp(w_cmd(k,:)' * (T/2), alt);
    else
      tk = t(k);
      C_z = C_p_ip0(:,:,k+1);
    end
    z(:,k) = C_z * f_p(k,:)';
    r(:,k) = pa_C_i_n(tk, site)' * f_n;
  end

  % --- solve at the window end ---
  ia = sample_index(cs.epoch_a_s, T, Kc);
  ib = sample_index(cs.epoch_b_s, T, Kc);
  gn = 2;
  if isfield(opts, 'gn_steps'), gn = opts.gn_steps; end
  C_ip0_i = solve(cs.solver, z, r, ia, ib, opt_idx(Kc, cs.stride), cs.min_separation_rad, alt, gn);
  out.C_ip0_i = C_ip0_i;
  out.C_c_i   = C_ip0_i * C_p_ip0(:,:,Kc+1);
  out.C_p_n   = pa_C_i_n(Kc*T, site) * out.C_c_i;
  out.C_p_ip0_end = C_p_ip0(:,:,Kc+1);

  % --- coarse history: same solver on the samples up to t_j ---
  th = cs.history_t_s(:);
  J = numel(th);
  out.history_t_s = th;
  out.history_C_p_n = nan(3, 3, J);
  out.history_abg = nan(J, 3);
  for j = 1:J
    kj = sample_index(th(j), T, Kc);
    try
      Cj = solve(cs.solver, z, r, ia, kj, opt_idx(kj, cs.stride), cs.min_separation_rad, alt, gn);
    catch err
      if strcmp(err.identifier, 'pa_coarse:degenerate')
        continue;
      end
      rethrow(err);
    end
    out.history_C_p_n(:,:,j) = pa_C_i_n(kj*T, site) * Cj * C_p_ip0(:,:,kj+1);
    if ~isempty(truth_hist_C_p_n)
      out.history_abg(j,:) = pa_abg(out.history_C_p_n(:,:,j), truth_hist_C_p_n(:,:,j));
    end
  end
end

function idx = opt_idx(K, stride)
  % samples 1, 1+stride, ... plus the last sample K if the stride skips it (spec §5)
  idx = 1:stride:K;
  if idx(end) ~= K, idx(end+1) = K; end
end

function k = sample_index(ts, T, Kmax)
  k = round(ts / T);
  if abs(ts - k*T) > 1e-9 || k < 1 || k > Kmax
    error('pa_coarse:epoch', 'pa_coarse: epoch %.12g s is not a sample time in the window', ts);
  end
end

function C = rexp(phi, alt)
  if alt, C = expm(pa_skew(phi)); else, C = pa_expso3(phi); end
end

function check_sep(ra, rb, minsep, what)
  sep = atan2(norm(cross(ra, rb)), ra' * rb);
  if ~(sep >= minsep)
    error('pa_coarse:degenerate', ...
          ['pa_coarse: degenerate geometry (%s): angle between reference gravity ' ...
           'directions %.3g rad < min_separation %.3g rad (|latitude| = 90 deg or ' ...
           'window too short)'], what, sep, minsep);
  end
end

function C = solve(solver, z, r, ia, ib, idx, minsep, alt, gn)
  switch solver
    case 'paper'
      % Eq 14-15, consistent order C = N M^-1, then nearest rotation U V'
      check_sep(r(:,ia), r(:,ib), minsep, 'paper');
      M = [z(:,ia), z(:,ib), cross(z(:,ia), z(:,ib))];
      N = [r(:,ia), r(:,ib), cross(r(:,ia), r(:,ib))];
      if alt, C = N * inv(M); else, C = N / M; end
      [U, ~, V] = svd(C);
      if det(U * V') < 0
        U(:,3) = -U(:,3);
      end
      C = U * V';
    case 'triad'
      check_sep(r(:,ia), r(:,ib), minsep, 'triad');
      Tm = triad_frame(z(:,ia), z(:,ib));
      Sm = triad_frame(r(:,ia), r(:,ib));
      C = Sm * Tm';
    case 'optimal'
      % Wahba by SVD, unit vectors, equal weights
      check_sep(r(:,idx(1)), r(:,idx(end)), minsep, 'optimal');
      zu = z(:,idx) ./ sqrt(sum(z(:,idx).^2, 1));
      ru = r(:,idx) ./ sqrt(sum(r(:,idx).^2, 1));
      B = ru * zu';
      [U, ~, V] = svd(B);
      C = U * diag([1, 1, det(U) * det(V)]) * V';
      % spec: always two Gauss-Newton steps on sum |r^_k - exp([d x]) C z^_k|^2:
      % y_k = C z^_k, res_k = r^_k - y_k, J_k = -[y_k x];
      % (sum J'J) d = sum J' res, i.e. (K I - sum y y') d = sum y x res (|y| = 1);
      % C <- exp([d x]) C
      for it = 1:gn
        y = C * zu; e = ru - y;
        A = sum(y(:).^2) * eye(3) - y * y';
        d = A \ sum(cross(y, e, 1), 2);
        C = rexp(d, alt) * C;
      end
    otherwise
      error('pa_coarse:solver', 'pa_coarse: unknown solver "%s"', solver);
  end
end

function F = triad_frame(a, b)
  t1 = a / norm(a);
  t2 = cross(a, b); t2 = t2 / norm(t2);
  t3 = cross(t1, t2);
  F = [t1, t2, t3];
end

%!function [samples, site, timing, cs, C_ip0_i_true] = synth_case(seed, lat, Tc, T)
%!  % noise-free samples from a random all-attitude C_ip0_i and piecewise constant commands
%!  randn ("state", seed); rand ("state", seed);
%!  site = struct ("latitude_rad", lat, "longitude_rad", 1.97, ...
%!                 "omega_ie_rad_per_s", 7.292115e-5, "g_mps2", 9.79);
%!  K = round (Tc/T);
%!  timing = struct ("torque_period_s", T, "coarse_duration_s", Tc);
%!  ax = randn (3, 1); C_ip0_i_true = pa_expso3 (pi * rand () * ax / norm (ax));
%!  w = repmat (randn (1, 3) * 0.01/T, K, 1); w(K/2+1:end, :) = -0.5*w(K/2+1:end, :);
%!  C = eye (3); f = zeros (K, 3);
%!  for k = 1:K
%!    C = C * expm (pa_skew (w(k,:) * T));
%!    f(k,:) = (C' * C_ip0_i_true' * pa_C_i_n (k*T, site)' * [0; 9.79; 0])';
%!  end
%!  samples = struct ("t_s", (1:K)' * T, "w_cmd_rad_per_s", w, "f_p_mps2", f);
%!  cs = struct ("solver", "paper", "epoch_a_s", T, "epoch_b_s", Tc, "stride", 1, ...
%!               "min_separation_rad", 1e-6, "history_t_s", [T; Tc/2; Tc]);
%!test
%! % noise-free, well-conditioned geometry (1 h window, sep ~ 0.2 rad): all three solvers
%! % recover a random all-attitude C_ip0_i to 1e-12 rad
%! for seed = 1:4
%!   [samples, site, timing, cs, Ct] = synth_case (seed, (seed - 2.5) * 0.5, 3600, 10);
%!   for s = {"paper", "triad", "optimal"}
%!     cs.solver = s{1};
%!     out = pa_coarse (samples, site, timing, cs);
%!     assert (norm (pa_logso3 (out.C_ip0_i * Ct')) < 1e-12);
%!   end
%! end
%!test
%! % noise-free 10 s window (sep ~ 6e-4 rad): paper/triad/refined optimal are limited by
%! % eps/sep ~ 4e-13 (times the rounding accumulated in the 100-step C_p_ip0 products);
%! % the plain Wahba SVD by ~12 eps/sep^2 ~ 7e-9 rad (see header)
%! for seed = 1:4
%!   [samples, site, timing, cs, Ct] = synth_case (seed, (seed - 2.5) * 0.5, 10, 0.1);
%!   for s = {"paper", "triad"}
%!     cs.solver = s{1};
%!     out = pa_coarse (samples, site, timing, cs);
%!     assert (norm (pa_logso3 (out.C_ip0_i * Ct')) < 2e-11);
%!   end
%!   cs.solver = "optimal";
%!   out = pa_coarse (samples, site, timing, cs, [], [], struct ("gn_steps", 0));
%!   e_svd = norm (pa_logso3 (out.C_ip0_i * Ct'));
%!   assert (e_svd < 5e-8);
%!   out = pa_coarse (samples, site, timing, cs);          % spec: SVD + 2 Gauss-Newton steps
%!   assert (norm (pa_logso3 (out.C_ip0_i * Ct')) < 2e-11);
%! end
%!test
%! % result at window end, handed-over frame, and history (first epoch degenerate -> NaN)
%! [samples, site, timing, cs, Ct] = synth_case (7, 0.5, 3600, 10);
%! K = 360; C = eye (3);
%! for k = 1:K, C = C * expm (pa_skew (samples.w_cmd_rad_per_s(k,:) * 10)); end
%! C_p_n_true = pa_C_i_n (3600, site) * Ct * C;
%! hist_true = cat (3, eye (3), eye (3), C_p_n_true);
%! for s = {"paper", "triad", "optimal"}
%!   cs.solver = s{1};
%!   out = pa_coarse (samples, site, timing, cs, "instantaneous", hist_true);
%!   assert (norm (pa_abg (out.C_p_n, C_p_n_true)) < 1e-12);
%!   assert (out.C_c_i, Ct * C, 1e-12);
%!   assert (norm (out.history_abg(3,:)) < 1e-12);
%!   assert (norm (out.history_abg(2,:)) > 1e-3);   % compared with a wrong (identity) truth
%!   if ! strcmp (s{1}, "optimal")
%!     assert (all (isnan (out.history_abg(1,:))));   % epochs a == b
%!   end
%! end
%!test
%! % degenerate geometry raises a named error: latitude 90 deg, and a too-short window
%! [samples, site, timing, cs] = synth_case (2, pi/2, 10, 0.1);
%! for s = {"paper", "triad", "optimal"}
%!   cs.solver = s{1};
%!   try
%!     pa_coarse (samples, site, timing, cs); ok = false;
%!   catch err
%!     ok = strcmp (err.identifier, "pa_coarse:degenerate");
%!   end
%!   assert (ok);
%! end
%! [samples, site, timing, cs] = synth_case (2, 0.4, 10, 0.1);
%! cs.min_separation_rad = 1e-3;    % 10 s sweeps ~6.7e-4 rad
%! try, pa_coarse (samples, site, timing, cs); ok = false;
%! catch err, ok = strcmp (err.identifier, "pa_coarse:degenerate"); end
%! assert (ok);
%!test
%! % TRIAD on a still platform with a constant accelerometer bias b (p axes):
%! % level error alpha = -b_E/g, gamma = +b_N/g (b_N, b_E: bias in n axes)
%! site = struct ("latitude_rad", 0.49, "longitude_rad", 1.97, ...
%!                "omega_ie_rad_per_s", 7.292115e-5, "g_mps2", 9.79);
%! T = 0.1; K = 100; timing = struct ("torque_period_s", T, "coarse_duration_s", K*T);
%! C_p_n0 = pa_expso3 ([0; 1.1; 0]) * pa_expso3 ([0; 0; 0.05]) * pa_expso3 ([-0.07; 0; 0]);
%! b_p = [3e-4; -2e-4; 4e-4];
%! f = zeros (K, 3); Ctrue = zeros (3, 3, K);
%! for k = 1:K
%!   Ctrue(:,:,k) = pa_C_i_n (k*T, site) * pa_C_i_n (0, site)' * C_p_n0;
%!   f(k,:) = (Ctrue(:,:,k)' * [0; 9.79; 0] + b_p)';
%! end
%! samples = struct ("t_s", (1:K)' * T, "w_cmd_rad_per_s", zeros (K, 3), "f_p_mps2", f);
%! cs = struct ("solver", "triad", "epoch_a_s", T, "epoch_b_s", K*T, "stride", 1, ...
%!              "min_separation_rad", 1e-6, "history_t_s", []);
%! out = pa_coarse (samples, site, timing, cs);
%! abg = pa_abg (out.C_p_n, Ctrue(:,:,K));
%! b_n = Ctrue(:,:,1) * b_p;   % level error is set by the first (exact-direction) vector
%! assert (abg(1), -b_n(3)/9.79, 1e-3 * norm (b_p) / 9.79);
%! assert (abg(3),  b_n(1)/9.79, 1e-3 * norm (b_p) / 9.79);
%!test
%! % period_mean: z and r are taken at the period mid-point; exact mid-point samples recover C
%! [samples, site, timing, cs, Ct] = synth_case (3, 0.5, 3600, 10);
%! K = 360; C = eye (3); T = 10;
%! for k = 1:K
%!   Cm = C * expm (pa_skew (samples.w_cmd_rad_per_s(k,:) * T/2));
%!   C = C * expm (pa_skew (samples.w_cmd_rad_per_s(k,:) * T));
%!   samples.f_p_mps2(k,:) = (Cm' * Ct' * pa_C_i_n ((k - 0.5)*T, site)' * [0; 9.79; 0])';
%! end
%! cs.solver = "optimal";
%! out = pa_coarse (samples, site, timing, cs, "period_mean");
%! assert (norm (pa_logso3 (out.C_ip0_i * Ct')) < 1e-12);
%! out = pa_coarse (samples, site, timing, cs, "instantaneous");
%! assert (norm (pa_logso3 (out.C_ip0_i * Ct')) > 1e-6);   % the mode matters
%!function [samples, site, timing, cs, Ct] = cone_case (seed, lat, stride)
%!  % still platform (w_cmd = 0, so C_p_ip0 = I exactly): z_k = f~_k = Ct' r_k exactly the
%!  % 10 s earth-rate cone of reference vectors r_k = C_n_i(t_k) f_n, noise free
%!  randn ("state", seed); rand ("state", seed);
%!  site = struct ("latitude_rad", lat, "longitude_rad", 1.97, ...
%!                 "omega_ie_rad_per_s", 7.292115e-5, "g_mps2", 9.79);
%!  T = 0.1; K = 100;
%!  timing = struct ("torque_period_s", T, "coarse_duration_s", K*T);
%!  ax = randn (3, 1); Ct = pa_expso3 (pi * rand () * ax / norm (ax));
%!  f = zeros (K, 3);
%!  for k = 1:K, f(k,:) = (Ct' * (pa_C_i_n (k*T, site)' * [0; 9.79; 0]))'; end
%!  samples = struct ("t_s", (1:K)' * T, "w_cmd_rad_per_s", zeros (K, 3), "f_p_mps2", f);
%!  cs = struct ("solver", "optimal", "epoch_a_s", T, "epoch_b_s", K*T, "stride", stride, ...
%!               "min_separation_rad", 1e-6, "history_t_s", []);
%!test
%! % spec §5 Gauss-Newton polish: noise-free vectors on a 10 s cone (sep ~ 6.4e-4 rad).
%! % SVD + 2 GN steps recovers C_ip0_i to <= 1e-12 rad; the SVD alone is much worse
%! % (~12 eps/sep^2 ~ 1e-9 rad): the polish is what makes 1e-6 arcsec agreement possible
%! e_gn = zeros (1, 6); e_svd = zeros (1, 6); e_gn1 = zeros (1, 6);
%! for seed = 1:6
%!   [samples, site, timing, cs, Ct] = cone_case (seed, (seed - 3.5) * 0.4, 1);
%!   o = pa_coarse (samples, site, timing, cs);
%!   e_gn(seed) = norm (pa_logso3 (o.C_ip0_i * Ct'));
%!   o = pa_coarse (samples, site, timing, cs, [], [], struct ("gn_steps", 0));
%!   e_svd(seed) = norm (pa_logso3 (o.C_ip0_i * Ct'));
%!   o = pa_coarse (samples, site, timing, cs, [], [], struct ("gn_steps", 1));
%!   e_gn1(seed) = norm (pa_logso3 (o.C_ip0_i * Ct'));
%! end
%! printf ("      [GN polish: SVD+2 GN worst %.2e rad, 1 GN %.2e, SVD alone %.2e]\n", max (e_gn), max (e_gn1), max (e_svd));
%! assert (max (e_gn) <= 1e-12);
%! assert (max (e_svd) > 100 * max (e_gn));
%! assert (max (e_svd) > 1e-11);
%!test
%! % 'optimal' sample set: 1, 1+stride, ... plus the last sample if the stride skips it.
%! % K = 100, stride 7: samples 1, 8, ..., 99 and 100.  Changing a skipped sample (98) must
%! % leave the result bit-identical; changing sample 100 must change it.
%! [samples, site, timing, cs] = cone_case (3, 0.5, 7);
%! o0 = pa_coarse (samples, site, timing, cs);
%! s2 = samples; s2.f_p_mps2(98, :) += [1e-3 -2e-3 3e-3];
%! o1 = pa_coarse (s2, site, timing, cs);
%! assert (isequal (o1.C_ip0_i, o0.C_ip0_i));
%! s2 = samples; s2.f_p_mps2(100, :) += [1e-3 -2e-3 3e-3];
%! o1 = pa_coarse (s2, site, timing, cs);
%! assert (norm (pa_logso3 (o1.C_ip0_i * o0.C_ip0_i')) > 1e-6);
%! s2 = samples; s2.f_p_mps2(99, :) += [1e-3 -2e-3 3e-3];
%! o1 = pa_coarse (s2, site, timing, cs);
%! assert (norm (pa_logso3 (o1.C_ip0_i * o0.C_ip0_i')) > 1e-6);
%! % history at t_j = 5 s (sample 50, skipped by the stride: 1, 8, ..., 43, 50 used)
%! cs.history_t_s = 5; C50 = eye (3);
%! o0 = pa_coarse (samples, site, timing, cs);
%! s2 = samples; s2.f_p_mps2(50, :) += [1e-3 -2e-3 3e-3];
%! o1 = pa_coarse (s2, site, timing, cs);
%! assert (norm (pa_logso3 (o1.history_C_p_n(:,:,1) * o0.history_C_p_n(:,:,1)')) > 1e-6);
