function [cpp, co, fo] = pa_run_reference(tr, opts)
% PA_RUN_REFERENCE  Run the Octave reference (pa_coarse, spec §5; pa_fine, spec §6) on a
%   trace struct and return the results laid out like the trace's 'cpp' section (§7):
%   coarse_C_ip0_i, coarse_C_p_n, coarse_history_abg_rad [Jx3], fine_t_s [E],
%   fine_C_c_n [3x3xE], fine_x [Ex9], fine_sigma [Ex9], fine_abg_rad [Ex3],
%   fine_x_aug [Exm], fine_sigma_aug [Exm] (augmented filter; E x 0 for the 9-state one).
%   opts is passed to both (feedback_sign, phi_rate, alt_numerics, gn_steps).
  if nargin < 2, opts = struct(); end
  truth = []; hist_truth = [];
  if isfield(tr, 'truth')
    truth = tr.truth;
    if isfield(truth, 'coarse_C_p_n'), hist_truth = truth.coarse_C_p_n; end
    if ~isfield(truth, 'fine_C_p_n') || isempty(truth.fine_C_p_n), truth = []; end
  end
  mode = tr.accelerometer.sample;
  co = pa_coarse(tr.samples, tr.site, tr.timing, tr.coarse_settings, mode, hist_truth, opts);
  fo = pa_fine(tr.samples, tr.site, tr.timing, tr.fine_settings, mode, co.C_c_i, truth, opts);
  cpp = struct('coarse_C_ip0_i', co.C_ip0_i, 'coarse_C_p_n', co.C_p_n, ...
               'coarse_history_abg_rad', co.history_abg, 'fine_t_s', fo.t, ...
               'fine_C_c_n', fo.C_c_n, 'fine_x', fo.x, 'fine_sigma', fo.sigma, ...
               'fine_abg_rad', fo.abg, 'fine_x_aug', fo.x_aug, 'fine_sigma_aug', fo.sigma_aug);
end

%!test
%! tr = pa_make_synthetic (struct ("fill_cpp", false, "total_s", 15));
%! cpp = pa_run_reference (tr);
%! assert (size (cpp.fine_C_c_n), [3 3 5]);
%! assert (size (cpp.fine_x), [5 9]);
%! assert (size (cpp.fine_x_aug), [5 0]); assert (size (cpp.fine_sigma_aug), [5 0]);
%! assert (size (cpp.coarse_history_abg_rad), [11 3]);
%! assert (cpp.fine_t_s, (11:15)');
%! % coarse azimuth within a few hundred arcsec, fine level errors of arcsec order
%! assert (abs (cpp.coarse_history_abg_rad(end, 2)) < 1e-3);
%! assert (all (abs (cpp.fine_abg_rad(end, [1 3])) < 2e-5));
%! % the wrong feedback sign changes the result
%! cpp2 = pa_run_reference (tr, struct ("feedback_sign", -1));
%! assert (norm (cpp2.fine_abg_rad(end,:) - cpp.fine_abg_rad(end,:)) > 1e-7);
