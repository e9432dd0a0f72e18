{% import "matlab/macros.tera" as m -%}
{{ m::banner(spec=spec, name=name, command=command) }}

function xdot = {{ name }}_dynamics(p, x, u, d)
%{{ name | upper }}_DYNAMICS  x_dot = A x + B u + E d of the linear model, from the parameters.
%   xdot = {{ name }}_dynamics(p, x, u, d); x is the deviation from the static equilibrium.
xdot = zeros({{ nx }}, 1);
{%- if equilibrium_check or equilibrium_solve %}
{{- m::unsettled(name=name, solve=equilibrium_solve) }}
{%- if equilibrium_check %}
{{- m::nan(array="xdot", rows=nx, cols=1) }}
  return;
{%- endif %}
end
{%- endif %}
{{- m::body(r=dynamics) }}
end
