% TRUTHCHECK  Independent truth checks of a platalign-trace/1 file (pa_truthcheck).
%   octave-cli --no-gui reference/truthcheck.m TRACE.json
%   Exit 0 if all checks pass, 1 otherwise.
%   Exit 3 on an Octave error while running.
history_save(false);   % avoids Octave 7's 'ignoring const execution_exception' at exit
tc_args = argv();
tc_dir = fileparts(mfilename('fullpath'));
if isempty(tc_dir), tc_dir = fullfile(pwd(), 'reference'); end
addpath(tc_dir);
tc_files = tc_args(~cellfun(@(a) any(regexp(a, 'truthcheck\.m$')), tc_args));
if numel(tc_files) ~= 1
  fprintf(stderr, 'usage: octave-cli --no-gui reference/truthcheck.m TRACE.json\n'); exit(2);
end
try
  tc_tr = pa_read_trace(tc_files{1});
  printf('truthcheck %s\n', tc_files{1});
  tc_ok = pa_truthcheck(tc_tr);
catch tc_err
  fprintf(stderr, 'truthcheck: ERROR (not a check failure): %s\n', tc_err.message);
  exit(3);
end
if tc_ok, printf('truthcheck: PASS\n'); else, printf('truthcheck: FAIL\n'); end
exit(double(~tc_ok));
