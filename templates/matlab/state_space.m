{% import "matlab/macros.tera" as m -%}
{{ m::banner(spec=spec, name=name, command=command) }}

function [A, B, E] = {{ name }}_state_space(p{% if equilibrium_solve %}, z{% endif %})
%{{ name | upper }}_STATE_SPACE  x_dot = A x + B u + E d, linearized about the static equilibrium.
%   [A, B, E] = {{ name }}_state_space(p) with p from {{ name }}_default_params.
{%- if equilibrium_solve %}
%   The operating point z is {{ name }}_equilibrium(p)'s, solved here unless given.
{%- endif %}
%   States x: {% for s in states %}{{ s.name }}{% if not loop.last %}, {% endif %}{% endfor %}
%   Controls u: {% for s in controls %}{{ s.name }}{% if not loop.last %}, {% endif %}{% endfor %}
%   Disturbances d: {% for s in disturbances %}{{ s.name }}{% if not loop.last %}, {% endif %}{% endfor %}
A = zeros({{ nx }}, {{ nx }});
B = zeros({{ nx }}, {{ nu }});
E = zeros({{ nx }}, {{ nd }});
{%- if equilibrium_solve %}
if nargin < 2
{{- m::unsettled(name=name, solve=equilibrium_solve) }}
end
end
{%- elif equilibrium_check %}
{{- m::unsettled(name=name, solve=equilibrium_solve) }}
{{- m::nan(array="A", rows=nx, cols=nx) }}
{{- m::nan(array="B", rows=nx, cols=nu) }}
{{- m::nan(array="E", rows=nx, cols=nd) }}
  return;
end
{%- endif %}
{{- m::body(r=state_space) }}
end
