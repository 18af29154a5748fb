function C = pa_expso3(phi)
% PA_EXPSO3  Rodrigues exponential exp([phi x]) (spec docs/algorithm.md §2).
%   C = I + A [phi x] + B [phi x]^2,  A = sin(th)/th,  B = (1-cos(th))/th^2, th = |phi|.
%   B is evaluated as 2 sin^2(th/2)/th^2 (no cancellation); series for th < 1e-4
%   (truncation error < th^6/5040 < 1e-27).
  phi = phi(:);
  th2 = phi' * phi;
  th = sqrt(th2);
  if th < 1e-4
    A = 1 - th2/6 + th2^2/120;
    B = 0.5 - th2/24 + th2^2/720;
  else
    A = sin(th) / th;
    B = 2 * sin(th/2)^2 / th2;
  end
  K = pa_skew(phi);
  C = eye(3) + A*K + B*(K*K);
end

%!test
%! % against the matrix exponential, several magnitudes (series and closed-form branches)
%! u = [0.48; -0.6; 0.64];
%! for th = [0, 1e-9, 1e-5, 9.99e-5, 1.0001e-4, 1e-2, 0.5, 2, 3.1]
%!   assert (pa_expso3 (th*u), expm (pa_skew (th*u)), 1e-14);
%! end
%!test
%! % orthonormal, det +1, rotates about its own axis
%! phi = [0.2; -1.1; 0.7]; C = pa_expso3 (phi);
%! assert (C'*C, eye (3), 1e-14); assert (det (C), 1, 1e-14);
%! assert (C*phi, phi, 1e-14);
%!test
%! % active rotation by 90 deg about z maps x to y
%! assert (pa_expso3 ([0 0 pi/2]) * [1;0;0], [0;1;0], 1e-15);
