{% import "matlab/macros.tera" as m -%}
{{ m::banner(spec=spec, name=name, command=command) }}

function xdot = {{ name }}_dynamics(p, x, u, d)
%{{ name | upper }}_DYNAMICS  x_dot = A x + B u + E d of the linear model, from the parameters.
%   xdot = {{ name }}_dynamics(p, x, u, d); x is the deviation from the static equilibrium.
xdot = zeros({{ nx }}, 1);
{%- if equilibrium_check %}
ok = {{ name }}_check_equilibrium(p);
if ~ok
  xdot = NaN({{ nx }}, 1);
  return;
end
{%- endif %}
{%- if equilibrium_solve %}
[z, ok, why] = {{ name }}_equilibrium(p);
if ~ok
  error('{{ name }}:equilibrium', 'no operating point at these parameters: %s', why);
end
{%- endif %}
{{- m::body(r=dynamics) }}
end
