function [tr, opts, what] = pa_perturb(tr, name, opts)
% PA_PERTURB  Deliberate perturbations of the Octave side of the cross-check, to prove that
%   crosscheck.m can fail (it must then exit 1).  The trace's cpp section is not touched.
%     none          no change
%     accel_bump    +1e-7 m/s^2 on component x of the sample at the middle fine epoch
%                   (a sample the filter uses: with instantaneous sampling only the samples
%                   at filter epochs enter the fine phase)
%     accel_sign    sign of component x of that sample flipped
%     feedback_sign closed loop with C_c_i exp(-phi^) instead of C_c_i exp(+phi^) (Eq 21)
%     cmd_bump      +1e-9 rad/s on w_cmd y in the first torque period of the middle fine
%                   filter period
%     coarse_bump   +1e-7 m/s^2 on component x of the coarse sample at epoch_b_s
  if nargin < 3, opts = struct(); end
  T = tr.timing.torque_period_s; Tc = tr.timing.coarse_duration_s;
  Tf = tr.timing.filter_period_s;
  E = round((tr.timing.total_duration_s - Tc) / Tf);
  jm = ceil(E / 2);
  k_epoch = round((Tc + jm*Tf) / T);
  switch name
    case 'none'
      what = 'no perturbation';
    case 'accel_bump'
      tr.samples.f_p_mps2(k_epoch, 1) += 1e-7;
      what = sprintf('f_p(t=%.6g s, x) += 1e-7 m/s^2', k_epoch*T);
    case 'accel_sign'
      tr.samples.f_p_mps2(k_epoch, 1) = -tr.samples.f_p_mps2(k_epoch, 1);
      what = sprintf('f_p(t=%.6g s, x) sign flipped', k_epoch*T);
    case 'feedback_sign'
      opts.feedback_sign = -1;
      what = 'feedback C_c_i <- C_c_i exp(-phi^)';
    case 'cmd_bump'
      k = round((Tc + (jm-1)*Tf) / T) + 1;
      tr.samples.w_cmd_rad_per_s(k, 2) += 1e-9;
      what = sprintf('w_cmd(period ending %.6g s, y) += 1e-9 rad/s', k*T);
    case 'coarse_bump'
      k = round(tr.coarse_settings.epoch_b_s / T);
      tr.samples.f_p_mps2(k, 1) += 1e-7;
      what = sprintf('f_p(t=%.6g s, x) += 1e-7 m/s^2 (coarse)', k*T);
    otherwise
      error('pa_perturb: unknown perturbation "%s" (none, accel_bump, accel_sign, feedback_sign, cmd_bump, coarse_bump)', name);
  end
end

%!test
%! tr = pa_make_synthetic (struct ("total_s", 20, "fill_cpp", false));
%! [t2, o, w] = pa_perturb (tr, "accel_bump");
%! d = t2.samples.f_p_mps2 - tr.samples.f_p_mps2;
%! assert (nnz (d), 1); assert (d(150, 1), 1e-7, 1e-15);
%! [~, o] = pa_perturb (tr, "feedback_sign"); assert (o.feedback_sign, -1);
%! [t2] = pa_perturb (tr, "none"); assert (isequal (t2, tr));
%! [t2] = pa_perturb (tr, "cmd_bump");
%! assert (nnz (t2.samples.w_cmd_rad_per_s - tr.samples.w_cmd_rad_per_s), 1);
%!error <unknown perturbation> pa_perturb (struct ("timing", struct ("torque_period_s", 0.1, "coarse_duration_s", 1, "filter_period_s", 1, "total_duration_s", 2)), "bogus")
