function tr = pa_read_trace(filename)
% PA_READ_TRACE  Read a platalign-trace/1 JSON file (spec docs/algorithm.md §7) and return
%   a struct with arrays in natural Octave shapes:
%     lists of 3x3 matrices -> 3x3xN (C(:,:,k) is matrix k; JSON row i col j = C(i,j,k));
%       jsondecode itself returns N x 3 x 3 with element (k,i,j) = row i, col j of matrix k;
%     single matrices       -> as decoded (row i of the JSON = row i of the matrix);
%     lists of vectors      -> N x 3 rows;   1-D arrays -> column vectors.
%   Numbers: Octave 7's jsondecode (RapidJSON default flags) does not parse decimal
%   numbers exactly (measured: ~20% of %.17g values are off by 1-2 ulp).  All numeric
%   tokens are therefore re-parsed with str2double (strtod, correctly rounded) and put back
%   in document order; if the token count does not match the decoded values this falls
%   back to jsondecode's values with a warning.
  txt = fileread(filename);
  s = jsondecode(txt);
  s = exact_numbers(s, txt);
  if ~isfield(s, 'format') || ~strcmp(s.format, 'platalign-trace/1')
    error('pa_read_trace: %s is not a platalign-trace/1 file', filename);
  end
  [mats, rows, vecs] = pa_trace_schema();
  for i = 1:numel(mats)
    [sec, key] = split_name(mats{i});
    if isfield(s, sec) && isfield(s.(sec), key)
      A = s.(sec).(key);
      if isempty(A)
        A = zeros(3, 3, 0);
      elseif ndims(A) == 3
        A = permute(A, [2 3 1]);       % (k,i,j) -> (i,j,k)
      elseif isequal(size(A), [3 3])
        error('pa_read_trace: %s decoded as a single 3x3 matrix', mats{i});
      end
      s.(sec).(key) = A;
    end
  end
  for i = 1:numel(rows)
    [sec, key] = split_name(rows{i});
    if isfield(s, sec) && isfield(s.(sec), key) && isempty(s.(sec).(key))
      s.(sec).(key) = zeros(0, 3);
    end
  end
  for i = 1:numel(vecs)
    [sec, key] = split_name(vecs{i});
    if isfield(s, sec) && isfield(s.(sec), key)
      v = s.(sec).(key);
      if isempty(v), v = zeros(0, 1); end
      s.(sec).(key) = v(:);
    end
  end
  tr = s;
end

function [sec, key] = split_name(n)
  d = find(n == '.', 1);
  sec = n(1:d-1); key = n(d+1:end);
end

function s = exact_numbers(s, txt)
  t2 = regexprep(txt, '"(?:[^"\\]|\\.)*"', '""');          % drop strings (keys, names)
  tok = regexp(t2, '-?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?|null', 'match');
  vals = str2double(tok);
  n = count_numeric(s);
  if n ~= numel(vals)
    warning('pa_read_trace: %d numeric tokens vs %d decoded values; exact re-parse skipped', ...
            numel(vals), n);
    return;
  end
  [s, pos] = refill(s, vals, 0);
  assert(pos == numel(vals));
end

function n = count_numeric(v)
  if isstruct(v)
    n = 0; fn = fieldnames(v);
    for e = 1:numel(v), for i = 1:numel(fn), n = n + count_numeric(v(e).(fn{i})); end, end
  elseif iscell(v)
    n = 0; for i = 1:numel(v), n = n + count_numeric(v{i}); end
  elseif isnumeric(v)
    n = numel(v);
  else
    n = 0;
  end
end

function [v, pos] = refill(v, vals, pos)
  if isstruct(v)
    fn = fieldnames(v);
    for e = 1:numel(v)
      for i = 1:numel(fn)
        [v(e).(fn{i}), pos] = refill(v(e).(fn{i}), vals, pos);
      end
    end
  elseif iscell(v)
    for i = 1:numel(v), [v{i}, pos] = refill(v{i}, vals, pos); end
  elseif isnumeric(v) && ~isempty(v)
    % document order = last index fastest
    nd = ndims(v); ord = nd:-1:1;
    p = permute(v, ord);
    new = vals(pos+1:pos+numel(v));
    old = p(:)';
    ok = isequal(isnan(old), isnan(new)) && ...
         all(abs(old(~isnan(old)) - new(~isnan(new))) <= 1e-12 * max(abs(old(~isnan(old))), 1e-300));
    if ~ok
      error('pa_read_trace: internal error, token order mismatch at value %d', pos + 1);
    end
    p(:) = new;
    v = ipermute(p, ord);
    pos = pos + numel(v);
  end
end

%!test
%! % jsondecode layout of a list of 3x3 matrices, checked by hand: element (k,i,j)
%! A = jsondecode ("[[[1,2,3],[4,5,6],[7,8,9]],[[11,12,13],[14,15,16],[17,18,19]]]");
%! assert (size (A), [2 3 3]);
%! assert (A(2,1,3), 13);      % matrix 2, row 1, column 3
%! assert (A(1,3,2), 8);       % matrix 1, row 3, column 2
%!test
%! % pa_read_trace gives 3x3xN with C(i,j,k) = row i col j of matrix k, rows natural
%! f = [tempname() ".json"];
%! fid = fopen (f, "w");
%! fprintf (fid, ['{"format": "platalign-trace/1", "truth": {"fine_C_p_n": ' ...
%!   '[[[1,2,3],[4,5,6],[7,8,9]],[[11,12,13],[14,15,16],[17,18,19]]], ' ...
%!   '"coarse_C_p_n": [[[1,0,0],[0,1,0],[0,0,1]]], "C_p_n_t0": [[1,2,3],[4,5,6],[7,8,9]], ' ...
%!   '"fine_t_s": [11, 12], "D_F_rad_per_s": [1e-8, 2e-8, 0.1]}, ' ...
%!   '"samples": {"t_s": [0.1], "w_cmd_rad_per_s": [[0.1,0.2,0.3]], ' ...
%!   '"f_p_mps2": [[1,2,3],[4,5,6]]}, "cpp": {"coarse_history_abg_rad": [[null,null,null],[1,2,3]]}}']);
%! fclose (fid);
%! tr = pa_read_trace (f); delete (f);
%! C = tr.truth.fine_C_p_n;
%! assert (size (C), [3 3 2]);
%! assert (C(:,:,2), [11 12 13; 14 15 16; 17 18 19]);
%! assert (C(:,:,1), [1 2 3; 4 5 6; 7 8 9]);
%! assert (size (tr.truth.coarse_C_p_n), [3 3]);   % N = 1: 3x3x1
%! assert (tr.truth.C_p_n_t0, [1 2 3; 4 5 6; 7 8 9]);
%! assert (tr.truth.fine_t_s, [11; 12]);
%! assert (tr.truth.D_F_rad_per_s, [1e-8; 2e-8; 0.1]);
%! assert (tr.samples.w_cmd_rad_per_s, [0.1 0.2 0.3]);
%! assert (tr.samples.f_p_mps2, [1 2 3; 4 5 6]);
%! assert (isnan (tr.cpp.coarse_history_abg_rad(1,:)));
%! assert (tr.cpp.coarse_history_abg_rad(2,:), [1 2 3]);
%!test
%! % numbers are parsed exactly (jsondecode alone is not correctly rounded)
%! randn ("state", 2);
%! x = randn (400, 3) .* 10.^randi ([-12 3], 400, 3);
%! f = [tempname() ".json"];
%! tr = struct ("format", "platalign-trace/1", "samples", struct ("f_p_mps2", x));
%! pa_write_trace (tr, f);
%! jd = jsondecode (fileread (f));
%! tr2 = pa_read_trace (f); delete (f);
%! assert (isequal (tr2.samples.f_p_mps2, x));
%! assert (any (jd.samples.f_p_mps2(:) != x(:)));   % documents the jsondecode problem
