% MAKE_SYNTHETIC_TRACE  Write a synthetic platalign-trace/1 file from the reference's own
%   truth (pa_make_synthetic), with the cpp section filled by this reference.
%
%   octave-cli --no-gui reference/make_synthetic_trace.m OUT.json [options]
%     --seed=N  --total=S (60)  --coarse=S (10)  --solver=paper|triad|optimal (optimal)
%     --sample=instantaneous|period_mean  --still  --feedback-drift  --rate=DEG_S (6)
%     --augment=all|ID,ID,...  augmented filter blocks (pa_augment; truth drawn from the
%                            sigmas of cases/full_error_model_augmented.json)
%     --aug-scale=X          those sigmas times X (1)
%     --cpp-variant=alt      fill cpp with expm/inv numerics (to measure the round-off-level
%                            agreement two independent implementations can reach)
%     --cpp-variant=svd      fill cpp with the plain SVD 'optimal' coarse solver, without the
%                            spec's two Gauss-Newton steps (shows its rounding sensitivity)
history_save(false);   % avoids Octave 7's 'ignoring const execution_exception' at exit
ms_args = argv();
ms_dir = fileparts(mfilename('fullpath'));
if isempty(ms_dir), ms_dir = fullfile(pwd(), 'reference'); end
addpath(ms_dir);
ms_out = ''; ms_o = struct(); ms_cpp = struct();
for ms_i = 1:numel(ms_args)
  ms_a = ms_args{ms_i};
  if any(regexp(ms_a, 'make_synthetic_trace\.m$')), continue; end
  ms_kv = regexp(ms_a, '^--([a-z_-]+)(?:=(.*))?$', 'tokens', 'once');
  if isempty(ms_kv)
    ms_out = ms_a; continue;
  end
  ms_k = strrep(ms_kv{1}, '-', '_');
  if numel(ms_kv) > 1, ms_v = ms_kv{2}; else, ms_v = ''; end
  switch ms_k
    case {'seed', 'total', 'coarse', 'rate'}
      ms_map = struct('seed', 'seed', 'total', 'total_s', 'coarse', 'coarse_s', 'rate', 'rate_deg_s');
      ms_o.(ms_map.(ms_k)) = str2double(ms_v);
    case {'solver', 'sample'}
      ms_o.(ms_k) = ms_v;
    case 'still'
      ms_o.still = true;
    case 'feedback_drift'
      ms_o.feedback_drift = true;
    case 'augment'
      ms_o.augment = ms_v;
    case 'aug_scale'
      ms_o.aug_scale = str2double(ms_v);
    case 'cpp_variant'
      if strcmp(ms_v, 'alt'), ms_cpp.alt_numerics = true;
      elseif strcmp(ms_v, 'svd'), ms_cpp.gn_steps = 0;
      else, fprintf(stderr, 'unknown cpp variant %s\n', ms_v); exit(2); end
    otherwise
      fprintf(stderr, 'make_synthetic_trace: unknown option %s\n', ms_a); exit(2);
  end
end
if isempty(ms_out)
  fprintf(stderr, 'usage: octave-cli --no-gui reference/make_synthetic_trace.m OUT.json [options]\n');
  exit(2);
end
ms_o.cpp_opts = ms_cpp;
ms_tr = pa_make_synthetic(ms_o);
pa_write_trace(ms_tr, ms_out);
printf('wrote %s: %d samples, %d fine epochs, solver %s, sample %s\n', ms_out, ...
       numel(ms_tr.samples.t_s), numel(ms_tr.truth.fine_t_s), ms_tr.coarse_settings.solver, ...
       ms_tr.accelerometer.sample);
