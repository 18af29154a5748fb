function [Phi, Gamma, A] = pa_phi_gamma(w, T)
% PA_PHI_GAMMA  Exact discretisation of the fine-alignment error dynamics over one
%   torque period (paper Eq 18/20; spec docs/algorithm.md §6):
%     phi_dot = -[w x] phi + D_F,  D_F_dot = 0,  K_a0_dot = 0,  w constant over T.
%   A     = exp(-[w x] T)
%   Gamma = int_0^T exp(-[w x] s) ds
%         = T I - (1 - cos th)/|w|^2 [w x] + (th - sin th)/|w|^3 [w x]^2,  th = |w| T
%   Phi   = [A Gamma 0; 0 I 0; 0 0 I]  (9x9)
%   Gamma is evaluated as T (I - c1 T [w x] + c2 T^2 [w x]^2) with
%   c1 = (1 - cos th)/th^2 = 2 sin^2(th/2)/th^2 and c2 = (th - sin th)/th^3 (series for
%   th < 0.1, truncation < 2e-20 relative; direct form beyond, cancellation < eps/th^2).
  w = w(:);
  th = norm(w) * T;
  W = pa_skew(w);
  A = pa_expso3(-w * T);
  if th == 0
    c1 = 0.5;
  else
    c1 = 2 * sin(th/2)^2 / th^2;
  end
  if th < 0.1
    t2 = th^2;
    c2 = 1/6 - t2/120 + t2^2/5040 - t2^3/362880 + t2^4/39916800;
  else
    c2 = (th - sin(th)) / th^3;
  end
  Gamma = T * (eye(3) - c1 * T * W + c2 * T^2 * (W*W));
  Phi = eye(9);
  Phi(1:3, 1:3) = A;
  Phi(1:3, 4:6) = Gamma;
end

%!test
%! % Phi equals expm of the continuous 9x9 system matrix, all branches
%! u = [0.36; 0.48; -0.8];
%! for wn = [0, 1e-7, 0.01, 0.1047, 0.99, 1.01, 5, 20]
%!   w = wn * u; T = 0.1;
%!   F = zeros (9); F(1:3,1:3) = -pa_skew (w); F(1:3,4:6) = eye (3);
%!   Phi = pa_phi_gamma (w, T);
%!   assert (Phi, expm (F*T), 1e-12 * max (1, norm (expm (F*T), 1)));
%! end
%!test
%! % Gamma = int_0^T exp(-[w x] s) ds against Gauss-Legendre quadrature
%! w = [0.05; -0.1; 0.2]; T = 0.7;
%! [~, G] = pa_phi_gamma (w, T);
%! x = [-0.9061798459386640, -0.5384693101056831, 0, 0.5384693101056831, 0.9061798459386640];
%! c = [0.2369268850561891, 0.4786286704993665, 0.5688888888888889, 0.4786286704993665, 0.2369268850561891];
%! Gq = zeros (3);
%! for i = 1:5, Gq += c(i) * T/2 * expm (-pa_skew (w) * T/2 * (1 + x(i))); end
%! assert (G, Gq, 1e-13);
%!test
%! % composition: two half periods equal one full period
%! w = [0.3; 0.1; -0.2];
%! assert (pa_phi_gamma (w, 0.05)^2, pa_phi_gamma (w, 0.1), 1e-15);
