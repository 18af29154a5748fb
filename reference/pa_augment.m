function varargout = pa_augment(op, varargin)
% PA_AUGMENT  Augmented states of the fine filter: sensor-error blocks estimated beside
%   Eq 20's 9 states (case key /fine/augment; trace fine_settings.augment).
%
%   blk = pa_augment('layout', augment)
%       augment: the trace's fine_settings.augment as decoded ([] , struct array, or cell
%       of structs with id, size, x0, sigma).  blk: 1 x nb struct array with id, size,
%       x0 [size x 1], sigma [size x 1], idx (indices into the augmented state vector
%       theta = x(10:end)), kind ('torquer' | 'force' | 'accel').  Blocks in list order.
%   M   = pa_augment('M', v)                  3x6: d(E v)/dE, E's off-diagonals in the
%                                             order (xy, xz, yx, yz, zx, zy)
%   b   = pa_augment('rate', blk, w_cmd, f_c) 3 x m rate coupling into phi (zero columns
%                                             for the accelerometer blocks)
%   Ha  = pa_augment('meas', blk, g_c)        3 x m measurement columns (zero for the
%                                             gyro/torquer blocks)
%   Bk  = pa_augment('period', blk, C_start, w_c, w_phi, w_cmd, t0, T, site, Gamma, alt)
%       3 x m phi <- theta block over one torque period (t0, t0+T]:
%         B_k = int_0^T exp(-[w_phi x](T - s)) b(s) ds
%       torquer blocks: b = b(w_cmd) is constant over the period, so B_k = Gamma b exactly;
%       specific-force blocks (g_sensitive_drift, drift_cross_terms):
%         f_c(s) = (C_i_n(t0+s) C_c_i(t0+s))' f_n,  C_c_i(t0+s) = C_start exp([w_c x] s),
%       integrated by 8-point Gauss-Legendre on [0, T] (nodes and weights by Golub-Welsch,
%       not the C++'s hard-coded 5-point rule).  Truncation error: every component of the
%       integrand is a sum of exp(i W s) with |W| <= Wmax = 3|w| + Omega_ie (kernel |w|,
%       the quadratic cross terms 2|w|); the n-point rule's error for such a term is about
%       (n!)^4 / ((2n+1) ((2n)!)^3) (Wmax T)^(2n) relative, i.e. 2e-15 (Wmax T)^16 for
%       n = 8: below 1e-30 at 6 deg/s (Wmax T = 0.032), below 1e-16 up to Wmax T = 0.4
%       (about 75 deg/s at T = 0.1 s).  The %!test checks it against expm of the
%       continuous augmented system (Omega_ie = 0) and against composite Simpson.
%
%   Blocks (docs/case-reference.md /fine/augment):
%     torquer_scale_factor (3)  dK_G diagonal          b = diag(w_cmd)
%     torquer_misalignment (6)  E_G off-diagonals      b = M(w_cmd)
%     g_sensitive_drift    (9)  k_g1 row-major         b(i, 3(i-1)+j) = f_c(j)
%     drift_cross_terms    (9)  k_g3 row-major         same with u = [fx fy, fx fz, fy fz]
%     acc_scale_factor     (3)  K_a1                   H_a = diag(g_c)
%     acc_asymmetry        (3)  K_a1*                  H_a = diag(|g_c|)
%     acc_misalignment     (6)  E_a off-diagonals      H_a = M(g_c)
  switch op
    case 'layout'
      varargout{1} = layout(varargin{:});
    case 'M'
      varargout{1} = Mmat(varargin{1});
    case 'rate'
      varargout{1} = rate(varargin{:});
    case 'meas'
      varargout{1} = meas(varargin{:});
    case 'period'
      varargout{1} = period(varargin{:});
    case 'gauss'
      [x, c] = gauss_legendre(varargin{1});
      varargout{1} = x; varargout{2} = c;
    otherwise
      error('pa_augment: unknown operation "%s"', op);
  end
end

function blk = layout(aug)
  blk = struct('id', {}, 'size', {}, 'x0', {}, 'sigma', {}, 'idx', {}, 'kind', {});
  if isempty(aug), return; end
  if isstruct(aug)
    items = num2cell(aug(:)');
  elseif iscell(aug)
    items = aug(:)';
  else
    error('pa_augment: fine_settings.augment must be a list of {id, size, x0, sigma}');
  end
  n = 0;
  for i = 1:numel(items)
    s = items{i};
    if iscell(s) && numel(s) == 1, s = s{1}; end
    [kind, nexp] = kind_of(s.id);
    sz = double(s.size);
    if sz ~= nexp
      error('pa_augment: block %s has size %d, expected %d', s.id, sz, nexp);
    end
    x0 = double(s.x0(:)); sg = double(s.sigma(:));
    if numel(x0) ~= sz || numel(sg) ~= sz
      error('pa_augment: block %s: x0 and sigma must have %d elements', s.id, sz);
    end
    blk(end+1) = struct('id', s.id, 'size', sz, 'x0', x0, 'sigma', sg, ...
                        'idx', n + (1:sz), 'kind', kind); %#ok<AGROW>
    n = n + sz;
  end
end

function [kind, n] = kind_of(id)
  switch id
    case 'torquer_scale_factor', kind = 'torquer'; n = 3;
    case 'torquer_misalignment', kind = 'torquer'; n = 6;
    case 'g_sensitive_drift',    kind = 'force';   n = 9;
    case 'drift_cross_terms',    kind = 'force';   n = 9;
    case 'acc_scale_factor',     kind = 'accel';   n = 3;
    case 'acc_asymmetry',        kind = 'accel';   n = 3;
    case 'acc_misalignment',     kind = 'accel';   n = 6;
    otherwise
      error('pa_augment: unknown augmented block "%s"', id);
  end
end

function m = msize(blk)
  if isempty(blk), m = 0; else, m = blk(end).idx(end); end
end

function M = Mmat(v)
  % d(E v)/dE for E with zero diagonal, off-diagonals (xy, xz, yx, yz, zx, zy)
  M = zeros(3, 6);
  M(1,1) = v(2); M(1,2) = v(3);
  M(2,3) = v(1); M(2,4) = v(3);
  M(3,5) = v(1); M(3,6) = v(2);
end

function K = rowmajor(u)
  % d(K u)/dK for a full 3x3 K stored row-major: b(i, 3(i-1)+j) = u(j)
  K = zeros(3, 9);
  for i = 1:3, K(i, 3*(i-1) + (1:3)) = u(:)'; end
end

function b = rate(blk, w_cmd, f_c, kinds)
  % kinds (internal): which kinds to fill ('torquer', 'force'); default both
  if nargin < 4, kinds = {'torquer', 'force'}; end
  b = zeros(3, msize(blk));
  for i = 1:numel(blk)
    if ~any(strcmp(blk(i).kind, kinds)), continue; end
    switch blk(i).id
      case 'torquer_scale_factor', b(:, blk(i).idx) = diag(w_cmd(:));
      case 'torquer_misalignment', b(:, blk(i).idx) = Mmat(w_cmd);
      case 'g_sensitive_drift',    b(:, blk(i).idx) = rowmajor(f_c);
      case 'drift_cross_terms'
        b(:, blk(i).idx) = rowmajor([f_c(1)*f_c(2), f_c(1)*f_c(3), f_c(2)*f_c(3)]);
    end
  end
end

function Ha = meas(blk, g_c)
  Ha = zeros(3, msize(blk));
  for i = 1:numel(blk)
    switch blk(i).id
      case 'acc_scale_factor', Ha(:, blk(i).idx) = diag(g_c(:));
      case 'acc_asymmetry',    Ha(:, blk(i).idx) = diag(abs(g_c(:)));
      case 'acc_misalignment', Ha(:, blk(i).idx) = Mmat(g_c);
    end
  end
end

function Bk = period(blk, C_start, w_c, w_phi, w_cmd, t0, T, site, Gamma, alt)
  if nargin < 10, alt = false; end
  w_c = w_c(:); w_phi = w_phi(:); w_cmd = w_cmd(:);
  % torquer blocks: b constant over the period -> Gamma b (exact)
  Bk = Gamma * rate(blk, w_cmd, zeros(3, 1), {'torquer'});
  ig = []; ic = [];
  for i = 1:numel(blk)
    if strcmp(blk(i).id, 'g_sensitive_drift'), ig = blk(i).idx; end
    if strcmp(blk(i).id, 'drift_cross_terms'), ic = blk(i).idx; end
  end
  if isempty(ig) && isempty(ic), return; end
  persistent xq cq
  if isempty(xq), [xq, cq] = gauss_legendre(8); end
  s = T/2 * (1 + xq);                    % nodes in [0, T]
  Cin = pa_C_i_n(t0 + s, site);          % 3x3xN
  f_n = [0; site.g_mps2; 0];
  Sg = zeros(3, 9); Sc = zeros(3, 9);
  for q = 1:numel(s)
    C = C_start * rexp(w_c * s(q), alt);               % C_c_i(t0 + s)
    f_c = C' * (Cin(:,:,q)' * f_n);
    Kq = (T/2 * cq(q)) * rexp(-w_phi * (T - s(q)), alt);
    % Kq * d(K f)/dK (row-major K) = kron(Kq, f'): column 3(i-1)+j is Kq(:,i) f(j)
    Sg = Sg + kron(Kq, f_c');
    Sc = Sc + kron(Kq, [f_c(1)*f_c(2), f_c(1)*f_c(3), f_c(2)*f_c(3)]);
  end
  if ~isempty(ig), Bk(:, ig) = Bk(:, ig) + Sg; end
  if ~isempty(ic), Bk(:, ic) = Bk(:, ic) + Sc; end
end

function C = rexp(phi, alt)
  if alt, C = expm(pa_skew(phi)); else, C = pa_expso3(phi); end
end

function [x, c] = gauss_legendre(n)
  % Golub-Welsch start (eigenvalues of the Jacobi matrix of the Legendre recurrence),
  % then Newton on P_n(x) = 0 by the three-term recurrence and the weights
  % 2 / ((1 - x^2) P_n'(x)^2) (the eigenvector weights alone are only good to ~5 eps)
  k = 1:n-1;
  b = k ./ sqrt(4*k.^2 - 1);
  x = sort(eig(diag(b, 1) + diag(b, -1)));
  for it = 1:3
    [p, dp] = legendre_p(n, x);
    x = x - p ./ dp;
  end
  [~, dp] = legendre_p(n, x);
  c = 2 ./ ((1 - x.^2) .* dp.^2);
  x = (x - flipud(x)) / 2;               % exact symmetry
  c = (c + flipud(c)) / 2;
end

function [p, dp] = legendre_p(n, x)
  p0 = ones(size(x)); p = x;
  for k = 2:n
    pk = ((2*k - 1) * x .* p - (k - 1) * p0) / k;
    p0 = p; p = pk;
  end
  dp = n * (x .* p - p0) ./ (x.^2 - 1);
end

%!shared aug, site
%! aug = struct ("id", {"torquer_scale_factor", "torquer_misalignment", "g_sensitive_drift", ...
%!                      "drift_cross_terms", "acc_scale_factor", "acc_asymmetry", "acc_misalignment"}, ...
%!               "size", {3, 6, 9, 9, 3, 3, 6});
%! for i = 1:numel (aug), aug(i).x0 = zeros (aug(i).size, 1); aug(i).sigma = ones (aug(i).size, 1); end
%! site = struct ("latitude_rad", 28.2*pi/180, "longitude_rad", 112.9*pi/180, ...
%!                "omega_ie_rad_per_s", 7.292115e-5, "g_mps2", 9.7913);
%!test
%! % layout: list order, sizes, indices; empty list = no blocks; cell input accepted
%! blk = pa_augment ("layout", aug);
%! assert ([blk.size], [3 6 9 9 3 3 6]);
%! assert (blk(3).idx, 10:18); assert (blk(end).idx(end), 39);
%! assert ({blk.kind}, {"torquer", "torquer", "force", "force", "accel", "accel", "accel"});
%! assert (numel (pa_augment ("layout", [])), 0);
%! b2 = pa_augment ("layout", num2cell (aug(end:-1:6)));
%! assert ({b2.id}, {"acc_misalignment", "acc_asymmetry"}); assert (b2(2).idx, 7:9);
%!error <size 6, expected 3> pa_augment ("layout", struct ("id", "acc_asymmetry", "size", 6, "x0", zeros (6, 1), "sigma", ones (6, 1)))
%!test
%! % M(v) = d(E v)/dE, E with zero diagonal and off-diagonals (xy, xz, yx, yz, zx, zy)
%! v = [0.3; -1.2; 2.5]; e = [1 2 3 4 5 6] * 1e-3;
%! E = [0 e(1) e(2); e(3) 0 e(4); e(5) e(6) 0];
%! assert (pa_augment ("M", v) * e', E * v, 1e-15);
%!test
%! % Gauss-Legendre nodes integrate polynomials of degree 2n-1 exactly
%! [x, c] = pa_augment ("gauss", 8);
%! for p = 0:15, assert (c' * x.^p, (1 - (-1)^(p+1)) / (p+1), 1e-15); end
%! assert (sum (c), 2, 5e-16);
%! assert (all (diff (x) > 0) && all (c > 0));
%!test
%! % (a) torquer blocks, constant w: the composed B over several periods equals the
%! % phi <- theta block of expm of the continuous augmented system matrix
%! %   [phi; D_F; theta]' = [-[w x], I, b; 0; 0] [phi; D_F; theta]
%! blk = pa_augment ("layout", aug(1:2));
%! T = 0.1; m = 9;
%! for w = {[0.36; 0.48; -0.8] * 6*pi/180, [0; 0.1047; 0], [0.3; -0.2; 5]}
%!   w = w{1}; d_fb = [1e-8; -2e-8; 3e-8]; wc = w + d_fb;
%!   A = eye (3); G = zeros (3); B = zeros (3, m);
%!   for k = 1:5
%!     [~, Gk, Ak] = pa_phi_gamma (wc, T);
%!     Bk = pa_augment ("period", blk, eye (3), wc, wc, w, k*T, T, site, Gk);
%!     A = Ak * A; G = Ak * G + Gk; B = Ak * B + Bk;
%!   end
%!   F = zeros (6 + m); F(1:3,1:3) = -pa_skew (wc); F(1:3,4:6) = eye (3);
%!   F(1:3,7:end) = pa_augment ("rate", blk, w, zeros (3, 1));
%!   X = expm (F * 5*T);
%!   assert (B, X(1:3, 7:end), 1e-15 * norm (X(1:3, 7:end)));
%!   assert (G, X(1:3, 4:6), 1e-15 * norm (G));
%! end
%!test
%! % specific-force blocks, no earth rotation (f_c(s) = exp(-[w x] s) f_c(0)): B equals
%! % the phi <- theta block of expm of the linear system [phi; f; f (x) f] (the cross
%! % terms are quadratic in f: (f (x) f)' = -([w x] (+) [w x]) (f (x) f))
%! st = site; st.omega_ie_rad_per_s = 0;
%! blk = pa_augment ("layout", aug(3:4));
%! T = 0.1; w = [0.05; 0.1047; -0.07]; C0 = pa_expso3 ([0.3; -1.1; 0.4]);
%! Bk = pa_augment ("period", blk, C0, w, w, w, 12.3, T, st, zeros (3));
%! f0 = C0' * pa_C_i_n (12.3, st)' * [0; st.g_mps2; 0];
%! W = pa_skew (w);
%! F = zeros (15); F(1:3,1:3) = -W; F(4:6,4:6) = -W;
%! F(7:15,7:15) = -(kron (W, eye (3)) + kron (eye (3), W));
%! Sel = zeros (3, 9); Sel(1, 2) = 1; Sel(2, 3) = 1; Sel(3, 6) = 1;   % kron(f,f)(2) = f1 f2, ...
%! Bx = zeros (3, 18);
%! for c = 1:9
%!   i = ceil (c/3); j = c - 3*(i-1);
%!   L = zeros (3); L(i, j) = 1;                     % column c of d(K f)/dK: e_i f_j
%!   Fc = F; Fc(1:3, 4:6) = L; X = expm (Fc * T);
%!   Bx(:, c) = X(1:3, 4:6) * f0;
%!   Fc = F; Fc(1:3, 7:15) = L * Sel; X = expm (Fc * T);
%!   Bx(:, 9 + c) = X(1:3, 7:15) * kron (f0, f0);
%! end
%! assert (Bk(:, 1:9), Bx(:, 1:9), 2e-15 * norm (Bx(:, 1:9)));
%! assert (Bk(:, 10:18), Bx(:, 10:18), 2e-15 * norm (Bx(:, 10:18)));
%!test
%! % with the earth rate and a fast tilted rotation (20 deg/s), the 8-point rule agrees with
%! % composite Simpson (2000 panels, error ~ (W T)^4/(180 n^4) ~ 1e-20) to rounding
%! blk = pa_augment ("layout", aug(3:4));
%! T = 0.1; w = [0.2; -0.25; 0.15]; C0 = pa_expso3 ([0.3; -1.1; 0.4]);
%! t0 = 1234.5; wp = w + [1e-7; 0; 0];
%! Bk = pa_augment ("period", blk, C0, w, wp, w, t0, T, site, zeros (3));
%! n = 2000; s = linspace (0, T, n + 1); cw = 2*ones (1, n + 1); cw(2:2:n) = 4; cw([1 end]) = 1;
%! Bs = zeros (3, 18); Cin = pa_C_i_n (t0 + s, site);
%! for q = 1:n+1
%!   f = (Cin(:,:,q) * C0 * expm (pa_skew (w) * s(q)))' * [0; site.g_mps2; 0];
%!   Bs += cw(q) * T/(3*n) * expm (-pa_skew (wp) * (T - s(q))) * pa_augment ("rate", blk, [], f);
%! end
%! assert (Bk, Bs, 1e-14 * norm (Bs));
%!test
%! % (b) measurement columns = finite differences of the accelerometer model
%! %   Z = K_a0 + (I + diag(K_a1)) (I + E_a) f + diag(K_a1*) |(I + E_a) f|
%! % w.r.t. each parameter at zero errors, f = g_c (central differences, exact for the
%! % parameters entering linearly; the |.| is smooth away from f_i = 0)
%! blk = pa_augment ("layout", aug);
%! g_c = [0.31; 9.78; -0.42];
%! Ha = pa_augment ("meas", blk, g_c);
%! assert (Ha(:, 1:27), zeros (3, 27));              % gyro/torquer blocks: zero columns
%! assert (pa_augment ("rate", blk, [0.1; 0.2; 0.3], g_c)(:, 28:39), zeros (3, 12));
%! Zf = @(ka1, kas, e) (eye (3) + diag (ka1)) * (eye (3) + [0 e(1) e(2); e(3) 0 e(4); e(5) e(6) 0]) * g_c ...
%!      + diag (kas) * abs ((eye (3) + [0 e(1) e(2); e(3) 0 e(4); e(5) e(6) 0]) * g_c);
%! h = 1e-6; p0 = zeros (12, 1);
%! Zp = @(p) Zf (p(1:3), p(4:6), p(7:12));
%! Hfd = zeros (3, 12);
%! for c = 1:12
%!   dp = p0; dp(c) = h;
%!   Hfd(:, c) = (Zp (p0 + dp) - Zp (p0 - dp)) / (2*h);
%! end
%! assert (Ha(:, 28:39), Hfd, 1e-9);
%! % and the attitude columns: f_p = exp(-[phi x]) g_c  ->  d/dphi = [g_c x]
%! Hp = zeros (3);
%! for c = 1:3
%!   e = zeros (3, 1); e(c) = h;
%!   Hp(:, c) = (pa_expso3 (-e) * g_c - pa_expso3 (e) * g_c) / (2*h);
%! end
%! assert (Hp, pa_skew (g_c), 1e-8);
%!test
%! % rate columns: d(K f)/dK row-major, d(diag(dK) w)/d dK, d(E w)/dE
%! blk = pa_augment ("layout", aug(1:4));
%! w = [0.1; -0.2; 0.3]; f = [1.5; 9.6; -0.7];
%! b = pa_augment ("rate", blk, w, f);
%! th = (1:27)' * 1e-3;
%! Kg1 = reshape (th(10:18), 3, 3)'; Kg3 = reshape (th(19:27), 3, 3)';
%! E = [0 th(4) th(5); th(6) 0 th(7); th(8) th(9) 0];
%! u = [f(1)*f(2); f(1)*f(3); f(2)*f(3)];
%! assert (b * th, diag (th(1:3)) * w + E * w + Kg1 * f + Kg3 * u, 1e-14);
