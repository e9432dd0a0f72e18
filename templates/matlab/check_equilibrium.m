{% import "matlab/macros.tera" as m -%}
{{ m::banner(spec=spec, name=name, command=command) }}

function [ok, coordinate, residual] = {{ name }}_check_equilibrium(p)
%{{ name | upper }}_CHECK_EQUILIBRIUM  Whether the operating point is still an equilibrium at p.
%   [ok, coordinate, residual] = {{ name }}_check_equilibrium(p). The model is nonlinear and
%   its matrices hold the operating point found at the default parameters; ok is false when a
%   static residual exceeds {{ equilibrium_check.tolerance }} at p (coordinate: the index of
%   the first, residual: its value), and {{ name }}_state_space, {{ name }}_output_matrices
%   and {{ name }}_dynamics then give NaN.
r = zeros({{ nq }}, 1);
{{- m::body(r=equilibrium_check.residuals) }}
ok = true;
coordinate = 0;
residual = 0;
for i = 1:{{ nq }}
  if ~(abs(r(i)) <= {{ equilibrium_check.tolerance }})
    ok = false;
    coordinate = i;
    residual = r(i);
    return;
  end
end
end
