% CROSSCHECK  Cross-check a platalign-trace/1 file against the Octave reference.
%
%   octave-cli --no-gui reference/crosscheck.m TRACE.json [--perturb=NAME] [options]
%
%   Reads the trace (pa_read_trace), optionally perturbs the Octave side (pa_perturb: none,
%   accel_bump, accel_sign, feedback_sign, cmd_bump, coarse_bump), runs pa_coarse and
%   pa_fine on the trace's samples and settings (pa_run_reference), compares with the
%   trace's cpp section (pa_crosscheck) and runs the independent truth checks on the
%   unperturbed trace (pa_truthcheck).  Exit 0 if everything is within tolerance, else 1.
%
%   Options:
%     --perturb=NAME        see above (a perturbed run must FAIL)
%     --phi-rate=cmd        use w_cmd only (not w_cmd + d_fb) in Phi/Gamma (spec ambiguity)
%     --alt-numerics        expm/inv instead of Rodrigues/mrdivide on the Octave side
%     --no-truth            skip the truth checks
%     --tol-sigma=auto      1-sigma tolerance = 10 x the reference's own disagreement
%                           under other rounding (expm/inv), floor 1e-9 (augmented
%                           trace: the augmented 1-sigma values included)
%     --tol-attitude=X --tol-state=X --tol-sigma=X   override tolerances (arcsec,
%                           posterior sigma, rel)
%
%   Exit status: 0 all checks pass, 1 a check failed (the only "detected" status for the
%   perturbation tests), 2 usage error, 3 an Octave error while running (a crash is never
%   reported as 1).
history_save(false);   % Octave 7: avoids 'error: ignoring const execution_exception&
                       % while preparing to exit' (failed history write at exit)
cc_args = argv();
cc_dir = fileparts(mfilename('fullpath'));
if isempty(cc_dir), cc_dir = fullfile(pwd(), 'reference'); end
addpath(cc_dir);
cc_sigma_auto = false;
cc_file = ''; cc_perturb = 'none'; cc_opts = struct(); cc_truth = true; cc_tol = struct();
for cc_i = 1:numel(cc_args)
  cc_a = cc_args{cc_i};
  if strncmp(cc_a, '--perturb=', 10)
    cc_perturb = cc_a(11:end);
  elseif strncmp(cc_a, '--phi-rate=', 11)
    cc_opts.phi_rate = cc_a(12:end);
  elseif strcmp(cc_a, '--alt-numerics')
    cc_opts.alt_numerics = true;
  elseif strcmp(cc_a, '--no-truth')
    cc_truth = false;
  elseif strncmp(cc_a, '--tol-attitude=', 15)
    cc_tol.attitude_arcsec = str2double(cc_a(16:end));
  elseif strncmp(cc_a, '--tol-state=', 12)
    cc_tol.state_sigma = str2double(cc_a(13:end));
  elseif strcmp(cc_a, '--tol-sigma=auto')
    cc_sigma_auto = true;
  elseif strncmp(cc_a, '--tol-sigma=', 12)
    cc_tol.sigma_rel = str2double(cc_a(13:end));
  elseif cc_a(1) ~= '-' && isempty(cc_file) && ~strcmp(cc_a, mfilename('fullpath')) ...
         && isempty(regexp(cc_a, 'crosscheck\.m$', 'once'))
    cc_file = cc_a;
  else
    fprintf(stderr, 'crosscheck: unknown argument %s\n', cc_a); exit(2);
  end
end
if isempty(cc_file)
  fprintf(stderr, 'usage: octave-cli --no-gui reference/crosscheck.m TRACE.json [--perturb=NAME]\n');
  exit(2);
end
try
  cc_tr = pa_read_trace(cc_file);
  [cc_trp, cc_opts, cc_what] = pa_perturb(cc_tr, cc_perturb, cc_opts);
  printf('crosscheck %s  (case %s, seed %g, run %g; solver %s, sample %s, feedback_drift %d)\n', ...
         cc_file, cc_tr.case_name, cc_tr.seed, cc_tr.run_index, cc_tr.coarse_settings.solver, ...
         cc_tr.accelerometer.sample, cc_tr.fine_settings.feedback_drift);
  printf('Octave side: %s\n', cc_what);
  cc_ref = pa_run_reference(cc_trp, cc_opts);
  if cc_sigma_auto
    % --tol-sigma=auto: the filter 1-sigma values of a torqued run are sensitive to
    % rounding (P of the weakly observable directions moves ~1e-8..1e-7 relative for
    % 1-ulp changes of its inputs).  Calibrate on the reference itself: rerun it with
    % other rounding (expm/inv instead of Rodrigues/mrdivide) and require the C++ to
    % agree with the reference within 10x that self-disagreement (floor 1e-9).
    cc_alt = cc_opts; cc_alt.alt_numerics = true;
    cc_refalt = pa_run_reference(cc_trp, cc_alt);
    cc_self = max(max(abs(cc_refalt.fine_sigma - cc_ref.fine_sigma) ./ abs(cc_ref.fine_sigma)));
    if ~isempty(cc_ref.fine_sigma_aug)      % augmented filter: its 1-sigma values too
      cc_self = max(cc_self, max(max(abs(cc_refalt.fine_sigma_aug - cc_ref.fine_sigma_aug) ...
                                     ./ abs(cc_ref.fine_sigma_aug))));
    end
    cc_tol.sigma_rel = max(1e-9, 10 * cc_self);
    printf('1-sigma tolerance (auto): reference vs itself with other rounding %.3e rel -> tol %.3e\n', ...
           cc_self, cc_tol.sigma_rel);
  end
  printf('--- Octave reference vs cpp section ---\n');
  cc_ok = pa_crosscheck(cc_tr, cc_ref, cc_tol);
  if cc_truth
    printf('--- independent truth checks ---\n');
    cc_ok = pa_truthcheck(cc_tr) && cc_ok;
  end
  if cc_ok
    printf('crosscheck: PASS\n');
  else
    printf('crosscheck: FAIL\n');
  end
catch cc_err
  fprintf(stderr, 'crosscheck: ERROR (not a check failure): %s\n', cc_err.message);
  for cc_s = cc_err.stack(:)'
    fprintf(stderr, '  at %s line %d\n', cc_s.name, cc_s.line);
  end
  exit(3);
end
exit(double(~cc_ok));
