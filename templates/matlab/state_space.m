{% import "matlab/macros.tera" as m -%}
{{ m::banner(spec=spec, name=name, command=command) }}

function [A, B, E] = {{ name }}_state_space(p)
%{{ name | upper }}_STATE_SPACE  x_dot = A x + B u + E d, linearized about the static equilibrium.
%   [A, B, E] = {{ name }}_state_space(p) with p from {{ name }}_default_params.
%   States x: {% for s in states %}{{ s.name }}{% if not loop.last %}, {% endif %}{% endfor %}
%   Controls u: {% for s in controls %}{{ s.name }}{% if not loop.last %}, {% endif %}{% endfor %}
%   Disturbances d: {% for s in disturbances %}{{ s.name }}{% if not loop.last %}, {% endif %}{% endfor %}
A = zeros({{ nx }}, {{ nx }});
B = zeros({{ nx }}, {{ nu }});
E = zeros({{ nx }}, {{ nd }});
{%- if equilibrium_check or equilibrium_solve %}
{{- m::unsettled(name=name, solve=equilibrium_solve) }}
{%- if equilibrium_check %}
{{- m::nan(array="A", rows=nx, cols=nx) }}
{{- m::nan(array="B", rows=nx, cols=nu) }}
{{- m::nan(array="E", rows=nx, cols=nd) }}
  return;
{%- endif %}
end
{%- endif %}
{{- m::body(r=state_space) }}
end
