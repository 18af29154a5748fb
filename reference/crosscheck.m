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
%     --optimal-refine      polish the 'optimal' coarse SVD with Gauss-Newton (not the spec)
%     --alt-numerics        expm/inv instead of Rodrigues/mrdivide on the Octave side
%     --no-truth            skip the truth checks
%     --tol-attitude=X --tol-state=X --tol-sigma=X   override tolerances (arcsec, rel, rel)
cc_args = argv();
cc_dir = fileparts(mfilename('fullpath'));
if isempty(cc_dir), cc_dir = fullfile(pwd(), 'reference'); end
addpath(cc_dir);
cc_file = ''; cc_perturb = 'none'; cc_opts = struct(); cc_truth = true; cc_tol = struct();
for cc_i = 1:numel(cc_args)
  cc_a = cc_args{cc_i};
  if strncmp(cc_a, '--perturb=', 10)
    cc_perturb = cc_a(11:end);
  elseif strncmp(cc_a, '--phi-rate=', 11)
    cc_opts.phi_rate = cc_a(12:end);
  elseif strcmp(cc_a, '--optimal-refine')
    cc_opts.optimal_refine = true;
  elseif strcmp(cc_a, '--alt-numerics')
    cc_opts.alt_numerics = true;
  elseif strcmp(cc_a, '--no-truth')
    cc_truth = false;
  elseif strncmp(cc_a, '--tol-attitude=', 15)
    cc_tol.attitude_arcsec = str2double(cc_a(16:end));
  elseif strncmp(cc_a, '--tol-state=', 12)
    cc_tol.state_rel = str2double(cc_a(13:end));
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
cc_tr = pa_read_trace(cc_file);
[cc_trp, cc_opts, cc_what] = pa_perturb(cc_tr, cc_perturb, cc_opts);
printf('crosscheck %s  (case %s, seed %g, run %g; solver %s, sample %s, feedback_drift %d)\n', ...
       cc_file, cc_tr.case_name, cc_tr.seed, cc_tr.run_index, cc_tr.coarse_settings.solver, ...
       cc_tr.accelerometer.sample, cc_tr.fine_settings.feedback_drift);
printf('Octave side: %s\n', cc_what);
cc_ref = pa_run_reference(cc_trp, cc_opts);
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
exit(~cc_ok);
