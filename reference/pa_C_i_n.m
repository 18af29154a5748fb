function C_i_n = pa_C_i_n(t, site)
% PA_C_I_N  Inertial-to-navigation DCM C_i_n(t) = C_e_n C_i_e(t), paper Eq 4
%   (spec docs/algorithm.md §1).  site: struct with latitude_rad, longitude_rad,
%   omega_ie_rad_per_s.  t may be a vector: result 3x3xnumel(t).
  C_e_n = pa_C_e_n(site.latitude_rad, site.longitude_rad);
  C_i_e = pa_C_i_e(t, site.omega_ie_rad_per_s);
  n = size(C_i_e, 3);
  C_i_n = zeros(3, 3, n);
  for k = 1:n
    C_i_n(:,:,k) = C_e_n * C_i_e(:,:,k);
  end
end

%!shared site
%! site = struct ("latitude_rad", 28.2*pi/180, "longitude_rad", 112.9*pi/180, ...
%!                "omega_ie_rad_per_s", 7.292115e-5);
%!test
%! C = pa_C_i_n ([0; 100; 5000], site);
%! for k = 1:3, assert (C(:,:,k)*C(:,:,k)', eye (3), 1e-15); end
%! % the earth axis (i z) is fixed in n: [cos L, sin L, 0]
%! L = site.latitude_rad;
%! for k = 1:3, assert (C(:,:,k)*[0;0;1], [cos(L); sin(L); 0], 1e-15); end
%!test
%! % r_i(t) = C_n_i f_n traces a cone of half-angle 90 deg - L about i z
%! L = site.latitude_rad; t = linspace (0, 86164, 17);
%! C = pa_C_i_n (t, site);
%! for k = 1:numel (t)
%!   r = C(:,:,k)' * [0; 9.79; 0];
%!   assert (acos (r(3)/norm (r)), pi/2 - L, 1e-12);
%! end
%!test
%! % after one sidereal day the frame returns to itself
%! Tsid = 2*pi / site.omega_ie_rad_per_s;
%! assert (pa_C_i_n (Tsid, site), pa_C_i_n (0, site), 1e-14);
