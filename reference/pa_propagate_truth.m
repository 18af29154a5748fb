function [C_p_n, C_p_i] = pa_propagate_truth(C_p_n0, w_ip_p, T, site)
% PA_PROPAGATE_TRUTH  Truth attitude for a piecewise-constant inertial platform rate
%   (spec docs/algorithm.md §4): C_p_i_dot = C_p_i [w_ip_p x], solved exactly per period
%   as a product of exponentials, C_p_i(t_k) = C_p_i(t_{k-1}) exp([w_ip_p,k x] T),
%   C_p_i(0) = C_n_i(0) C_p_n(0);  C_p_n(t_k) = C_i_n(t_k) C_p_i(t_k)  (paper Eq 1, 4).
%   w_ip_p: Kx3 (row k = rate over period k).  Returns 3x3xK at t_k = k T, k = 1..K.
  K = size(w_ip_p, 1);
  C_p_i = zeros(3, 3, K);
  C_p_n = zeros(3, 3, K);
  C = pa_C_i_n(0, site)' * C_p_n0;
  C_i_n = pa_C_i_n((1:K)' * T, site);
  for k = 1:K
    C = C * pa_expso3(w_ip_p(k,:)' * T);
    C_p_i(:,:,k) = C;
    C_p_n(:,:,k) = C_i_n(:,:,k) * C;
  end
end

%!shared site
%! site = struct ("latitude_rad", 0.5, "longitude_rad", 2, "omega_ie_rad_per_s", 7.292115e-5);
%!test
%! % still platform: C_p_n(t) = C_i_n(t) C_n_i(0) C_p_n(0)
%! C0 = pa_expso3 ([0.02; 1.3; -0.04]);
%! C = pa_propagate_truth (C0, zeros (50, 3), 0.1, site);
%! assert (C(:,:,50), pa_C_i_n (5, site) * pa_C_i_n (0, site)' * C0, 1e-15);
%!test
%! % constant rate about a fixed axis: closed form exp([w x] t)
%! C0 = pa_expso3 ([0.1; -0.3; 0.2]); w = [0.01, 0.1, -0.05];
%! [~, Ci] = pa_propagate_truth (C0, repmat (w, 100, 1), 0.1, site);
%! assert (Ci(:,:,100), pa_C_i_n (0, site)' * C0 * expm (pa_skew (w * 10)), 1e-13);
%!test
%! % the platform frame rate seen in n includes the earth rate
%! C0 = eye (3);
%! C = pa_propagate_truth (C0, zeros (1, 3), 1, site);
%! assert (norm (pa_logso3 (C(:,:,1))), 7.292115e-5, 1e-15);
