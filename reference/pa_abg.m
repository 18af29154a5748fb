function abg = pa_abg(C_est, C_true)
% PA_ABG  Attitude error metric, n side (spec docs/algorithm.md §2):
%   delta = log(C_est * C_true'), so C_est = exp([delta x]) C_true;
%   alpha, beta, gamma = delta(1), delta(2), delta(3) = delta_N, delta_U (azimuth), delta_E.
%   C_est, C_true: 3x3 or 3x3xN.  Returns 1x3 (N = 1) or Nx3 rows [alpha beta gamma] in rad.
  n = size(C_est, 3);
  abg = zeros(n, 3);
  for k = 1:n
    abg(k, :) = pa_logso3(C_est(:,:,k) * C_true(:,:,k)')';
  end
end

%!test
%! C = pa_expso3 ([0.3; -1; 2]);
%! d = [2e-6; -5e-5; 1e-6];
%! assert (pa_abg (pa_expso3 (d) * C, C), d', 1e-15);
%!test
%! % an azimuth error (rotation about U = n y) shows up in beta only
%! C = pa_expso3 ([0.1; 0.2; 0.3]);
%! abg = pa_abg (pa_expso3 ([0; 1e-4; 0]) * C, C);
%! assert (abg, [0, 1e-4, 0], 1e-15);
%!test
%! % vectorised form
%! C = cat (3, eye (3), pa_expso3 ([0; 0; 0.01]));
%! assert (pa_abg (C, cat (3, eye (3), eye (3))), [0 0 0; 0 0 0.01], 1e-15);
