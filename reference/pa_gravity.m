function g = pa_gravity(L, h)
% PA_GRAVITY  WGS-84 Somigliana normal gravity with second-order free-air height
%   correction (spec docs/algorithm.md §1):
%   g = ge (1 + k s^2)/sqrt(1 - e2 s^2) * (1 - 2h/a (1 + f + m - 2 f s^2) + 3 h^2/a^2),
%   s = sin L.  L [rad], h [m] (default 0).  Vectorised over L, h.
  if nargin < 2, h = 0; end
  ge = 9.7803253359; k = 0.00193185265241; e2 = 6.69437999013e-3;
  a = 6378137; f = 1/298.257223563; m = 0.00344978650684;
  s2 = sin(L).^2;
  g = ge .* (1 + k.*s2) ./ sqrt(1 - e2.*s2) ...
      .* (1 - 2.*h./a .* (1 + f + m - 2.*f.*s2) + 3.*h.^2./a.^2);
end

%!test
%! assert (pa_gravity (0, 0), 9.7803253359, 1e-9);
%! assert (pa_gravity (pi/2, 0), 9.8321849378, 1e-9);
%! assert (pa_gravity (-pi/2, 0), 9.8321849378, 1e-9);
%!test
%! % free-air gradient at the equator ~ -3.086e-6 s^-2
%! dg = (pa_gravity (0, 100) - pa_gravity (0, 0)) / 100;
%! assert (dg, -3.086e-6, 0.005e-6);
%!test
%! % second-order term: g(h) - linear part = ge*3h^2/a^2
%! h = 1e4; ge = 9.7803253359; a = 6378137; f = 1/298.257223563; m = 0.00344978650684;
%! lin = ge * (1 - 2*h/a*(1 + f + m));
%! assert (pa_gravity (0, h) - lin, ge*3*h^2/a^2, 1e-12);
