function [mats, rows, vecs] = pa_trace_schema()
% PA_TRACE_SCHEMA  Array kinds of the platalign-trace/1 keys (spec docs/algorithm.md §7).
%   mats: lists of 3x3 matrices (JSON N x 3 x 3, Octave 3x3xN, C(:,:,k) = matrix k)
%   rows: matrices / lists of vectors (JSON array of rows, Octave rows x cols)
%   vecs: 1-D arrays (Octave column vectors)
%   Names are 'section.key'.
  mats = {'truth.coarse_C_p_n', 'truth.fine_C_p_n', 'cpp.fine_C_c_n'};
  rows = {'samples.w_cmd_rad_per_s', 'samples.f_p_mps2', 'fine_settings.P0', ...
          'fine_settings.R', 'truth.C_p_n_t0', 'truth.f_p_clean_mps2', ...
          'cpp.coarse_C_ip0_i', 'cpp.coarse_C_p_n', 'cpp.coarse_history_abg_rad', ...
          'cpp.fine_x', 'cpp.fine_sigma', 'cpp.fine_abg_rad'};
  vecs = {'samples.t_s', 'coarse_settings.history_t_s', 'truth.coarse_t_s', ...
          'truth.fine_t_s', 'truth.D_F_rad_per_s', 'truth.K_a0_mps2', 'cpp.fine_t_s'};
end

%!test
%! [m, r, v] = pa_trace_schema ();
%! assert (numel (unique ([m, r, v])), numel ([m, r, v]));
%! assert (any (strcmp (m, "cpp.fine_C_c_n")));
