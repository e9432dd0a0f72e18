{% import "matlab/macros.tera" as m -%}
{{ m::banner(spec=spec, name=name, command=command) }}

function [z, ok, why] = {{ name }}_equilibrium(p)
%{{ name | upper }}_EQUILIBRIUM  The operating point at p, which the matrices are linearized about.
%   [z, ok, why] = {{ name }}_equilibrium(p): z = ({% for n in equilibrium_solve.names %}{{ n }}{% if not loop.last %}, {% endif %}{% endfor %})
%   solving the statics (the equations of motion at rest), {% if equilibrium_solve.linear %}in closed form (they are
%   linear in z){% else %}by Newton's method from the solution at
%   the default parameters with a backtracking (Armijo) line search, at most {{ equilibrium_solve.max_steps }} steps{% endif %}.
%   ok is false when it fails, and why says why.
z = [{% for v in equilibrium_solve.start %}{{ v }}{% if not loop.last %}; {% endif %}{% endfor %}];
ok = true;
why = '';
r = statics(p, z);
{%- if equilibrium_solve.linear %}
% The statics are linear in z: one Newton step gives the solution.
[step, ok] = newton_step(p, z, r);
if ~ok
  why = 'the Jacobian of the statics is singular';
  return;
end
z = z + step;
{%- else %}
tolerance = 1e-9 * (1 + max(abs(r)));
f = sum(r .^ 2);
for steps = 0:{{ equilibrium_solve.max_steps }}
  if max(abs(r)) <= tolerance && isfinite(f)
    return;
  end
  if steps == {{ equilibrium_solve.max_steps }}
    break;
  end
  [step, ok] = newton_step(p, z, r);
  if ~ok
    why = 'the Jacobian of the statics is singular';
    return;
  end
  % Backtracking (Armijo) on f = |r|^2: the Newton step has grad f . step = -2 f.
  alpha = 1;
  accepted = false;
  for halvings = 1:{{ equilibrium_solve.max_backtracks }}
    trial = z + alpha * step;
    r_trial = statics(p, trial);
    f_trial = sum(r_trial .^ 2);
    if f_trial <= f * (1 - 2e-4 * alpha)
      accepted = true;
      break;
    end
    alpha = alpha / 2;
  end
  if ~accepted
    ok = false;
    why = 'the line search found no step that lowers the residual';
    return;
  end
  z = trial;
  r = r_trial;
  f = f_trial;
end
ok = false;
why = 'Newton''s method did not converge in {{ equilibrium_solve.max_steps }} steps';
{%- endif %}
end

function r = statics(p, z)
% The statics r(z) at p.
r = zeros({{ equilibrium_solve.unknowns }}, 1);
{{- m::body(r=equilibrium_solve.residuals) }}
end

function [step, ok] = newton_step(p, z, r)
% The Newton step at z, -J(z) \ r(z) (r given); ok is false where the Jacobian is singular,
% as the C and Rust code find it (a zero pivot, or a step that is not finite). Octave's \
% would instead give a least-squares answer with a warning, and a point that is none.
J = jacobian(p, z);
step = zeros(size(r));
ok = rcond(J) > 0;
if ok
  step = -(J \ r);
  ok = all(isfinite(step));
end
end

function J = jacobian(p, z)
% dr/dz at (z, p).
J = zeros({{ equilibrium_solve.unknowns }}, {{ equilibrium_solve.unknowns }});
{{- m::body(r=equilibrium_solve.jacobian) }}
end
