function tr = pa_read_trace(filename)
% PA_READ_TRACE  Read a platalign-trace/1 JSON file (spec docs/algorithm.md §7) and return
%   a struct with arrays in natural Octave shapes:
%     lists of 3x3 matrices -> 3x3xN (C(:,:,k) is matrix k; JSON row i col j = C(i,j,k));
%       jsondecode itself returns N x 3 x 3 with element (k,i,j) = row i, col j of matrix k;
%     single matrices       -> as decoded (row i of the JSON = row i of the matrix);
%     lists of vectors      -> N x 3 rows;   1-D arrays -> column vectors;
%     augmented lists (cpp.fine_x_aug, cpp.fine_sigma_aug) -> E x m, E x 0 for a 9-state
%       trace (jsondecode gives a cell of E empty arrays for [[], [], ...]);
%     fine_settings.augment -> 1 x nb struct array {id, size, x0, sigma} (columns), 0 x 0
%       for []; truth.augmented -> column (0 x 1 if []).  An old trace without these keys
%       is read as it is (pa_fine then runs the 9-state filter).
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
  [mats, rows, vecs, lists] = pa_trace_schema();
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
  for i = 1:numel(lists)
    [sec, key] = split_name(lists{i});
    if isfield(s, sec) && isfield(s.(sec), key)
      s.(sec).(key) = aug_list(s.(sec).(key), lists{i});
    end
  end
  if isfield(s, 'fine_settings') && isfield(s.fine_settings, 'augment')
    s.fine_settings.augment = aug_blocks(s.fine_settings.augment);
  end
  tr = s;
end

function A = aug_list(v, name)
  % E vectors of one length m >= 0 -> E x m
  if iscell(v)
    n = cellfun(@numel, v(:));
    if isempty(v)
      A = zeros(0, 0);
    elseif all(n == n(1))
      A = zeros(numel(v), n(1));
      for e = 1:numel(v), A(e,:) = v{e}(:)'; end
    else
      error('pa_read_trace: %s: rows of different lengths', name);
    end
  elseif isempty(v)
    A = zeros(0, 0);
  else
    A = double(v);          % E x m (jsondecode: [[..]] is 1 x m, [[a],[b]] is E x 1)
  end
end

function b = aug_blocks(a)
  % fine_settings.augment: [] or a list of {id, size, x0, sigma} -> 1 x nb struct array
  b = struct('id', {}, 'size', {}, 'x0', {}, 'sigma', {});
  if isempty(a), return; end
  if isstruct(a), a = num2cell(a(:)'); end
  if ~iscell(a)
    error('pa_read_trace: fine_settings.augment must be a list of objects');
  end
  for i = 1:numel(a)
    e = a{i};
    if ~isstruct(e) || ~all(isfield(e, {'id', 'size', 'x0', 'sigma'}))
      error('pa_read_trace: fine_settings.augment(%d) needs id, size, x0, sigma', i);
    end
    b(end+1) = struct('id', e.id, 'size', double(e.size), 'x0', double(e.x0(:)), ...
                      'sigma', double(e.sigma(:))); %#ok<AGROW>
  end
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
%!test
%! % augmented fields: lists of empty lists (9-state trace), [] and absent keys; a 1-epoch
%! % list, a 1-block augment list, and a trace with two blocks (exact numbers kept)
%! f = [tempname() ".json"];
%! fid = fopen (f, "w");
%! fprintf (fid, ['{"format": "platalign-trace/1", "fine_settings": {"augment": [], "P0": [[1]]}, ' ...
%!   '"truth": {"augmented": []}, "cpp": {"fine_x_aug": [[], [], []], "fine_sigma_aug": [[]]}}']);
%! fclose (fid);
%! tr = pa_read_trace (f);
%! assert (size (tr.cpp.fine_x_aug), [3 0]); assert (size (tr.cpp.fine_sigma_aug), [1 0]);
%! assert (numel (tr.fine_settings.augment), 0); assert (size (tr.truth.augmented), [0 1]);
%! fid = fopen (f, "w");
%! fprintf (fid, '{"format": "platalign-trace/1", "fine_settings": {"P0": [[1]]}, "cpp": {}}');
%! fclose (fid);
%! tr = pa_read_trace (f);
%! assert (! isfield (tr.fine_settings, "augment")); assert (! isfield (tr.cpp, "fine_x_aug"));
%! fid = fopen (f, "w");
%! fprintf (fid, ['{"format": "platalign-trace/1", "fine_settings": {"augment": ' ...
%!   '[{"id": "acc_scale_factor", "size": 3, "x0": [0, 0, 0.1], "sigma": [0.1, 0.2, 0.30000000000000004]}]}, ' ...
%!   '"truth": {"augmented": [1e-5, 2e-5, 3e-5]}, ' ...
%!   '"cpp": {"fine_x_aug": [[1, 2, 3]], "fine_sigma_aug": [[4, 5, 6], [7, 8, 9]]}}']);
%! fclose (fid);
%! tr = pa_read_trace (f);
%! a = tr.fine_settings.augment;
%! assert (numel (a), 1); assert (a.id, "acc_scale_factor"); assert (a.x0, [0; 0; 0.1]);
%! assert (a.sigma(3), 0.30000000000000004);
%! assert (tr.cpp.fine_x_aug, [1 2 3]); assert (tr.cpp.fine_sigma_aug, [4 5 6; 7 8 9]);
%! assert (tr.truth.augmented, [1e-5; 2e-5; 3e-5]);
%! fid = fopen (f, "w");
%! fprintf (fid, ['{"format": "platalign-trace/1", "fine_settings": {"augment": [' ...
%!   '{"id": "acc_scale_factor", "size": 3, "x0": [0, 0, 0], "sigma": [1, 2, 3]}, ' ...
%!   '{"id": "acc_misalignment", "size": 6, "x0": [0, 0, 0, 0, 0, 0], "sigma": [1, 2, 3, 4, 5, 6]}]}}']);
%! fclose (fid);
%! tr = pa_read_trace (f); delete (f);
%! a = tr.fine_settings.augment;
%! assert (size (a), [1 2]); assert (a(2).sigma, (1:6)'); assert (a(2).size, 6);
%! blk = pa_augment ("layout", a); assert (blk(2).idx, 4:9);
