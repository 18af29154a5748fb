% TRUTHCHECK  Independent truth checks of a platalign-trace/1 file (pa_truthcheck).
%   octave-cli --no-gui reference/truthcheck.m TRACE.json
%   Exit 0 if all checks pass, 1 otherwise.
tc_args = argv();
tc_dir = fileparts(mfilename('fullpath'));
if isempty(tc_dir), tc_dir = fullfile(pwd(), 'reference'); end
addpath(tc_dir);
tc_files = tc_args(~cellfun(@(a) any(regexp(a, 'truthcheck\.m$')), tc_args));
if numel(tc_files) ~= 1
  fprintf(stderr, 'usage: octave-cli --no-gui reference/truthcheck.m TRACE.json\n'); exit(2);
end
tc_tr = pa_read_trace(tc_files{1});
printf('truthcheck %s\n', tc_files{1});
tc_ok = pa_truthcheck(tc_tr);
if tc_ok, printf('truthcheck: PASS\n'); else, printf('truthcheck: FAIL\n'); end
exit(~tc_ok);
