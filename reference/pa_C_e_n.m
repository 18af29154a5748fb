function C_e_n = pa_C_e_n(L, lambda)
% PA_C_E_N  Earth-to-navigation DCM, paper Eq 2 (spec docs/algorithm.md §1); n = N-U-E.
%   L latitude [rad], lambda longitude [rad].
  sL = sin(L); cL = cos(L); sl = sin(lambda); cl = cos(lambda);
  C_e_n = [ -sL*cl, -sL*sl, cL;
             cL*cl,  cL*sl, sL;
            -sl,     cl,    0  ];
end

%!test
%! L = 28.2*pi/180; lam = 112.9*pi/180; C = pa_C_e_n (L, lam);
%! assert (C*C', eye (3), 1e-15); assert (det (C), 1, 1e-15);
%! % earth axis (e z) in n: north component cos L, up component sin L, east 0
%! assert (C*[0;0;1], [cos(L); sin(L); 0], 1e-15);
%!test
%! % at (L, lambda) = (0, 0): up = e x-axis, east = e y-axis, north = e z-axis
%! C = pa_C_e_n (0, 0);
%! assert (C'*[0;1;0], [1;0;0], 1e-15); assert (C'*[0;0;1], [0;1;0], 1e-15);
%! assert (C'*[1;0;0], [0;0;1], 1e-15);
%!test
%! % up direction = geodetic position unit vector (cos L cos lam, cos L sin lam, sin L)
%! L = -0.7; lam = 2.1; C = pa_C_e_n (L, lam);
%! assert (C'*[0;1;0], [cos(L)*cos(lam); cos(L)*sin(lam); sin(L)], 1e-15);
