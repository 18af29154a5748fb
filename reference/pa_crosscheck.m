function [ok, rep] = pa_crosscheck(tr, ref, tol, quiet)
% PA_CROSSCHECK  Compare the Octave reference results `ref` (from pa_run_reference) with
%   the trace's `cpp` section (spec docs/algorithm.md §7).  Prints the worst difference of
%   each category and where it occurs; ok = all within tolerance.
%
%   Categories and metrics:
%     attitudes (coarse C_ip0_i, coarse C_p_n, fine C_c_n): angle |log(A B')| [arcsec]
%     coarse history and fine alpha/beta/gamma vs truth: max |difference| [arcsec]
%     fine phi^ (before reset): |difference| [arcsec]
%     fine D_F^ and K_a0^: |a - b| / max(|b|, floor), floor = 1e-3 x the state's prior
%       sigma sqrt(P0(i,i)).  The estimates pass through zero, where a pure relative
%       difference is meaningless; 1e-3 sigma is far below anything physically relevant,
%       so near zero the check becomes an absolute one of tol x 1e-3 sigma.
%     fine sigma (sqrt diag P): |a - b| / |b|
%   tol: struct attitude_arcsec (1e-6), state_rel (1e-9), sigma_rel (1e-9), time_s (1e-9).
  if nargin < 3 || isempty(tol), tol = struct(); end
  if nargin < 4, quiet = false; end
  tol = defaults(tol, struct('attitude_arcsec', 1e-6, 'state_rel', 1e-9, ...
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
  P0 = tr.fine_settings.P0;
  floor_D = max(1e-3 * sqrt(diag(P0(4:6,4:6)))', realmin);
  floor_K = max(1e-3 * sqrt(diag(P0(7:9,7:9)))', realmin);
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
    [w, j] = max(max(D, [], 2));
    [ok, rep.coarse_history] = line_(ok, quiet, 'coarse history abg', w * as, 'arcsec', ...
         at_t(tr.coarse_settings.history_t_s, j), tol.attitude_arcsec);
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
  a = zeros(E, 1);
  for k = 1:E, a(k) = ang(ref.fine_C_c_n(:,:,k), c.fine_C_c_n(:,:,k)); end
  [w, j] = max(a);
  [ok, rep.fine_C_c_n] = line_(ok, quiet, 'fine C_c_n (angle)', w * as, 'arcsec', ...
       at_t(t, j), tol.attitude_arcsec);
  d = sqrt(sum((ref.fine_x(:,1:3) - c.fine_x(:,1:3)).^2, 2));
  [w, j] = max(d);
  [ok, rep.fine_phi] = line_(ok, quiet, 'fine phi^ (before reset)', w * as, 'arcsec', ...
       at_t(t, j), tol.attitude_arcsec);
  [w, j, ax] = relmax(ref.fine_x(:,4:6), c.fine_x(:,4:6), floor_D);
  [ok, rep.fine_D_F] = line_(ok, quiet, sprintf('fine D_F^ total (rel, floor %.2g rad/s)', floor_D(1)), ...
       w, 'rel', sprintf('%s axis %d', at_t(t, j), ax), tol.state_rel);
  [w, j, ax] = relmax(ref.fine_x(:,7:9), c.fine_x(:,7:9), floor_K);
  [ok, rep.fine_K_a0] = line_(ok, quiet, sprintf('fine K_a0^ (rel, floor %.2g m/s^2)', floor_K(1)), ...
       w, 'rel', sprintf('%s axis %d', at_t(t, j), ax), tol.state_rel);
  if ~quiet
    % INFO: state differences in units of the filter's own posterior 1-sigma
    for blk = {{'D_F^', 4:6}, {'K_a0^', 7:9}}
      ii = blk{1}{2};
      r = abs(ref.fine_x(:,ii) - c.fine_x(:,ii)) ./ c.fine_sigma(:,ii);
      [m, jj] = max(r(:)); [jr, ~] = ind2sub(size(r), jj);
      printf('%-40s       %10.3e %-6s %-24s                 INFO\n', ...
             sprintf('fine %s |diff| / posterior sigma', blk{1}{1}), m, '', at_t(t, jr));
    end
  end
  [w, j, ax] = relmax(ref.fine_sigma, c.fine_sigma, realmin * ones(1, 9));
  [ok, rep.fine_sigma] = line_(ok, quiet, 'fine 1-sigma, 9 states (rel)', w, 'rel', ...
       sprintf('%s state %d', at_t(t, j), ax), tol.sigma_rel);
  A = ref.fine_abg_rad; B = c.fine_abg_rad;
  if ~isequal(isnan(A), isnan(B))
    pr(quiet, 'fine abg vs truth: NaN pattern differs                                  FAIL\n');
    ok = false; rep.fine_abg = Inf;
  else
    D = abs(A - B); D(isnan(D)) = 0;
    [w, j] = max(max(D, [], 2));
    [ok, rep.fine_abg] = line_(ok, quiet, 'fine abg vs truth', w * as, 'arcsec', at_t(t, j), ...
         tol.attitude_arcsec);
  end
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
