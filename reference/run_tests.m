% RUN_TESTS  Run the %!test blocks of every pa_*.m function file in this directory.
%   octave-cli --no-gui reference/run_tests.m
%   octave-cli --no-gui --eval "run('reference/run_tests.m')"
% Prints one line per file and a final line "N passed, M failed" (test blocks); a file
% without tests counts as one failure.  Exits 1 if anything failed, 0 otherwise.
history_save(false);   % avoids Octave 7's 'ignoring const execution_exception' at exit
rt_dir = fileparts(mfilename('fullpath'));
if isempty(rt_dir), rt_dir = fullfile(pwd(), 'reference'); end
addpath(rt_dir);
rt_files = dir(fullfile(rt_dir, 'pa_*.m'));
rt_pass = 0; rt_fail = 0;
for rt_i = 1:numel(rt_files)
  rt_name = rt_files(rt_i).name(1:end-2);
  rt_log = [tempname() '.log'];
  rt_fid = fopen(rt_log, 'w');
  rt_t0 = tic();
  try
    [rt_n, rt_nmax] = test(rt_name, 'quiet', rt_fid);
  catch rt_err
    rt_n = 0; rt_nmax = 1;
    fprintf(rt_fid, 'test() raised: %s\n', rt_err.message);
  end
  fclose(rt_fid);
  if rt_nmax == 0
    rt_nmax = 1;            % no tests: counted as a failure
    rt_msg = 'NO TESTS';
  elseif rt_n == rt_nmax
    rt_msg = 'ok';
  else
    rt_msg = 'FAILED';
  end
  printf('%-22s %3d/%-3d %-8s (%.1f s)\n', rt_name, rt_n, rt_nmax, rt_msg, toc(rt_t0));
  if rt_n < rt_nmax
    printf('%s\n', fileread(rt_log));
  end
  delete(rt_log);
  rt_pass = rt_pass + rt_n;
  rt_fail = rt_fail + (rt_nmax - rt_n);
end
printf('%d passed, %d failed\n', rt_pass, rt_fail);
exit(double(rt_fail > 0));
