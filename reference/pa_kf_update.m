function [x, P, K] = pa_kf_update(x, P, Z, H, R, opts)
% PA_KF_UPDATE  Kalman measurement update in Joseph form (spec docs/algorithm.md §6):
%   S = H P H' + R,  K = P H' S^-1,  x <- x + K (Z - H x),
%   P <- (I - K H) P (I - K H)' + K R K',  then P <- (P + P')/2.
%   opts.alt_numerics: K via inv(S) (only to measure round-off-level agreement).
  if nargin < 6, opts = struct(); end
  S = H * P * H' + R;
  if isfield(opts, 'alt_numerics') && opts.alt_numerics
    K = P * H' * inv(S);
  else
    K = (P * H') / S;
  end
  x = x + K * (Z - H * x);
  IKH = eye(size(P)) - K * H;
  P = IKH * P * IKH' + K * R * K';
  P = (P + P') / 2;
end

%!test
%! % Joseph form equals the standard form (I - K H) P for the optimal gain
%! randn ("state", 11);
%! A = randn (9); P = A*A' + eye (9); H = randn (3, 9); R = diag ([0.5 1 2]);
%! x = randn (9, 1); Z = randn (3, 1);
%! [x1, P1, K] = pa_kf_update (x, P, Z, H, R);
%! Kstd = P*H' / (H*P*H' + R);
%! assert (K, Kstd, 1e-12);
%! assert (P1, (eye (9) - Kstd*H) * P, 1e-12 * norm (P));
%! assert (x1, x + Kstd * (Z - H*x), 1e-12);
%!test
%! % Joseph form stays symmetric positive definite and differs from the standard form
%! % for a non-optimal gain (the test can fail)
%! randn ("state", 12);
%! A = randn (9); P = A*A' + eye (9); H = randn (3, 9); R = eye (3);
%! [~, P1] = pa_kf_update (zeros (9, 1), P, zeros (3, 1), H, R);
%! assert (P1, P1');
%! assert (min (eig (P1)) > 0);
%! Kbad = 1.1 * P*H' / (H*P*H' + R);
%! Pj = (eye (9) - Kbad*H) * P * (eye (9) - Kbad*H)' + Kbad*R*Kbad';
%! assert (norm (Pj - (eye (9) - Kbad*H)*P) > 1e-3);
%!test
%! % scalar case: posterior variance p r/(p + r)
%! [x, P] = pa_kf_update (0, 4, 1, 1, 1);
%! assert (P, 0.8, 1e-15); assert (x, 0.8, 1e-15);
