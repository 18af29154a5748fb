function tr = pa_make_synthetic(o)
% PA_MAKE_SYNTHETIC  Build a platalign-trace/1 struct (natural Octave shapes, as returned by
%   pa_read_trace) from this reference's own simple truth (spec docs/algorithm.md §2-4, §7).
%
%   Truth: C_p_n(0) = R_U(psi) R_E(theta) R_N(phi) (§2), psi ~ U(-90,90) deg, theta, phi ~
%   U(-5,5) deg; w_ip_p,k = w_cmd,k + D_F + n_g,k (gyro bias and held white noise only,
%   no scale/installation errors), product of exponentials (pa_propagate_truth);
%   f_p = C_n_p f_n; accelerometer f~ = f_p + K_a0 + v (K_a1 = K_a1* = 0, C_p_sa = I).
%   period_mean samples: mean of f_p over the period (composite 4 x 5-point Gauss-Legendre).
%   The 'cpp' section is filled with this reference's own results (pa_run_reference with
%   o.cpp_opts), so crosscheck.m can be exercised end to end.
%
%   Options (struct o, all optional): seed (1), lat_deg (28.2), lon_deg (112.9), h_m (50),
%   T (0.1), Tf (1), coarse_s (10), total_s (60), rate_deg_s (6, about p y, sign reversed
%   at mid fine phase), coarse_still (true: w_cmd = 0 in the coarse window), still (false: true = w_cmd 0, no sensor errors, no noise),
%   D_F_deg_h ([0.003 -0.002 0.0025]), K_a0_ug ([30 -20 10]), accel_noise_ug (0.1),
%   gyro_noise_deg_h (0, truth), sigma_g_deg_h (0.001, filter), solver ('optimal'),
%   sample ('instantaneous'), feedback_drift (false), sigma0_arcsec ([5 100 5], N U E),
%   sigma_DF_deg_h (0.01/3), sigma_Ka0_ug (50/3), fill_cpp (true), cpp_opts (struct()),
%   augment ({}: cell of block ids, or 'all'; see pa_augment), aug_scale (1).
%
%   Augmented blocks (o.augment): each block's truth is drawn ~ N(0, sigma^2) with the
%   sigmas of cases/full_error_model_augmented.json times o.aug_scale (torquer scale
%   factor 10 ppm, torquer and accelerometer misalignment 5", k_g1 0.002 deg/h/g, k_g3
%   0.0005 deg/h/g^2, K_a1 20 ppm, K_a1* 5 ppm); the filter gets x0 = 0 and those sigmas.
%   The truth uses the full sensor model (spec §4): w_ip_p = (I + E_G + diag(dK_G)) w_cmd
%   + D_F + k_g1 f_p + k_g3 u(f_p) (the f-dependent part at the period mid-point, from the
%   attitude half a step ahead: second order, far below the noise), and
%   f~ = K_a0 + (I + diag(K_a1)) (I + E_a) f_p + diag(K_a1*) |(I + E_a) f_p| + v.
%   Instantaneous samples only.
  if nargin < 1, o = struct(); end
  d = struct('seed', 1, 'lat_deg', 28.2, 'lon_deg', 112.9, 'h_m', 50, 'T', 0.1, 'Tf', 1, ...
             'coarse_s', 10, 'total_s', 60, 'rate_deg_s', 6, 'still', false, ...
             'D_F_deg_h', [0.003 -0.002 0.0025], 'K_a0_ug', [30 -20 10], ...
             'accel_noise_ug', 0.1, 'gyro_noise_deg_h', 0, 'sigma_g_deg_h', 0.001, ...
             'solver', 'optimal', 'sample', 'instantaneous', 'feedback_drift', false, ...
             'sigma0_arcsec', [5 100 5], 'sigma_DF_deg_h', 0.01/3, 'sigma_Ka0_ug', 50/3, ...
             'fill_cpp', true, 'cpp_opts', struct(), 'coarse_still', true, ...
             'augment', {{}}, 'aug_scale', 1);
  fn = fieldnames(o);
  for i = 1:numel(fn), d.(fn{i}) = o.(fn{i}); end
  o = d;
  if o.still
    o.rate_deg_s = 0; o.D_F_deg_h = [0 0 0]; o.K_a0_ug = [0 0 0];
    o.accel_noise_ug = 0; o.gyro_noise_deg_h = 0;
  end
  deg = pi/180; asec = deg/3600; dph = deg/3600; ug = 9.80665e-6;
  randn('state', o.seed); rand('state', o.seed);

  tr = struct();
  tr.format = 'platalign-trace/1';
  tr.case_name = 'octave-synthetic';
  tr.seed = o.seed;
  tr.run_index = 0;
  L = o.lat_deg*deg;
  tr.site = struct('latitude_rad', L, 'longitude_rad', o.lon_deg*deg, 'height_m', o.h_m, ...
                   'omega_ie_rad_per_s', 7.292115e-5, 'g_mps2', pa_gravity(L, o.h_m));
  T = o.T;
  tr.timing = struct('torque_period_s', T, 'filter_period_s', o.Tf, ...
                     'coarse_duration_s', o.coarse_s, 'total_duration_s', o.total_s);
  K = round(o.total_s / T);
  Kc = round(o.coarse_s / T);
  t = (1:K)' * T;

  % torque schedule: about p y, sign reversed at the middle of the fine phase; the coarse
  % window is still unless o.coarse_still is false (a rotating window modulates the
  % accelerometer bias in ip0 and ruins the coarse azimuth: ~|K_a0|/(g sep) rad)
  w_cmd = zeros(K, 3);
  w_cmd(:, 2) = o.rate_deg_s * deg;
  if o.coarse_still, w_cmd(1:Kc, :) = 0; end
  kmid = Kc + round((K - Kc)/2);
  w_cmd(kmid+1:end, 2) = -w_cmd(kmid+1:end, 2);

  % truth
  psi = (rand()*180 - 90)*deg; th = (rand()*10 - 5)*deg; ph = (rand()*10 - 5)*deg;
  C_p_n0 = pa_expso3([0; psi; 0]) * pa_expso3([0; 0; th]) * pa_expso3([ph; 0; 0]);
  D_F = o.D_F_deg_h(:) * dph;
  K_a0 = o.K_a0_ug(:) * ug;
  n_g = randn(K, 3) * o.gyro_noise_deg_h * dph;
  w_ip_p = w_cmd + D_F' + n_g;
  f_n = [0; tr.site.g_mps2; 0];
  [aug, th_aug, sens] = synth_augment(o, K);
  if isempty(aug)
    [C_p_n, C_p_i] = pa_propagate_truth(C_p_n0, w_ip_p, T, tr.site);
  else
    assert(strcmp(o.sample, 'instantaneous'), 'pa_make_synthetic: augment needs instantaneous samples');
    w_ip_p = w_ip_p + w_cmd * (sens.EG + diag(sens.dK))';
    [C_p_n, C_p_i] = propagate_fdep(C_p_n0, w_ip_p, T, tr.site, f_n, sens);
  end
  f_clean = zeros(K, 3);
  for k = 1:K
    f_clean(k,:) = (C_p_n(:,:,k)' * f_n)';
  end
  f_inst = f_clean;
  if strcmp(o.sample, 'period_mean')
    % f_p_clean is the sample without sensor errors: for period_mean the period mean
    % (docs/algorithm.md §7), like the C++ exporter.
    f_clean = period_mean_f(C_p_i, w_ip_p, T, tr.site, f_n, C_p_n0);
  end
  f_meas = f_clean;
  if ~isempty(aug)
    a = ((eye(3) + sens.EA) * f_clean')';
    f_meas = a .* (1 + sens.Ka1') + abs(a) .* sens.Kas';
  end
  v = randn(K, 3) * o.accel_noise_ug * ug;
  f_meas = f_meas + K_a0' + v;
  tr.samples = struct('t_s', t, 'w_cmd_rad_per_s', w_cmd, 'f_p_mps2', f_meas);
  tr.synthetic_f_inst = f_inst;  % not part of the trace format; for this file's tests
  tr.accelerometer = struct('sample', o.sample, 'noise_sigma_mps2', o.accel_noise_ug*ug);

  hist_t = [T; (1:o.coarse_s)'];
  tr.coarse_settings = struct('solver', o.solver, 'epoch_a_s', T, 'epoch_b_s', o.coarse_s, ...
                              'stride', 1, 'min_separation_rad', 1*asec, 'history_t_s', hist_t);
  E = round((o.total_s - o.coarse_s) / o.Tf);
  fine_t = o.coarse_s + (1:E)' * o.Tf;
  kh = round(hist_t / T); kf = round(fine_t / T);

  % P0 from the coarse result (spec §6: n-axes sigmas rotated into c at the fine start)
  co = pa_coarse(tr.samples, tr.site, tr.timing, tr.coarse_settings, o.sample);
  C_c_n = co.C_p_n;
  P0 = zeros(9);
  P0(1:3,1:3) = C_c_n' * diag((o.sigma0_arcsec(:)*asec).^2) * C_c_n;
  P0(4:6,4:6) = (o.sigma_DF_deg_h*dph)^2 * eye(3);
  P0(7:9,7:9) = (o.sigma_Ka0_ug*ug)^2 * eye(3);
  P0 = (P0 + P0')/2;
  if ~isempty(aug)
    P0 = blkdiag(P0, diag(vertcat(aug.sigma).^2));
  end
  sa = max(o.accel_noise_ug, 0.1) * ug;     % filter R: 0.1 ug if the truth is noise-free
  tr.fine_settings = struct('P0', P0, 'sigma_g_rad_per_s', o.sigma_g_deg_h*dph, ...
                            'q_drift', 0, 'q_acc_bias', 0, 'R', sa^2*full(eye(3)), ...
                            'feedback_drift', logical(o.feedback_drift));
  if ~isempty(aug)
    tr.fine_settings.augment = rmfield(aug, {'idx', 'kind'});
  end
  tr.truth = struct('C_p_n_t0', C_p_n0, 'coarse_t_s', hist_t, 'coarse_C_p_n', C_p_n(:,:,kh), ...
                    'fine_t_s', fine_t, 'fine_C_p_n', C_p_n(:,:,kf), 'D_F_rad_per_s', D_F, ...
                    'K_a0_mps2', K_a0, 'f_p_clean_mps2', f_clean);
  if ~isempty(aug), tr.truth.augmented = th_aug; end
  if o.fill_cpp
    tr.cpp = pa_run_reference(tr, o.cpp_opts);
  end
end

function [blk, th, sens] = synth_augment(o, K)
  % blocks, their sigmas (cases/full_error_model_augmented.json x aug_scale), truth draws
  asec = pi/180/3600; dph = asec; ug = 9.80665e-6; gs = 9.80665;
  sg = struct('torquer_scale_factor', 10e-6, 'torquer_misalignment', 5*asec, ...
              'g_sensitive_drift', 0.002*dph/gs, 'drift_cross_terms', 0.0005*dph/gs^2, ...
              'acc_scale_factor', 20e-6, 'acc_asymmetry', 5e-6, 'acc_misalignment', 5*asec);
  ids = o.augment;
  if ischar(ids) && strcmp(ids, 'all'), ids = fieldnames(sg)'; end
  if ischar(ids), ids = strsplit(ids, ','); end
  sens = struct('dK', zeros(3, 1), 'EG', zeros(3), 'Kg1', zeros(3), 'Kg3', zeros(3), ...
                'Ka1', zeros(3, 1), 'Kas', zeros(3, 1), 'EA', zeros(3));
  th = zeros(0, 1);
  blk = pa_augment('layout', []);
  if isempty(ids), return; end
  sizes = struct('torquer_scale_factor', 3, 'torquer_misalignment', 6, 'g_sensitive_drift', 9, ...
                 'drift_cross_terms', 9, 'acc_scale_factor', 3, 'acc_asymmetry', 3, ...
                 'acc_misalignment', 6);
  a = struct('id', {}, 'size', {}, 'x0', {}, 'sigma', {});
  for i = 1:numel(ids)
    n = sizes.(ids{i});
    a(end+1) = struct('id', ids{i}, 'size', n, 'x0', zeros(n, 1), ...
                      'sigma', o.aug_scale * sg.(ids{i}) * ones(n, 1)); %#ok<AGROW>
  end
  blk = pa_augment('layout', a);
  th = vertcat(blk.sigma) .* randn(numel(vertcat(blk.sigma)), 1);
  offd = @(e) [0 e(1) e(2); e(3) 0 e(4); e(5) e(6) 0];
  for b = 1:numel(blk)
    v = th(blk(b).idx);
    switch blk(b).id
      case 'torquer_scale_factor', sens.dK = v;
      case 'torquer_misalignment', sens.EG = offd(v);
      case 'g_sensitive_drift',    sens.Kg1 = reshape(v, 3, 3)';
      case 'drift_cross_terms',    sens.Kg3 = reshape(v, 3, 3)';
      case 'acc_scale_factor',     sens.Ka1 = v;
      case 'acc_asymmetry',        sens.Kas = v;
      case 'acc_misalignment',     sens.EA = offd(v);
    end
  end
end

function [C_p_n, C_p_i] = propagate_fdep(C_p_n0, w, T, site, f_n, sens)
  % product of exponentials with the f-dependent drift at the period mid-point
  K = size(w, 1);
  C_p_i = zeros(3, 3, K); C_p_n = zeros(3, 3, K);
  C = pa_C_i_n(0, site)' * C_p_n0;
  for k = 1:K
    t0 = (k - 1) * T;
    w0 = w(k,:)';
    Cm = C * pa_expso3((w0 + fdrift(C, t0, site, f_n, sens)) * T/2);
    C = C * pa_expso3((w0 + fdrift(Cm, t0 + T/2, site, f_n, sens)) * T);
    C_p_i(:,:,k) = C;
    C_p_n(:,:,k) = pa_C_i_n(k*T, site) * C;
  end
end

function w = fdrift(C_p_i, t, site, f_n, s)
  f = (pa_C_i_n(t, site) * C_p_i)' * f_n;
  w = s.Kg1 * f + s.Kg3 * [f(1)*f(2); f(1)*f(3); f(2)*f(3)];
end

function f = period_mean_f(C_p_i, w, T, site, f_n, C_p_n0)
  % mean of C_n_p(t) f_n over each period, composite Gauss-Legendre (4 x 5 points)
  x = [-sqrt(5 + 2*sqrt(10/7)), -sqrt(5 - 2*sqrt(10/7)), 0, ...
        sqrt(5 - 2*sqrt(10/7)),  sqrt(5 + 2*sqrt(10/7))] / 3;
  c = [(322 - 13*sqrt(70)), (322 + 13*sqrt(70)), 512, (322 + 13*sqrt(70)), (322 - 13*sqrt(70))] / 900;
  K = size(w, 1); f = zeros(K, 3); nsub = 4; h = T / nsub;
  for k = 1:K
    if k == 1, Cprev = pa_C_i_n(0, site)' * C_p_n0; else, Cprev = C_p_i(:,:,k-1); end
    acc = zeros(3, 1);
    for s = 1:nsub
      for q = 1:5
        tau = (s - 1)*h + h/2*(1 + x(q));          % time since t_{k-1}
        Ct = Cprev * pa_expso3(w(k,:)' * tau);      % C_p_i(t)
        acc = acc + c(q)/2/nsub * (Ct' * (pa_C_i_n((k-1)*T + tau, site)' * f_n));
      end
    end
    f(k,:) = acc';
  end
end

%!test
%! % the synthetic truth is self-consistent: f_p_clean = C_n_p f_n, fine epochs on the grid
%! tr = pa_make_synthetic (struct ("fill_cpp", false, "total_s", 20));
%! kf = round (tr.truth.fine_t_s / 0.1);
%! for j = 1:numel (kf)
%!   assert (tr.truth.f_p_clean_mps2(kf(j),:)', ...
%!           tr.truth.fine_C_p_n(:,:,j)' * [0; tr.site.g_mps2; 0], 1e-14);
%! end
%! assert (tr.truth.fine_t_s, (11:20)');
%! % samples differ from the clean specific force by the bias (plus 0.1 ug noise)
%! d = tr.samples.f_p_mps2 - tr.truth.f_p_clean_mps2 - tr.truth.K_a0_mps2';
%! assert (max (abs (d(:))) < 6 * 0.1 * 9.80665e-6);
%! assert (max (abs (d(:))) > 0);
%!test
%! % still, error-free: samples equal the clean specific force exactly
%! tr = pa_make_synthetic (struct ("fill_cpp", false, "total_s", 20, "still", true));
%! assert (tr.samples.f_p_mps2, tr.truth.f_p_clean_mps2);
%! assert (all (tr.samples.w_cmd_rad_per_s(:) == 0));
%!test
%! % period_mean samples are close to the mid-point value (to O(T^2))
%! tr = pa_make_synthetic (struct ("fill_cpp", false, "total_s", 12, "still", false, ...
%!                                 "sample", "period_mean", "accel_noise_ug", 0, "K_a0_ug", [0 0 0]));
%! f = tr.samples.f_p_mps2;
%! fc = tr.synthetic_f_inst;  % the instantaneous values C_n_p(t_k) f_n
%! mid = (fc(2:end,:) + fc(1:end-1,:)) / 2;
%! assert (max (max (abs (f(2:end,:) - mid))) < 1e-4);
%! assert (max (max (abs (f(2:end,:) - fc(2:end,:)))) > 1e-3);
