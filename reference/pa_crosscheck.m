function [ok, rep] = pa_crosscheck(tr, ref, tol, quiet)
% PA_CROSSCHECK  Compare the Octave reference results `ref` (from pa_run_reference) with
%   the trace's `cpp` section (spec docs/algorithm.md §7).  Prints the worst difference of
%   each category and where it occurs; ok = all within tolerance.
%
%   Categories and metrics:
%     attitudes (coarse C_ip0_i, coarse C_p_n, fine C_c_n): angle |log(A B')| [arcsec]
%     coarse history alpha/beta/gamma: max |difference| x sep(t_j)/sep(t_end) [arcsec]
%       (see below), fine alpha/beta/gamma vs truth: max |difference| [arcsec]
%     fine phi^ (before reset): |difference| [arcsec]
%     fine D_F^ and K_a0^: |a_i - b_i| / sigma_i, sigma_i = the C++ posterior 1-sigma of the
%       same state at the same epoch (cpp.fine_sigma); tolerance 1e-6.
%       Why in units of sigma: two correct double-precision implementations differ by
%       rounding amplified by the filter's conditioning.  The estimates are resolved to
%       |x|/sigma ~ 1e3-1e4, so a ~1e-9 relative rounding-level difference of the gains
%       (sigma itself moves 2-5e-9 relative for a 1e-13 rad change of the initial attitude)
%       and the slow loss of orthogonality of the propagated C_c_i (det - 1 ~ 1e-13 after
%       4700 Rodrigues steps, absorbed into K_a0^ as a g_c scale error) appear as
%       1e-8-1e-7 sigma.  A relative test is meaningless at zero crossings, and 1e-9
%       relative is unreachable (2e-6 measured on the C++ baseline).  Measured worst,
%       Octave vs C++: 2e-7 sigma (README).  A real discrepancy moves the estimates by
%       far more: a 1e-7 m/s^2 bump of one accelerometer sample by 3.5e-3 sigma (D_F^) and
%       4.5e-4 sigma (K_a0^), a 1e-9 rad/s bump of one command by 9e-5 sigma, a feedback
%       sign error by 2e7 sigma.
%     fine sigma (sqrt diag P): |a - b| / |b|
%     augmented states (trace with fine_settings.augment, cpp.fine_x_aug/fine_sigma_aug):
%       per block |a_i - b_i| / sigma_i (C++ posterior sigma, tol.state_sigma) and their
%       1-sigma relative (tol.sigma_rel); skipped for a 9-state trace
%   Coarse history conditioning: the solve at history epoch t_j uses reference directions
%   separated by only sep(t_j) (angle between r at epoch a, or the first optimal sample,
%   and r at t_j).  Its rounding sensitivity is ~eps/sep(t_j), so the allowed difference at
%   t_j is tol x sep(t_end)/sep(t_j), t_end = window end (measured: the raw difference
%   falls like 1/sep, 7.8e-7 arcsec at t = 0.5 s vs 1.7e-8 at 10 s on the C++ baseline).
%   tol: struct attitude_arcsec (1e-6), state_sigma (1e-6), sigma_rel (1e-9), time_s (1e-9).
  if nargin < 3 || isempty(tol), tol = struct(); end
  if nargin < 4, quiet = false; end
  tol = defaults(tol, struct('attitude_arcsec', 1e-6, 'state_sigma', 1e-6, ...
                             'sigma_rel', 1e-9, 'time_s', 1e-9));
  as = 180/pi*3600;
  ok = true; rep = struct();
  if ~isfield(tr, 'cpp')
    error('pa_crosscheck: trace has no cpp section');
  end
  c = tr.cpp;
  need = {'coarse_C_ip0_i', 'coarse_C_p_n', 'coarse_history_abg_rad', 'fine_t_s', ...
          'fine_C_c_n', 'fine_x', 'fine_sigma', 'fine_abg_rad'};
  for i = 1:numel(need)
    if ~isfield(c, need{i})
      pr(quiet, 'cpp.%s missing from the trace                                         FAIL\n', need{i});
      ok = false; c.(need{i}) = [];
    end
  end
  t = ref.fine_t_s;

  % ---- coarse ----
  [ok, rep.coarse_C_ip0_i] = line_(ok, quiet, 'coarse C_ip0_i (angle)', ...
       ang(ref.coarse_C_ip0_i, c.coarse_C_ip0_i) * as, 'arcsec', '', tol.attitude_arcsec);
  [ok, rep.coarse_C_p_n] = line_(ok, quiet, 'coarse C_p_n (angle, pa_abg)', ...
       ang(ref.coarse_C_p_n, c.coarse_C_p_n) * as, 'arcsec', '', tol.attitude_arcsec);
  if ~isempty(c.coarse_C_p_n) && ~quiet
    d = pa_abg(ref.coarse_C_p_n, c.coarse_C_p_n) * as;
    printf('    (alpha beta gamma of Octave vs C++: %.3e %.3e %.3e arcsec)\n', d);
  end
  A = ref.coarse_history_abg_rad; B = c.coarse_history_abg_rad;
  if ~isequal(size(A), size(B))
    pr(quiet, 'coarse history: size %s (Octave) vs %s (C++)                             FAIL\n', ...
       mat2str(size(A)), mat2str(size(B)));
    ok = false; rep.coarse_history = Inf;
  elseif ~isequal(isnan(A), isnan(B))
    j = find(any(isnan(A) ~= isnan(B), 2), 1);
    pr(quiet, 'coarse history: NaN (degenerate) pattern differs, first at t = %.6g s   FAIL\n', ...
       tr.coarse_settings.history_t_s(j));
    ok = false; rep.coarse_history = Inf;
  else
    D = abs(A - B); D(isnan(D)) = 0;
    Dm = max(D, [], 2);
    sc = hist_sep_scale(tr);                 % sep(t_j) / sep(t_end), see header
    [w, j] = max(Dm .* sc);
    [wr, jr] = max(Dm);
    if isempty(w), w = 0; wr = 0; end
    [ok, rep.coarse_history] = line_(ok, quiet, 'coarse history abg x sep(t_j)/sep(T_c)', ...
         w * as, 'arcsec', at_t(tr.coarse_settings.history_t_s, j), tol.attitude_arcsec);
    rep.coarse_history_raw = wr * as;
    if ~quiet && ~isempty(jr)
      printf('    (raw, unscaled: worst %.3e arcsec at %s, allowed there %.3e; at T_c %.3e)\n', ...
             wr * as, at_t(tr.coarse_settings.history_t_s, jr), ...
             tol.attitude_arcsec / max(sc(jr), realmin), Dm(end) * as);
    end
  end

  % ---- fine ----
  E = numel(t);
  sz_ok = isequal(size(c.fine_C_c_n), size(ref.fine_C_c_n)) && isequal(size(c.fine_x), [E 9]) ...
          && isequal(size(c.fine_sigma), [E 9]) && isequal(size(c.fine_abg_rad), [E 3]) ...
          && numel(c.fine_t_s) == E;
  if ~sz_ok
    pr(quiet, 'fine: array sizes differ (Octave E = %d epochs)                           FAIL\n', E);
    ok = false; rep.fine_sizes = false;
    return;
  end
  [w, j] = max(abs(t - c.fine_t_s));
  [ok, rep.fine_t] = line_(ok, quiet, 'fine epoch times', w, 's', at_t(t, j), tol.time_s);
  % Fine attitudes: allowed difference at epoch k = max(tol.attitude_arcsec,
  % tol.state_sigma x the C++ posterior attitude sigma at k).  Early in the fine phase the
  % azimuth is resolved from level signals ~Omega_ie cos L t times smaller, so rounding is
  % amplified by ~1/(Omega_ie cos L t) (~800 at t = 20 s): measured 1.5-3e-6 arcsec at
  % t = 20-35 s on a 20 deg/s tilted-axis trace, the same between the Octave with expm and
  % with Rodrigues (--alt-numerics) as between Octave and C++.  The posterior sigma
  % carries exactly that conditioning; once converged the absolute 1e-6 arcsec applies.
  allow = max(tol.attitude_arcsec, tol.state_sigma * max(c.fine_sigma(:,1:3), [], 2) * as);
  a = zeros(E, 1);
  for k = 1:E, a(k) = ang(ref.fine_C_c_n(:,:,k), c.fine_C_c_n(:,:,k)); end
  [w, j] = max(a * as ./ allow);
  [ok, rep.fine_C_c_n] = line_(ok, quiet, 'fine C_c_n (angle / allowed)', w, 'ratio', ...
       at_t(t, j), 1.0);
  if ~quiet
    printf('    (worst angle %.3e arcsec at %s, allowed there %.3e; at the last epoch %.3e arcsec)\n', ...
           a(j) * as, at_t(t, j), allow(j), a(end) * as);
  end
  d = sqrt(sum((ref.fine_x(:,1:3) - c.fine_x(:,1:3)).^2, 2));
  [w, j] = max(d * as ./ allow);
  [ok, rep.fine_phi] = line_(ok, quiet, 'fine phi^ (before reset) / allowed', w, 'ratio', ...
       at_t(t, j), 1.0);
  % D_F^ and K_a0^ in units of the C++ posterior sigma of the same state and epoch
  for blk = {{'D_F^ total', 4:6, 'fine_D_F'}, {'K_a0^', 7:9, 'fine_K_a0'}}
    ii = blk{1}{2};
    r = abs(ref.fine_x(:,ii) - c.fine_x(:,ii)) ./ max(c.fine_sigma(:,ii), realmin);
    r(isnan(r)) = Inf;
    [m, jj] = max(r(:)); [jr, ax] = ind2sub(size(r), jj);
    [ok, rep.(blk{1}{3})] = line_(ok, quiet, sprintf('fine %s |diff|/posterior sigma', blk{1}{1}), ...
         m, 'sigma', sprintf('%s axis %d', at_t(t, jr), ax), tol.state_sigma);
    if ~quiet
      rel = abs(ref.fine_x(:,ii) - c.fine_x(:,ii)) ./ abs(c.fine_x(:,ii));
      printf('    (INFO: worst |diff| %.3e, worst plain relative %.3e: meaningless near zero crossings)\n', ...
             max(max(abs(ref.fine_x(:,ii) - c.fine_x(:,ii)))), max(rel(:)));
    end
  end
  if ~quiet
    printf(['    (why sigma units: two correct implementations differ by rounding amplified\n' ...
            '     by the filter''s conditioning, 1e-8..2e-7 sigma measured; a plain relative\n' ...
            '     test fails at zero crossings.  A real discrepancy is far larger: a 1e-7 m/s^2\n' ...
            '     bump of one sample moves D_F^ by 3.5e-3 sigma and K_a0^ by 4.5e-4 sigma, a\n' ...
            '     feedback sign error by ~1e7 sigma.  See reference/README.md)\n']);
  end
  [w, j, ax] = relmax(ref.fine_sigma, c.fine_sigma, realmin * ones(1, 9));
  [ok, rep.fine_sigma] = line_(ok, quiet, 'fine 1-sigma, 9 states (rel)', w, 'rel', ...
       sprintf('%s state %d', at_t(t, j), ax), tol.sigma_rel);
  [ok, rep] = aug_check(ok, rep, quiet, tr, ref, c, t, tol);
  A = ref.fine_abg_rad; B = c.fine_abg_rad;
  if ~isequal(isnan(A), isnan(B))
    pr(quiet, 'fine abg vs truth: NaN pattern differs                                  FAIL\n');
    ok = false; rep.fine_abg = Inf;
  else
    D = abs(A - B); D(isnan(D)) = 0;
    [w, j] = max(max(D, [], 2) * as ./ allow);
    [ok, rep.fine_abg] = line_(ok, quiet, 'fine abg vs truth / allowed', w, 'ratio', at_t(t, j), 1.0);
  end
end

function [ok, rep] = aug_check(ok, rep, quiet, tr, ref, c, t, tol)
  % Augmented states (fine_settings.augment): theta^ per block in units of the C++
  % posterior sigma of the same state and epoch (tol.state_sigma, as D_F^ and K_a0^),
  % their 1-sigma relative (tol.sigma_rel).  Nothing is printed for a 9-state trace.
  E = numel(t);
  if isfield(ref, 'fine_x_aug'), m = size(ref.fine_x_aug, 2); else, m = 0; end
  has_c = isfield(c, 'fine_x_aug') && size(c.fine_x_aug, 2) > 0;
  if m == 0 && ~has_c, return; end
  if ~has_c || ~isfield(c, 'fine_sigma_aug') || ~isequal(size(c.fine_x_aug), [E m]) ...
     || ~isequal(size(c.fine_sigma_aug), [E m]) || ~isequal(size(ref.fine_sigma_aug), [E m])
    if isfield(c, 'fine_x_aug'), sz = mat2str(size(c.fine_x_aug)); else, sz = 'missing'; end
    pr(quiet, 'fine augmented states: cpp.fine_x_aug %s, Octave [%d %d]              FAIL\n', ...
       sz, E, m);
    ok = false; rep.fine_aug_sizes = false;
    return;
  end
  if isfield(tr.fine_settings, 'augment')
    blk = pa_augment('layout', tr.fine_settings.augment);
  else
    blk = struct('id', {}, 'idx', {});
  end
  if isempty(blk) || blk(end).idx(end) ~= m
    blk = struct('id', 'augmented', 'idx', 1:m);     % no layout in the trace: one block
  end
  rep.fine_aug = struct();
  rep.fine_aug_x = 0;
  for b = 1:numel(blk)
    ii = blk(b).idx;
    r = abs(ref.fine_x_aug(:,ii) - c.fine_x_aug(:,ii)) ./ max(c.fine_sigma_aug(:,ii), realmin);
    r(isnan(r)) = Inf;
    [mx, jj] = max(r(:)); [jr, ax] = ind2sub(size(r), jj);
    [ok, rep.fine_aug.(blk(b).id)] = line_(ok, quiet, sprintf('aug %s |diff|/sigma', blk(b).id), ...
         mx, 'sigma', sprintf('%s comp %d', at_t(t, jr), ax), tol.state_sigma);
    rep.fine_aug_x = max(rep.fine_aug_x, mx);
    if ~quiet
      d = abs(ref.fine_x_aug(:,ii) - c.fine_x_aug(:,ii));
      rel = d ./ abs(c.fine_x_aug(:,ii));
      printf('    (INFO: worst |diff| %.3e, worst plain relative %.3e; |x^|/sigma at the end up to %.2g)\n', ...
             max(d(:)), max(rel(:)), max(abs(c.fine_x_aug(end,ii)) ./ c.fine_sigma_aug(end,ii)));
    end
  end
  [w, j, ax] = relmax(ref.fine_sigma_aug, c.fine_sigma_aug, realmin * ones(1, m));
  [ok, rep.fine_sigma_aug] = line_(ok, quiet, sprintf('fine 1-sigma, %d augmented (rel)', m), ...
       w, 'rel', sprintf('%s state %d', at_t(t, j), 9 + ax), tol.sigma_rel);
  if ~quiet && ax > 0
    b = find(arrayfun(@(z) any(z.idx == ax), blk), 1);
    printf('    (state %d = %s component %d)\n', 9 + ax, blk(b).id, find(blk(b).idx == ax));
  end
end

function sc = hist_sep_scale(tr)
  % sep(t_j)/sep(t_end): angle between the first reference direction of the solve
  % (epoch a for paper/triad, sample 1 for optimal) and r at t_j, over the same at T_c
  th = tr.coarse_settings.history_t_s(:);
  site = tr.site; f_n = [0; site.g_mps2; 0];
  if strcmp(tr.coarse_settings.solver, 'optimal')
    ta = tr.timing.torque_period_s;
  else
    ta = tr.coarse_settings.epoch_a_s;
  end
  ra = pa_C_i_n(ta, site)' * f_n;
  s_end = sep_(ra, pa_C_i_n(tr.timing.coarse_duration_s, site)' * f_n);
  sc = ones(numel(th), 1);
  for j = 1:numel(th)
    sc(j) = min(1, sep_(ra, pa_C_i_n(th(j), site)' * f_n) / s_end);
  end
end

function a = sep_(ra, rb)
  a = atan2(norm(cross(ra, rb)), ra' * rb);
end

function s = defaults(s, d)
  fn = fieldnames(d);
  for i = 1:numel(fn), if ~isfield(s, fn{i}), s.(fn{i}) = d.(fn{i}); end, end
end

function pr(quiet, varargin)
  if ~quiet, printf(varargin{:}); end
end

function a = ang(A, B)
  if isempty(A) || isempty(B) || ~isequal(size(A), size(B)), a = Inf; return; end
  a = norm(pa_logso3(A * B'));
  if any(isnan(A(:))) || any(isnan(B(:))), a = Inf; end
end

function s = at_t(t, j)
  if isempty(j) || j > numel(t), s = ''; else, s = sprintf('t = %.6g s', t(j)); end
end

function [w, j, ax] = relmax(a, b, fl)
  r = abs(a - b) ./ max(abs(b), fl);
  r(isnan(a) | isnan(b)) = Inf;
  r(isnan(a) & isnan(b)) = 0;
  [m, jj] = max(r, [], 1);
  [w, ax] = max(m);
  j = jj(ax);
  if isempty(w), w = 0; j = []; ax = 0; end
end

function [ok, w] = line_(ok, quiet, name, w, unit, where, tol)
  pass = w <= tol;
  if pass, st = 'PASS'; else, st = 'FAIL'; end
  if ~quiet
    printf('%-40s worst %10.3e %-6s %-24s tol %8.1e  %s\n', name, w, unit, where, tol, st);
  end
  ok = ok && pass;
end

%!shared tr
%! tr = pa_make_synthetic (struct ("total_s", 20, "seed", 2));
%!test
%! % the reference agrees exactly with itself
%! [ok, rep] = pa_crosscheck (tr, pa_run_reference (tr), [], true);
%! assert (ok); assert (rep.fine_C_c_n, 0);
%!test
%! % and fails for each perturbation of the Octave side
%! for p = {"accel_bump", "accel_sign", "feedback_sign", "cmd_bump", "coarse_bump"}
%!   [t2, o] = pa_perturb (tr, p{1});
%!   assert (! pa_crosscheck (tr, pa_run_reference (t2, o), [], true));
%! end
%!test
%! % a 1e-9 relative change of one sigma, or a missing NaN, is caught
%! ref = pa_run_reference (tr);
%! r2 = ref; r2.fine_sigma(3, 5) *= 1 + 3e-9;
%! assert (! pa_crosscheck (tr, r2, [], true));
%! r2 = ref; r2.coarse_history_abg_rad(1, :) = 0;
%! assert (! pa_crosscheck (tr, r2, [], true));
%! % a D_F^ or K_a0^ difference of 2e-6 posterior sigma at one epoch is caught, 5e-7 is not
%! for ii = [5 8]
%!   r2 = ref; r2.fine_x(7, ii) += 2e-6 * tr.cpp.fine_sigma(7, ii);
%!   assert (! pa_crosscheck (tr, r2, [], true));
%!   r2 = ref; r2.fine_x(7, ii) += 5e-7 * tr.cpp.fine_sigma(7, ii);
%!   assert (pa_crosscheck (tr, r2, [], true));
%! end
%! % the history tolerance is scaled by sep(t_end)/sep(t_j) only: a difference of
%! % 2e-6 arcsec at the window end is caught
%! r2 = ref; r2.coarse_history_abg_rad(end, 1) += 2e-6 / (180/pi*3600);
%! assert (! pa_crosscheck (tr, r2, [], true));
%!test
%! % augmented trace: agrees with itself; a 2e-6 posterior-sigma difference of one
%! % augmented estimate, a 3e-9 relative one of its sigma, or missing cpp fields fail
%! ta = pa_make_synthetic (struct ("total_s", 20, "seed", 2, "augment", "all"));
%! ref = pa_run_reference (ta);
%! [ok, rep] = pa_crosscheck (ta, ref, [], true);
%! assert (ok); assert (rep.fine_aug_x, 0); assert (rep.fine_sigma_aug, 0);
%! assert (isfield (rep.fine_aug, "drift_cross_terms"));
%! for ii = [2 17 36]
%!   r2 = ref; r2.fine_x_aug(7, ii) += 2e-6 * ta.cpp.fine_sigma_aug(7, ii);
%!   assert (! pa_crosscheck (ta, r2, [], true));
%!   r2 = ref; r2.fine_x_aug(7, ii) += 5e-7 * ta.cpp.fine_sigma_aug(7, ii);
%!   assert (pa_crosscheck (ta, r2, [], true));
%! end
%! r2 = ref; r2.fine_sigma_aug(4, 30) *= 1 + 3e-9;
%! assert (! pa_crosscheck (ta, r2, [], true));
%! t2 = ta; t2.cpp = rmfield (t2.cpp, "fine_x_aug");
%! assert (! pa_crosscheck (t2, ref, [], true));
%! t2 = ta; t2.cpp.fine_x_aug = zeros (10, 0);          % a 9-state C++ result
%! assert (! pa_crosscheck (t2, ref, [], true));
%! % a 9-state trace against an Octave result without augmented states: no aug lines
%! [ok, rep] = pa_crosscheck (tr, pa_run_reference (tr), [], true);
%! assert (ok); assert (! isfield (rep, "fine_aug"));
