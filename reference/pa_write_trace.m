function pa_write_trace(tr, filename)
% PA_WRITE_TRACE  Write a trace struct (natural Octave shapes, as from pa_read_trace or
%   pa_make_synthetic) as platalign-trace/1 JSON (spec docs/algorithm.md §7).
%   Numbers are written with sprintf('%.17g') (round-trip exact; Octave 7's jsonencode
%   writes only 15-16 significant digits).  NaN is written as null (JSON has no NaN);
%   Inf is an error.  Lists of 3x3 matrices (3x3xN) are written as N arrays of 3 rows.
%   Struct arrays (fine_settings.augment) are written as arrays of objects ([] if empty);
%   the augmented lists (E x m, m may be 0) as E rows ([[], [], ...] for m = 0).
  [mats, rows, vecs, lists] = pa_trace_schema();
  rows = [rows, lists];
  fid = fopen(filename, 'w');
  if fid < 0, error('pa_write_trace: cannot open %s', filename); end
  c = onCleanup(@() fclose(fid));
  fprintf(fid, '%s\n', enc_struct(tr, '', mats, rows, vecs, ''));
end

function s = enc_struct(st, path, mats, rows, vecs, ind)
  fn = fieldnames(st);
  parts = cell(1, numel(fn));
  ind2 = [ind '  '];
  for i = 1:numel(fn)
    if isempty(path), p = fn{i}; else, p = [path '.' fn{i}]; end
    parts{i} = sprintf('%s"%s": %s', ind2, fn{i}, enc_value(st.(fn{i}), p, mats, rows, vecs, ind2));
  end
  s = sprintf('{\n%s\n%s}', strjoin(parts, sprintf(',\n')), ind);
end

function s = enc_value(v, p, mats, rows, vecs, ind)
  if isstruct(v) && (numel(v) ~= 1 || strcmp(p, 'fine_settings.augment'))
    parts = cell(1, numel(v));
    for e = 1:numel(v), parts{e} = enc_struct(v(e), p, mats, rows, vecs, [ind '  ']); end
    s = ['[' strjoin(parts, ', ') ']'];
  elseif isstruct(v)
    s = enc_struct(v, p, mats, rows, vecs, ind);
  elseif ischar(v)
    s = ['"' strrep(strrep(v, '\', '\\'), '"', '\"') '"'];
  elseif islogical(v) && isscalar(v)
    if v, s = 'true'; else, s = 'false'; end
  elseif any(strcmp(p, mats))
    n = size(v, 3); parts = cell(1, n);
    for k = 1:n, parts{k} = enc_rows(v(:,:,k), ''); end
    s = ['[' strjoin(parts, sprintf(',\n%s ', ind)) ']'];
  elseif any(strcmp(p, rows))
    s = enc_rows(v, sprintf('\n%s ', ind));
  elseif any(strcmp(p, vecs)) || (isnumeric(v) && isvector(v) && ~isscalar(v))
    s = ['[' nums(v(:)') ']'];
  elseif isnumeric(v) && isscalar(v)
    s = nums(v);
  elseif isnumeric(v) && isempty(v)
    s = '[]';
  elseif isnumeric(v)
    s = enc_rows(v, sprintf('\n%s ', ind));
  else
    error('pa_write_trace: cannot encode %s (class %s)', p, class(v));
  end
end

function s = enc_rows(M, sep)
  M = full(double(M));
  parts = cell(1, size(M, 1));
  for i = 1:size(M, 1), parts{i} = ['[' nums(M(i,:)) ']']; end
  s = ['[' strjoin(parts, [',' sep]) ']'];
end

function s = nums(v)
  v = full(double(v));
  if any(isinf(v)), error('pa_write_trace: Inf cannot be written to JSON'); end
  if isempty(v), s = ''; return; end
  s = sprintf('%.17g,', v);
  s = regexprep(s(1:end-1), 'NaN', 'null');
end

%!test
%! % round trip through JSON is bit-exact, including NaN (null) and 3x3xN lists
%! tr = pa_make_synthetic (struct ("total_s", 13));
%! f = [tempname() ".json"];
%! pa_write_trace (tr, f);
%! tr2 = pa_read_trace (f);
%! delete (f);
%! assert (isequaln (tr2.cpp, tr.cpp));
%! assert (isequal (tr2.samples, tr.samples));
%! assert (isequal (tr2.truth, tr.truth));
%! assert (isequal (tr2.fine_settings, tr.fine_settings));
%! assert (isequal (tr2.coarse_settings, tr.coarse_settings));
%! assert (isequal (tr2.site, tr.site));
%! assert (any (isnan (tr2.cpp.coarse_history_abg_rad(:))));
%! assert (tr2.fine_settings.feedback_drift, false);
%!test
%! % augmented trace: the augment list (struct array, also with one block), the full P0,
%! % truth.augmented and the E x m lists survive the round trip exactly
%! for ids = {"all", {"acc_asymmetry"}}
%!   tr = pa_make_synthetic (struct ("total_s", 13, "augment", ids{1}));
%!   f = [tempname() ".json"];
%!   pa_write_trace (tr, f);
%!   tr2 = pa_read_trace (f);
%!   delete (f);
%!   assert (isequaln (tr2.cpp, tr.cpp));
%!   assert (isequal (tr2.fine_settings, tr.fine_settings));
%!   assert (isequal (tr2.truth, tr.truth));
%! end
%! assert (size (tr2.cpp.fine_x_aug), [3 3]); assert (numel (tr2.fine_settings.augment), 1);
%! % a 9-state trace writes E empty rows, read back as E x 0
%! tr = pa_make_synthetic (struct ("total_s", 13));
%! f = [tempname() ".json"]; pa_write_trace (tr, f);
%! assert (! isempty (strfind (fileread (f), '"fine_x_aug": [[],')));
%! tr2 = pa_read_trace (f); delete (f);
%! assert (size (tr2.cpp.fine_x_aug), [3 0]);
