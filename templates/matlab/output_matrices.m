{% import "matlab/macros.tera" as m -%}
{{ m::banner(spec=spec, name=name, command=command) }}

function [Cz, Dzu, Dzw, Cy, Dyu, Dyw] = {{ name }}_output_matrices(p{% if equilibrium_solve %}, z{% endif %})
%{{ name | upper }}_OUTPUT_MATRICES  z = Cz x + Dzu u + Dzw d and y = Cy x + Dyu u + Dyw d.
%   Performance outputs z: {% for s in performance %}{{ s.name }}{% if not loop.last %}, {% endif %}{% endfor %}
%   Measured outputs y: {% for s in measured %}{{ s.name }}{% if not loop.last %}, {% endif %}{% endfor %}
{%- if equilibrium_solve %}
%   The operating point z is {{ name }}_equilibrium(p)'s, solved here unless given.
{%- endif %}
Cz = zeros({{ nz }}, {{ nx }});
Dzu = zeros({{ nz }}, {{ nu }});
Dzw = zeros({{ nz }}, {{ nd }});
Cy = zeros({{ ny }}, {{ nx }});
Dyu = zeros({{ ny }}, {{ nu }});
Dyw = zeros({{ ny }}, {{ nd }});
{%- if equilibrium_solve %}
if nargin < 2
{{- m::unsettled(name=name, solve=equilibrium_solve) }}
end
end
{%- elif equilibrium_check %}
{{- m::unsettled(name=name, solve=equilibrium_solve) }}
{{- m::nan(array="Cz", rows=nz, cols=nx) }}
{{- m::nan(array="Dzu", rows=nz, cols=nu) }}
{{- m::nan(array="Dzw", rows=nz, cols=nd) }}
{{- m::nan(array="Cy", rows=ny, cols=nx) }}
{{- m::nan(array="Dyu", rows=ny, cols=nu) }}
{{- m::nan(array="Dyw", rows=ny, cols=nd) }}
  return;
end
{%- endif %}
{{- m::body(r=outputs) }}
end
