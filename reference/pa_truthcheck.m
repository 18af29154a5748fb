function [ok, rep] = pa_truthcheck(tr, quiet)
% PA_TRUTHCHECK  Independent check of a trace's truth and samples from site and times only
%   (spec docs/algorithm.md §1, §3, §4; paper Eq 1-4, 8-9).  Prints each check; ok = all
%   pass.  INFO lines are printed but never fail (they depend on sensor errors that the
%   trace does not record).
%   (a) every trace:
%       time grid t_k = k T and fine epochs T_c + j T_f                       (1e-9 s)
%       truth C_p_n orthonormal, det +1 (t0, coarse, fine epochs)              (1e-12)
%       f_p_clean(t_k) = C_n_p(t_k) f_n at coarse and fine epochs, relative to g (1e-12)
%       cone: r_i = C_n_i(t) C_p_n(t) f_p_clean(t) at fine epochs has |r_i| = g and
%             angle(r_i, i z-axis) = 90 deg - L                                (1e-12 rad)
%       INFO: g vs WGS-84 Somigliana; truth C_p_i vs the product of exponentials of
%             w_cmd + D_F (0 if the gyro error is the bias D_F alone); rms of
%             f~ - f_p_clean - K_a0 in units of the accelerometer noise sigma;
%             augmented trace (truth.augmented): the same two with the true augmented
%             sensor errors through the full sensor model (conventions of the truth vs
%             the filter's blocks, pa_augment).
%   (b) still platform (all w_cmd = 0) with D_F = K_a0 = 0:
%       C_p_n(t) = C_i_n(t) C_n_i(0) C_p_n(t0) vs truth at coarse and fine epochs (1e-6 arcsec)
%       f_p(t_k) = C_n_p(t_k) f_n vs f_p_clean (1e-12 rel) and vs the samples
%       (period_mean: the prediction is averaged by 5-point Gauss-Legendre): 1e-12 rel
%       if noise_sigma = 0, else worst/rms in sigma units (fail above 10 sigma).
  if nargin < 2, quiet = false; end
  as = 180/pi*3600;
  ok = true; rep = struct();
  site = tr.site; g = site.g_mps2; f_n = [0; g; 0];
  L = site.latitude_rad;
  T = tr.timing.torque_period_s; Tc = tr.timing.coarse_duration_s;
  Tf = tr.timing.filter_period_s; Tend = tr.timing.total_duration_s;
  t = tr.samples.t_s(:); K = numel(t);
  tru = tr.truth;
  E = round((Tend - Tc) / Tf);
  fine_t = tru.fine_t_s(:); coarse_t = tru.coarse_t_s(:);
  kf = round(fine_t / T); kc = round(coarse_t / T);

  % (a) time grid
  w = max([abs(t - (1:K)'*T); abs(K*T - Tend)]);
  [ok, rep.grid] = line_(ok, quiet, 'sample times t_k = k T', w, 's', tol_pass(w, 1e-9));
  if numel(fine_t) == E
    w = max(abs(fine_t - (Tc + (1:E)'*Tf)));
  else
    w = Inf;
  end
  [ok, rep.fine_grid] = line_(ok, quiet, 'truth fine epochs T_c + j T_f', w, 's', tol_pass(w, 1e-9));

  % (a) orthonormality
  Call = cat(3, tru.C_p_n_t0, tru.coarse_C_p_n, tru.fine_C_p_n);
  w = 0;
  for k = 1:size(Call, 3)
    C = Call(:,:,k);
    w = max([w, norm(C'*C - eye(3), 'fro'), abs(det(C) - 1)]);
  end
  [ok, rep.ortho] = line_(ok, quiet, 'truth C_p_n orthonormal, det +1', w, '', tol_pass(w, 1e-12));

  % (a) f_p_clean against the truth attitude at the coarse and fine epochs.
  %     instantaneous: f_p_clean(t_k) = C_n_p(t_k) f_n, to 1e-12 relative.
  %     period_mean: f_p_clean(t_k) = mean over (t_k - T, t_k] of C_n_p(tau) f_n, with the
  %     platform's motion over the period rebuilt from the truth at t_k and the rate
  %     w_cmd + D_F (composite Simpson, 40 intervals).  The held gyro noise is not in the
  %     trace: it turns the platform by <= ~sigma_g T ~ 5e-10 rad over a period, so the
  %     tolerance is 1e-8 relative (20x margin).  Cone: |mean of r_i over the period| is
  %     shorter than g by (Omega_ie T)^2/24 ~ 2e-12, hence 1e-10 there.
  mean_mode_a = strcmp(tr.accelerometer.sample, 'period_mean');
  T = tr.timing.torque_period_s;
  fc = tru.f_p_clean_mps2;
  Cs = cat(3, tru.coarse_C_p_n, tru.fine_C_p_n); ks = [kc; kf];
  ts = [tru.coarse_t_s(:); tru.fine_t_s(:)];
  u_all = tr.samples.w_cmd_rad_per_s + tru.D_F_rad_per_s(:)';
  fpred = zeros(numel(ks), 3);
  for i = 1:numel(ks)
    if mean_mode_a
      C_p_i_end = pa_C_i_n(ts(i), site)' * Cs(:,:,i);
      u = u_all(ks(i), :)';
      nsim = 40; acc = zeros(3, 1);
      for m = 0:nsim
        wgt = 1 + (m > 0 && m < nsim) * (1 + mod(m, 2) * 2);   % 1 4 2 4 ... 4 1
        tau = ts(i) - T + m * T / nsim;
        C_p_i = C_p_i_end * pa_expso3(-u * (ts(i) - tau));
        acc = acc + wgt * (C_p_i' * (pa_C_i_n(tau, site)' * f_n));
      end
      fpred(i, :) = (acc / (3 * nsim))';
    else
      fpred(i, :) = (Cs(:,:,i)' * f_n)';
    end
  end
  w = max(sqrt(sum((fc(ks,:) - fpred).^2, 2))) / g;
  if mean_mode_a
    [ok, rep.f_clean] = line_(ok, quiet, 'f_p_clean = mean C_n_p f_n (period, rel)', w, '', ...
                              tol_pass(w, 1e-8));
  else
    [ok, rep.f_clean] = line_(ok, quiet, 'f_p_clean = C_n_p f_n at epochs (rel)', w, '', ...
                              tol_pass(w, 1e-12));
  end

  % (a) cone of the inertial gravity direction at the fine epochs: the clean sample mapped
  %     to i with the truth attitude.  Not for period_mean: a mean over a turning platform
  %     is not a point of the cone (its component across the turn is shorter by
  %     ~(w T)^2/24); the period-mean check above covers those samples instead.
  if mean_mode_a
    info(quiet, 'cone check', NaN, '', '(not applicable to period_mean samples)');
  else
    wa = 0; wn = 0;
    C_i_n = pa_C_i_n(fine_t, site);
    for j = 1:numel(fine_t)
      C_p_i = C_i_n(:,:,j)' * tru.fine_C_p_n(:,:,j);        % paper Eq 1
      r_i = C_p_i * fc(kf(j),:)';
      wa = max(wa, abs(atan2(norm(r_i(1:2)), r_i(3)) - (pi/2 - L)));
      wn = max(wn, abs(norm(r_i) - g) / g);
    end
    [ok, rep.cone] = line_(ok, quiet, 'cone: angle(r_i, z_i) = 90 deg - L', wa, 'rad', tol_pass(wa, 1e-12));
    [ok, rep.cone_norm] = line_(ok, quiet, 'cone: |r_i| = g (rel)', wn, '', tol_pass(wn, 1e-12));
  end

  % (a) INFO lines
  info(quiet, 'g (trace) - WGS-84 Somigliana(L, h)', g - pa_gravity(L, site.height_m), 'm/s^2', ...
       '(nonzero only with a constant-g option)');
  C_i_n = pa_C_i_n(fine_t, site);
  C = pa_C_i_n(0, site)' * tru.C_p_n_t0;
  wcmd = tr.samples.w_cmd_rad_per_s; D_F = tru.D_F_rad_per_s(:)';
  jf = 1; wmax = 0;
  for k = 1:K
    C = C * pa_expso3((wcmd(k,:) + D_F)' * T);
    while jf <= numel(kf) && kf(jf) == k
      wmax = max(wmax, norm(pa_logso3(C' * (C_i_n(:,:,jf)' * tru.fine_C_p_n(:,:,jf)))));
      jf = jf + 1;
    end
  end
  info(quiet, 'truth C_p_i vs prod exp((w_cmd+D_F) T)', wmax * as, 'arcsec', ...
       '(0 if the only gyro error is D_F)');
  sa = tr.accelerometer.noise_sigma_mps2;
  res = tr.samples.f_p_mps2 - fc - tru.K_a0_mps2(:)';
  if sa > 0
    info(quiet, 'rms(f~ - f_clean - K_a0) / noise sigma', sqrt(mean(res(:).^2)) / sa, '', ...
         '(~1 with bias + noise only, instantaneous)');
  else
    info(quiet, 'max |f~ - f_clean - K_a0| (noise 0)', max(abs(res(:))), 'm/s^2', '');
  end

  % (a) INFO, augmented filter (truth.augmented = the true values of the estimated sensor
  %     errors): the truth's attitude and samples rebuilt with them through the sensor
  %     model of spec §4 written out in full (not the filter's linear columns):
  %     w_ip_p = (I + E_G + diag(dK_G)) w_cmd + D_F + k_g1 f_p + k_g3 u(f_p),
  %     Z = K_a0 + (I + diag(K_a1)) (I + E_a) f_p + diag(K_a1*) |(I + E_a) f_p|.
  %     If every sensor term of the truth is augmented, the gyro line falls to the
  %     held gyro noise's random walk (~sigma_g T sqrt(K), 0.01" here) and the accelerometer
  %     rms to ~1 sigma; a sign or index convention of the truth that differs from the
  %     filter's (e.g. E transposed) leaves tens of arcsec / hundreds of sigma.
  if isfield(tru, 'augmented') && ~isempty(tru.augmented) && isfield(tr.fine_settings, 'augment') ...
     && ~isempty(tr.fine_settings.augment)
    [wg, ra] = aug_truth_model(tr, fc, kf);
    rep.aug_gyro_arcsec = wg * as; rep.aug_accel_rms = ra;
    info(quiet, 'truth C_p_i vs gyro model + truth.augmented', wg * as, 'arcsec', ...
         '(~gyro-noise random walk if every gyro term is augmented)');
    if sa > 0
      info(quiet, 'rms(f~ - accel model + augmented) / sigma', ra / sa, '', ...
           '(~1 if every accelerometer term is augmented)');
    end
  end

  % (b) still platform without sensor errors
  still = all(wcmd(:) == 0) && all(D_F == 0) && all(tru.K_a0_mps2(:) == 0);
  rep.still = still;
  if ~still
    pr(quiet, '(b) still-platform closed form: not applicable (w_cmd, D_F or K_a0 nonzero)\n');
    return;
  end
  C_n_p0 = tru.C_p_n_t0';
  Cn0 = pa_C_i_n(0, site);
  pred = @(tt) pa_C_i_n(tt, site) * Cn0' * tru.C_p_n_t0;
  w = 0;
  tt = [coarse_t; fine_t]; Ct = cat(3, tru.coarse_C_p_n, tru.fine_C_p_n);
  for i = 1:numel(tt)
    w = max(w, norm(pa_abg(pred(tt(i)), Ct(:,:,i))));
  end
  [ok, rep.still_C] = line_(ok, quiet, '(b) C_p_n = C_i_n(t) C_n_i(0) C_p_n(t0)', w * as, 'arcsec', ...
                            tol_pass(w * as, 1e-6));
  fpred = zeros(K, 3); fmean = zeros(K, 3);
  gl_x = [-sqrt(5 + 2*sqrt(10/7)), -sqrt(5 - 2*sqrt(10/7)), 0, ...
           sqrt(5 - 2*sqrt(10/7)),  sqrt(5 + 2*sqrt(10/7))] / 3;
  gl_w = [(322 - 13*sqrt(70)), (322 + 13*sqrt(70)), 512, (322 + 13*sqrt(70)), (322 - 13*sqrt(70))] / 900;
  mean_mode = strcmp(tr.accelerometer.sample, 'period_mean');
  for k = 1:K
    fpred(k,:) = (pred(t(k))' * f_n)';
    if mean_mode
      acc = zeros(3, 1);
      for q = 1:5
        acc = acc + gl_w(q)/2 * (pred(t(k) - T/2*(1 - gl_x(q)))' * f_n);
      end
      fmean(k,:) = acc';
    else
      fmean(k,:) = fpred(k,:);
    end
  end
  % f_p_clean is the error-free sample: instantaneous, or the period mean (spec §7)
  w = max(abs(fc(:) - fmean(:))) / g;
  [ok, rep.still_fclean] = line_(ok, quiet, '(b) f_p_clean = C_n_p(t) f_n, all k (rel)', w, '', tol_pass(w, 1e-12));
  d = tr.samples.f_p_mps2 - fmean;
  if sa == 0
    w = max(abs(d(:))) / g;
    [ok, rep.still_samples] = line_(ok, quiet, '(b) samples = C_n_p(t) f_n (noise 0, rel)', w, '', ...
                                    tol_pass(w, 1e-12));
  else
    w = max(abs(d(:))) / sa;
    info(quiet, '(b) rms(samples - C_n_p f_n) / sigma', sqrt(mean(d(:).^2)) / sa, '', '');
    [ok, rep.still_samples] = line_(ok, quiet, '(b) max|samples - C_n_p f_n| / sigma', w, 'sigma', ...
                                    tol_pass(w, 10));
  end
  % cone on the closed-form prediction
  wa = 0;
  for i = 1:numel(fine_t)
    r_i = pa_C_i_n(fine_t(i), site)' * pred(fine_t(i)) * fpred(kf(i),:)';
    wa = max(wa, abs(atan2(norm(r_i(1:2)), r_i(3)) - (pi/2 - L)));
  end
  [ok, rep.still_cone] = line_(ok, quiet, '(b) cone of the predicted r_i', wa, 'rad', tol_pass(wa, 1e-12));
end

function [wg, ra] = aug_truth_model(tr, fc, kf)
  % gyro: per period C <- C exp([w(t_mid) x] T), the rate at the period mid-point from the
  % attitude half a step ahead (2nd order; the f-dependent drift changes by ~1e-2 relative
  % over a period, so the rule's error is far below the noise); accelerometer: all samples
  % (instantaneous only; for period_mean the rms is not computed)
  site = tr.site; tru = tr.truth; T = tr.timing.torque_period_s;
  f_n = [0; site.g_mps2; 0];
  blk = pa_augment('layout', tr.fine_settings.augment);
  th = tru.augmented(:);
  dK = zeros(3, 1); EG = zeros(3); Kg1 = zeros(3); Kg3 = zeros(3);
  Ka1 = zeros(3, 1); Kas = zeros(3, 1); EA = zeros(3);
  offd = @(e) [0 e(1) e(2); e(3) 0 e(4); e(5) e(6) 0];
  for b = 1:numel(blk)
    v = th(blk(b).idx);
    switch blk(b).id
      case 'torquer_scale_factor', dK = v;
      case 'torquer_misalignment', EG = offd(v);
      case 'g_sensitive_drift',    Kg1 = reshape(v, 3, 3)';      % row-major
      case 'drift_cross_terms',    Kg3 = reshape(v, 3, 3)';
      case 'acc_scale_factor',     Ka1 = v;
      case 'acc_asymmetry',        Kas = v;
      case 'acc_misalignment',     EA = offd(v);
    end
  end
  wcmd = tr.samples.w_cmd_rad_per_s; D_F = tru.D_F_rad_per_s(:);
  K = size(wcmd, 1);
  fdep = any(Kg1(:) ~= 0) || any(Kg3(:) ~= 0);
  C = pa_C_i_n(0, site)' * tru.C_p_n_t0;           % C_p_i(0)
  wg = 0; jf = 1;
  for k = 1:K
    w0 = (eye(3) + EG + diag(dK)) * wcmd(k,:)' + D_F;
    if fdep
      t0 = (k - 1) * T;
      w1 = w0 + fdrift(C, t0, site, f_n, Kg1, Kg3);
      Cm = C * pa_expso3(w1 * T/2);
      w0 = w0 + fdrift(Cm, t0 + T/2, site, f_n, Kg1, Kg3);
    end
    C = C * pa_expso3(w0 * T);
    while jf <= numel(kf) && kf(jf) == k
      wg = max(wg, norm(pa_logso3(C' * (pa_C_i_n(k*T, site)' * tru.fine_C_p_n(:,:,jf)))));
      jf = jf + 1;
    end
  end
  ra = NaN;
  if strcmp(tr.accelerometer.sample, 'instantaneous')
    a = ((eye(3) + EA) * fc')';
    Z = tru.K_a0_mps2(:)' + a .* (1 + Ka1') + abs(a) .* Kas';
    r = tr.samples.f_p_mps2 - Z;
    ra = sqrt(mean(r(:).^2));
  end
end

function w = fdrift(C_p_i, t, site, f_n, Kg1, Kg3)
  f = (pa_C_i_n(t, site) * C_p_i)' * f_n;
  w = Kg1 * f + Kg3 * [f(1)*f(2); f(1)*f(3); f(2)*f(3)];
end

function tp = tol_pass(w, tol)
  tp = [w, tol];
end

function pr(quiet, varargin)
  if ~quiet, printf(varargin{:}); end
end

function info(quiet, name, v, unit, note)
  if ~quiet
    printf('%-44s       %10.3e %-6s %s  INFO\n', name, v, unit, note);
  end
end

function [ok, w] = line_(ok, quiet, name, unit_w, unit, wt)
  w = wt(1); tol = wt(2);
  pass = w <= tol;
  if pass, st = 'PASS'; else, st = 'FAIL'; end
  if ~quiet
    printf('%-44s worst %10.3e %-6s tol %8.1e  %s\n', name, w, unit, tol, st);
  end
  ok = ok && pass;
end

%!test
%! % a rotating synthetic trace passes (a); a still error-free one passes (b)
%! tr = pa_make_synthetic (struct ("total_s", 20, "fill_cpp", false));
%! [ok, rep] = pa_truthcheck (tr, true);
%! assert (ok); assert (! rep.still);
%! tr = pa_make_synthetic (struct ("total_s", 20, "fill_cpp", false, "still", true));
%! [ok, rep] = pa_truthcheck (tr, true);
%! assert (ok); assert (rep.still);
%! tr = pa_make_synthetic (struct ("total_s", 12, "fill_cpp", false, "still", true, ...
%!                                 "sample", "period_mean"));
%! assert (pa_truthcheck (tr, true));
%!test
%! % corrupted truth is caught
%! tr = pa_make_synthetic (struct ("total_s", 20, "fill_cpp", false, "still", true));
%! t2 = tr; t2.truth.f_p_clean_mps2(150, 2) += 1e-9;
%! assert (! pa_truthcheck (t2, true));
%! t2 = tr; t2.truth.fine_C_p_n(:,:,3) = pa_expso3 ([0; 1e-10; 0]) * t2.truth.fine_C_p_n(:,:,3);
%! assert (! pa_truthcheck (t2, true));
%! t2 = tr; t2.samples.f_p_mps2(37, 1) += 1e-9;
%! assert (! pa_truthcheck (t2, true));
%! t2 = tr; t2.site.latitude_rad += 1e-6;     % wrong site: the closed form (b) fails
%! assert (! pa_truthcheck (t2, true));
%!test
%! % augmented synthetic trace: the truth rebuilt with truth.augmented through the full
%! % sensor model (INFO values in rep); a transposed misalignment convention shows up
%! tr = pa_make_synthetic (struct ("total_s", 20, "fill_cpp", false, "augment", "all", "aug_scale", 3));
%! [ok, rep] = pa_truthcheck (tr, true);
%! assert (ok);
%! assert (rep.aug_gyro_arcsec < 1e-6);            % same truth model, no gyro noise
%! sa = tr.accelerometer.noise_sigma_mps2;
%! assert (rep.aug_accel_rms / sa > 0.85 && rep.aug_accel_rms / sa < 1.15);
%! t2 = tr; ii = [3 5 1 6 2 4];                     % E transposed: xy<->yx, xz<->zx, yz<->zy
%! t2.truth.augmented(4:9) = tr.truth.augmented(3 + ii);          % torquer misalignment
%! t2.truth.augmented(34:39) = tr.truth.augmented(33 + ii);       % accelerometer misalignment
%! [~, r2] = pa_truthcheck (t2, true);
%! assert (r2.aug_gyro_arcsec > 0.1);
%! assert (r2.aug_accel_rms / sa > 3);
