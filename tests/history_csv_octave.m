% history.csv of `platalign run-one` loads as all numbers with GNU Octave csvread, and
% holds what run.json says.   octave-cli --no-gui history_csv_octave.m DIR
% DIR holds run.json and history.csv. Exit 0 when every check holds, 1 otherwise (each
% failed check printed), 2 on a usage error, 3 on an Octave error. The same checks as
% history_csv_numpy.py.
1;

function r = close_to(a, b)
  r = abs(a - b) <= 1e-9 * abs(b);  % history.csv has 10 significant digits
end

args = argv();
if numel(args) != 1
  disp("usage: octave-cli --no-gui history_csv_octave.m DIR");
  exit(2);
end
d = args{1};
try
  failures = 0;
  function failures = check(failures, ok, what)
    if ok
      printf("ok    %s\n", what);
    else
      printf("FAIL  %s\n", what);
      failures = failures + 1;
    end
  end
  csv = [d "/history.csv"];
  fid = fopen(csv, "r");
  header = strsplit(fgetl(fid), ",");
  fclose(fid);
  x = csvread(csv, 1, 0);
  run = jsondecode(fileread([d "/run.json"]), "makeValidName", false);  % keeps the key "case"
  col = @(name) find(strcmp(header, name));
  timing = run.("case").timing;
  step = run.("case").coarse.history_step_s;
  n_coarse = round(timing.coarse_duration_s / step);
  n_fine = round((timing.total_duration_s - timing.coarse_duration_s) / timing.filter_period_s);
  printf("loaded %s: size %d x %d; expected %d coarse + %d fine epochs\n", csv, rows(x), ...
         columns(x), n_coarse, n_fine);
  failures = check(failures, isequal(size(x), [n_coarse + n_fine, numel(header)]), ...
                   sprintf("size == [%d, %d]", n_coarse + n_fine, numel(header)));
  failures = check(failures, strcmp(header{1}, "phase_id") && strcmp(header{2}, "t_s"), ...
                   "header starts phase_id,t_s");
  phase = x(:, col("phase_id"));
  failures = check(failures, all(phase(1:n_coarse) == 0) && all(phase(n_coarse+1:end) == 1), ...
                   "phase_id: 0 for the coarse rows, then 1 for the fine rows");
  t = x(:, col("t_s"));
  t_expected = [step * (1:n_coarse)'; ...
                timing.coarse_duration_s + timing.filter_period_s * (1:n_fine)'];
  failures = check(failures, all(close_to(t, t_expected)), "t_s: every epoch time");
  failures = check(failures, close_to(t(n_coarse), run.coarse.t_s) && close_to(t(end), run.fine.t_s), ...
                   "t_s of the last coarse and fine rows == run.json coarse.t_s, fine.t_s");
  failures = check(failures, all(all(isnan(x(1:n_coarse, 6:end)))), ...
                   "coarse rows: every filter column nan");
  failures = check(failures, !any(any(isnan(x(n_coarse+1:end, :)))), "fine rows: no nan");
  last_coarse = x(n_coarse, :);
  last = x(end, :);
  for a = {"alpha", "beta", "gamma"}
    k = [a{1} "_arcsec"];
    failures = check(failures, close_to(last_coarse(col(k)), run.coarse.error.(k)), ...
                     sprintf("last coarse %s %.10g == run.json coarse.error.%s", k, last_coarse(col(k)), k));
    failures = check(failures, close_to(last(col(k)), run.fine.error.(k)), ...
                     sprintf("last fine %s %.10g == run.json fine.error.%s", k, last(col(k)), k));
    failures = check(failures, close_to(last(col(["sigma_" k])), run.fine.filter_sigma.(k)), ...
                     sprintf("last fine sigma_%s == run.json fine.filter_sigma.%s", k, k));
  end
  failures = check(failures, close_to(last(col("nees")), run.fine.nees), ...
                   "last fine nees == run.json fine.nees");
  blocks = 0;
  keys = fieldnames(run.fine);
  axes = "xyz";
  for i = 1:numel(keys)
    tok = regexp(keys{i}, '^([a-z0-9]+)_error_(.+)$', "tokens", "once");
    v = run.fine.(keys{i});
    if isempty(tok) || !isnumeric(v) || numel(v) != 3
      continue;
    end
    blocks = blocks + 1;
    for j = 1:3
      name = sprintf("%s_error_%s_%s", tok{1}, axes(j), tok{2});
      failures = check(failures, !isempty(col(name)) && close_to(last(col(name)), v(j)), ...
                       sprintf("last fine %s == run.json fine.%s", name, keys{i}));
    end
  end
  failures = check(failures, blocks >= 2, sprintf("run.json has the state error blocks (%d)", blocks));
  printf("%d check(s) failed\n", failures);
  exit(failures > 0);
catch err
  printf("octave error: %s\n", err.message);
  exit(3);
end
