function phi = pa_logso3(C)
% PA_LOGSO3  Principal logarithm of a rotation matrix (spec docs/algorithm.md §2):
%   returns phi (3x1, |phi| <= pi) with pa_expso3(phi) == C.
%   th = atan2(|v|, (tr C - 1)/2), v = vee(C - C')/2 = sin(th) a  (accurate for tiny th);
%   near th = pi the axis comes from the symmetric part (C + C')/2 = cos th I + (1 - cos th) a a'.
  v = [C(3,2) - C(2,3); C(1,3) - C(3,1); C(2,1) - C(1,2)] / 2;
  s = norm(v);
  c = (trace(C) - 1) / 2;
  th = atan2(s, c);
  if th < pi - 1e-3
    if s == 0
      phi = zeros(3, 1);
    else
      phi = v * (th / s);
    end
  else
    Bsym = ((C + C')/2 - c*eye(3)) / (1 - c);   % = a a'
    [~, i] = max(diag(Bsym));
    a = Bsym(:, i) / sqrt(Bsym(i, i));
    if a' * v < 0
      a = -a;
    end
    phi = th * a;
  end
end

%!test
%! % exp/log round trip over a range of magnitudes including the pi neighbourhood
%! randn ("state", 3);
%! for th = [0, 1e-13, 1e-9, 1e-4, 0.1, 1, 2.5, pi - 2e-3, pi - 1e-6]
%!   u = randn (3, 1); u = u / norm (u);
%!   phi = pa_logso3 (pa_expso3 (th*u));
%!   assert (phi, th*u, 1e-12 * max (1, th/(pi - th)));
%! end
%!test
%! % log of exp is accurate to relative 1e-12 for tiny angles (error metric regime)
%! phi0 = [3e-11; -7e-12; 1.2e-10];
%! assert (pa_logso3 (pa_expso3 (phi0)), phi0, 1e-13 * norm (phi0));
%!test
%! % exp(log(C)) == C for random rotations
%! randn ("state", 5);
%! for n = 1:20
%!   C = pa_expso3 (randn (3, 1) * 1.5);
%!   assert (pa_expso3 (pa_logso3 (C)), C, 1e-13);
%! end
