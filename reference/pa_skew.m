function S = pa_skew(v)
% PA_SKEW  Cross-product matrix [v x] (spec docs/algorithm.md §2): pa_skew(a)*b == cross(a,b).
%   S = pa_skew(v), v a 3-vector (row or column).
  S = [   0   , -v(3),  v(2);
         v(3),    0  , -v(1);
        -v(2),  v(1),    0  ];
end

%!test
%! a = [0.3; -1.2; 2.5]; b = [-0.7; 0.4; 1.1];
%! assert (pa_skew (a) * b, cross (a, b), 1e-15);
%! assert (pa_skew (a)', -pa_skew (a));
%!test
%! % [a x]^2 = a a' - |a|^2 I
%! a = [1; 2; -3];
%! assert (pa_skew (a)^2, a*a' - (a'*a)*eye (3), 1e-13);
