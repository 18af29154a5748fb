function C_i_e = pa_C_i_e(t, omega_ie)
% PA_C_I_E  Inertial-to-earth DCM, paper Eq 3 (spec docs/algorithm.md §1),
%   theta = omega_ie*(t - t0), t0 = 0.  omega_ie defaults to 7.292115e-5 rad/s.
%   t may be a vector: the result is then 3x3xnumel(t).
  if nargin < 2, omega_ie = 7.292115e-5; end
  t = t(:);
  n = numel(t);
  th = omega_ie * t;
  c = reshape(cos(th), 1, 1, n); s = reshape(sin(th), 1, 1, n);
  C_i_e = zeros(3, 3, n);
  C_i_e(1,1,:) = c;  C_i_e(1,2,:) = s;
  C_i_e(2,1,:) = -s; C_i_e(2,2,:) = c;
  C_i_e(3,3,:) = 1;
end

%!test
%! assert (pa_C_i_e (0), eye (3));
%! w = 7.292115e-5; t = 1234.5; C = pa_C_i_e (t, w);
%! % a point fixed in i at the e x-axis at t0 appears rotated by -theta in e
%! assert (C*[1;0;0], [cos(w*t); -sin(w*t); 0], 1e-15);
%! assert (C*C', eye (3), 1e-15);
%!test
%! % equals the passive rotation exp(-theta [z x])
%! w = 7.292115e-5; t = [0; 10; 3600];
%! C = pa_C_i_e (t, w);
%! for k = 1:3
%!   assert (C(:,:,k), expm (pa_skew ([0 0 -w*t(k)])), 1e-15);
%! end
