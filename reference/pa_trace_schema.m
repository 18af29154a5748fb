function [mats, rows, vecs, lists] = pa_trace_schema()
% PA_TRACE_SCHEMA  Array kinds of the platalign-trace/1 keys (spec docs/algorithm.md §7).
%   mats: lists of 3x3 matrices (JSON N x 3 x 3, Octave 3x3xN, C(:,:,k) = matrix k)
%   rows: matrices / lists of vectors (JSON array of rows, Octave rows x cols)
%   vecs: 1-D arrays (Octave column vectors)
%   lists: lists of E vectors of one length m that may be 0 (augmented filter: JSON
%          [[], [], ...] for a 9-state trace), Octave E x m (E x 0 when m = 0)
%   fine_settings.augment (a list of objects {id, size, x0, sigma}) is normalised by
%   pa_read_trace itself (struct array, x0 and sigma columns).
%   Names are 'section.key'.
  mats = {'truth.coarse_C_p_n', 'truth.fine_C_p_n', 'cpp.fine_C_c_n'};
  rows = {'samples.w_cmd_rad_per_s', 'samples.f_p_mps2', 'fine_settings.P0', ...
          'fine_settings.R', 'truth.C_p_n_t0', 'truth.f_p_clean_mps2', ...
          'cpp.coarse_C_ip0_i', 'cpp.coarse_C_p_n', 'cpp.coarse_history_abg_rad', ...
          'cpp.fine_x', 'cpp.fine_sigma', 'cpp.fine_abg_rad'};
  vecs = {'samples.t_s', 'coarse_settings.history_t_s', 'truth.coarse_t_s', ...
          'truth.fine_t_s', 'truth.D_F_rad_per_s', 'truth.K_a0_mps2', 'cpp.fine_t_s', ...
          'truth.augmented'};
  lists = {'cpp.fine_x_aug', 'cpp.fine_sigma_aug'};
end

%!test
%! [m, r, v, l] = pa_trace_schema ();
%! assert (numel (unique ([m, r, v, l])), numel ([m, r, v, l]));
%! assert (any (strcmp (l, "cpp.fine_x_aug")) && any (strcmp (v, "truth.augmented")));
%! assert (any (strcmp (m, "cpp.fine_C_c_n")));
